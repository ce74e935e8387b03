# The engine plugin: a shared library with a C interface (include/mocapdb/mocapdb.h).
add_library(mocapdb_plugin SHARED src/plugin.cc src/database_api.cc src/matcher_api.cc
  src/allocator.cc)
set_target_properties(mocapdb_plugin PROPERTIES
  OUTPUT_NAME mocapdb
  VERSION 0.11.0
  SOVERSION 0
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(mocapdb_plugin PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_plugin PRIVATE mocapdb::runtime mocapdb::importers mocapdb_warnings)
# libstdc++ inside the library (so the replaced operator new serves it too, and the host's C++
# runtime is never shared); exported names from the map; glTF's parser is not needed (BVH only).
target_link_options(mocapdb_plugin PRIVATE
  -static-libstdc++ -static-libgcc
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map -Wl,--as-needed)
# With clang's sanitizers the runtime lives in the executable that loads the library.
if(NOT (MOCAPDB_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang"))
  target_link_options(mocapdb_plugin PRIVATE -Wl,--no-undefined)
endif()
set_target_properties(mocapdb_plugin PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)

# A host in plain C that loads the library at run time, as an engine does.
add_executable(mocapdb_c_host examples/c_host.c)
target_include_directories(mocapdb_c_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_c_host PRIVATE ${CMAKE_DL_LIBS} m)
target_compile_options(mocapdb_c_host PRIVATE -std=c99 -Wall -Wextra -Wpedantic $<$<BOOL:${MOCAPDB_WERROR}>:-Werror>)
add_dependencies(mocapdb_c_host mocapdb_plugin)
# A sanitizer owns malloc: the host then leaves it alone (and skips its direct-malloc count).
if(MOCAPDB_SANITIZE)
  target_compile_definitions(mocapdb_c_host PRIVATE MOCAPDB_HOST_KEEPS_MALLOC)
endif()
