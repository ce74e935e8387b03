# The library an engine links: Eigen and the C++ standard library only.
set(MOCAPDB_RUNTIME_SOURCES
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
  src/root_motion.cc
  src/sampling.cc
  src/query.cc
  src/search.cc
  src/search_bounds.cc
  src/search_parts.cc
  src/skeleton.cc
  src/up_axis.cc
)
add_library(mocapdb_runtime ${MOCAPDB_RUNTIME_SOURCES})
add_library(mocapdb::runtime ALIAS mocapdb_runtime)
target_include_directories(mocapdb_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_runtime PUBLIC Eigen3::Eigen PRIVATE mocapdb_warnings)
# The codec's bitstream depends on IEEE arithmetic giving the same result everywhere: no fused
# multiply-add contraction. xxHash is used header-only (XXH_INLINE_ALL): nothing to link.
target_compile_options(mocapdb_runtime PRIVATE -ffp-contract=off)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
add_library(mocapdb_xxhash INTERFACE)
if(CMAKE_CROSSCOMPILING)
  # The host's header, found in the host's /usr/include: searched after the target's own system
  # headers, so that it brings none of the host's C library with it.
  target_compile_options(mocapdb_xxhash INTERFACE "-idirafter${XXHASH_INCLUDE_DIR}")
else()
  target_include_directories(mocapdb_xxhash INTERFACE ${XXHASH_INCLUDE_DIR})
endif()
target_link_libraries(mocapdb_runtime PRIVATE mocapdb_xxhash)

# Engines often build without exceptions and RTTI, and the runtime reports errors by value so that
# they can link it: the same sources compiled that way (not linked into anything), so that a change
# that needs either fails the build here rather than in an engine's.
if(NOT MOCAPDB_SANITIZE)
  add_library(mocapdb_runtime_no_exceptions OBJECT ${MOCAPDB_RUNTIME_SOURCES})
  target_include_directories(mocapdb_runtime_no_exceptions PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(mocapdb_runtime_no_exceptions PRIVATE Eigen3::Eigen mocapdb_xxhash
                        mocapdb_warnings)
  # -O0: the check is of the language the sources use, not of their code, and at -O3 this copy
  # took 84 s of a Release build's 650 s of compile time.
  target_compile_options(mocapdb_runtime_no_exceptions PRIVATE -ffp-contract=off -fno-exceptions
    -fno-rtti -O0)
endif()
