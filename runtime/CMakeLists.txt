# The library an engine links: Eigen and the C++ standard library only.
add_library(mocapdb_runtime
  src/clip.cc
  src/kinematics.cc
  src/skeleton.cc
)
add_library(mocapdb::runtime ALIAS mocapdb_runtime)
target_include_directories(mocapdb_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_runtime PUBLIC Eigen3::Eigen PRIVATE mocapdb_warnings)
