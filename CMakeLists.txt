cmake_minimum_required(VERSION 3.20)
project(mocapdb VERSION 0.1.0 LANGUAGES C CXX)  # C: zfp's CMake config looks for OpenMP C

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MOCAPDB_WERROR "Treat compiler warnings as errors" OFF)
option(MOCAPDB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MOCAPDB_BUILD_BENCH "Build the benchmarks (need the comparison compressors)" ON)
set(MOCAPDB_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as -fsanitize= takes them: address,undefined or thread")
option(MOCAPDB_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(MOCAPDB_BUILD_SAMPLES "Build the sample app (needs GLFW, Dear ImGui and OpenGL)" ON)
option(MOCAPDB_RUNTIME_ONLY
       "Build only the runtime and its tests: what an engine compiles (Eigen and C++20 only)" OFF)
set(MOCAPDB_GTEST_SOURCE "" CACHE PATH
    "GoogleTest's sources to build with the tests (a cross build); empty: the installed package")
set(MOCAPDB_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared motion data used by integration tests and benchmarks")

# Applied per target so that third-party headers are not affected.
add_library(mocapdb_warnings INTERFACE)
target_compile_options(mocapdb_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion)
# GCC 12 reports false -Wrestrict overlaps inside std::string concatenation at -O2 (GCC bug 105651).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(mocapdb_warnings INTERFACE -Wno-restrict)
endif()
if(MOCAPDB_WERROR)
  target_compile_options(mocapdb_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
if(NOT MOCAPDB_RUNTIME_ONLY)
  find_package(TinyGLTF REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(meshoptimizer REQUIRED)
endif()

if(MOCAPDB_SANITIZE)
  add_compile_options(-fsanitize=${MOCAPDB_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${MOCAPDB_SANITIZE})
endif()
if(MOCAPDB_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in every library
endif()

# Everything can end up in the engine plugin, a shared library.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_subdirectory(runtime)
if(NOT MOCAPDB_RUNTIME_ONLY)
  add_subdirectory(importers)
  add_subdirectory(baker)
  add_subdirectory(plugin)
  add_subdirectory(assets)
  if(MOCAPDB_BUILD_SAMPLES)
    add_subdirectory(sample_app)
  endif()
  if(MOCAPDB_BUILD_BENCH)
    add_subdirectory(bench)
  endif()
  if(MOCAPDB_BUILD_FUZZERS)
    add_subdirectory(tests/fuzz)
  endif()
endif()

if(MOCAPDB_BUILD_TESTS)
  enable_testing()
  if(MOCAPDB_GTEST_SOURCE)
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    # It defines GTest::gtest and GTest::gtest_main, as the package does.
    add_subdirectory(${MOCAPDB_GTEST_SOURCE} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  else()
    find_package(GTest REQUIRED)
  endif()
  add_subdirectory(tests)
endif()
