# The library an engine links: Eigen and the C++ standard library only.
add_library(mocapdb_runtime
  src/clip.cc
  src/database.cc
  src/database_format.cc
  src/database_source.cc
  src/dtw.cc
  src/feature_bounds.cc
  src/codec/blob_format.cc
  src/codec/clip_codec.cc
  src/codec/clip_decoder.cc
  src/codec/clip_encoder.cc
  src/codec/number_system.cc
  src/kinematics.cc
  src/features.cc
  src/motion_index.cc
  src/matcher.cc
  src/sampling.cc
  src/search.cc
  src/skeleton.cc
  src/up_axis.cc
)
add_library(mocapdb::runtime ALIAS mocapdb_runtime)
target_include_directories(mocapdb_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_runtime PUBLIC Eigen3::Eigen PRIVATE mocapdb_warnings)
# The codec's bitstream depends on IEEE arithmetic giving the same result everywhere: no fused
# multiply-add contraction. xxHash is used header-only (XXH_INLINE_ALL): nothing to link.
target_compile_options(mocapdb_runtime PRIVATE -ffp-contract=off)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
target_include_directories(mocapdb_runtime PRIVATE ${XXHASH_INCLUDE_DIR})
