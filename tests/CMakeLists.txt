# One test executable per module. Tests that need ../shared/data skip with a message when it is
# missing, except in CI (CI=true), where they fail.
include(GoogleTest)

add_library(mocapdb_test_support INTERFACE)
target_include_directories(mocapdb_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mocapdb_test_support INTERFACE
  MOCAPDB_SHARED_DATA="${MOCAPDB_SHARED_DATA}"
  MOCAPDB_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")

add_executable(runtime_tests runtime/codec_test.cc runtime/kinematics_test.cc
  runtime/motion_index_test.cc runtime/skeleton_test.cc)
target_link_libraries(runtime_tests PRIVATE mocapdb::runtime mocapdb_test_support GTest::gtest_main
                      mocapdb_warnings)
gtest_discover_tests(runtime_tests DISCOVERY_TIMEOUT 60)

add_executable(importers_tests
  importers/bvh_test.cc
  importers/bvh_errors_test.cc
  importers/bvh_shared_data_test.cc
  importers/codec_shared_data_test.cc
  importers/gltf_test.cc
  importers/import_test.cc
)
target_link_libraries(importers_tests PRIVATE mocapdb::importers mocapdb_test_support
                      nlohmann_json::nlohmann_json
                      GTest::gtest_main mocapdb_warnings)
gtest_discover_tests(importers_tests DISCOVERY_TIMEOUT 60)

# The bundled assets are the generator's output, byte for byte.
add_test(NAME assets.regenerate_matches_committed
  COMMAND ${CMAKE_COMMAND} -DGENERATOR=$<TARGET_FILE:mocapdb_make_assets>
          -DASSETS=${PROJECT_SOURCE_DIR}/assets -DOUT=${CMAKE_CURRENT_BINARY_DIR}/regenerated_assets
          -P ${CMAKE_CURRENT_SOURCE_DIR}/assets/compare_assets.cmake)

# The command-line tool lists every bundled clip.
add_test(NAME cli.list_assets COMMAND mocapdb list ${PROJECT_SOURCE_DIR}/assets)
set_tests_properties(cli.list_assets PROPERTIES PASS_REGULAR_EXPRESSION
  "walk_001 +21 +66 +61 +30\\.00 +2\\.000s +bvh +content=walk take=001")
add_test(NAME cli.list_bad_file COMMAND mocapdb list ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.bvh)
set_tests_properties(cli.list_bad_file PROPERTIES WILL_FAIL TRUE)

# The benchmark runs and every method in it round-trips exactly (no timing is asserted).
if(MOCAPDB_BUILD_BENCH)
  add_test(NAME bench.codec_bench_assets
    COMMAND codec_bench ${PROJECT_SOURCE_DIR}/assets/bvh --no-ablation)
  set_tests_properties(bench.codec_bench_assets PROPERTIES
    PASS_REGULAR_EXPRESSION "mocapdb \\(best\\) .* yes"
    FAIL_REGULAR_EXPRESSION " NO\n")
  add_test(NAME bench.bake_bench_assets COMMAND bake_bench ${PROJECT_SOURCE_DIR}/assets
    --out ${CMAKE_CURRENT_BINARY_DIR}/bake_bench.mocapdb)
  set_tests_properties(bench.bake_bench_assets PROPERTIES PASS_REGULAR_EXPRESSION "paper DB1")
endif()

# The sources follow .clang-format.
add_test(NAME style.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)

add_executable(baker_tests baker/clustering_test.cc baker/database_test.cc)
find_package(Threads REQUIRED)
target_link_libraries(baker_tests PRIVATE mocapdb::baker mocapdb_test_support GTest::gtest_main Threads::Threads
                      mocapdb_warnings)
gtest_discover_tests(baker_tests DISCOVERY_TIMEOUT 60)

# The database commands on the bundled assets: bake, info, verify, extract (BVH byte for byte).
set(DB ${CMAKE_CURRENT_BINARY_DIR}/cli_assets.mocapdb)
add_test(NAME cli.bake_assets COMMAND mocapdb bake ${DB} ${PROJECT_SOURCE_DIR}/assets)
set_tests_properties(cli.bake_assets PROPERTIES FIXTURES_SETUP cli_db
  PASS_REGULAR_EXPRESSION "24 clips from 24 files")
add_test(NAME cli.info_json COMMAND mocapdb info ${DB} --json)
set_tests_properties(cli.info_json PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "\"clips\": 24")
add_test(NAME cli.verify COMMAND mocapdb verify ${DB})
set_tests_properties(cli.verify PROPERTIES FIXTURES_REQUIRED cli_db)
add_test(NAME cli.extract_byte_exact COMMAND ${CMAKE_COMMAND} -DMOCAPDB=$<TARGET_FILE:mocapdb>
  -DDB=${DB} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_extracted -DASSETS=${PROJECT_SOURCE_DIR}/assets
  -P ${CMAKE_CURRENT_SOURCE_DIR}/baker/extract_compare.cmake)
set_tests_properties(cli.extract_byte_exact PROPERTIES FIXTURES_REQUIRED cli_db)
add_test(NAME cli.verify_foreign_file COMMAND mocapdb verify ${PROJECT_SOURCE_DIR}/assets/labels.csv)
set_tests_properties(cli.verify_foreign_file PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.extract_unknown_clip COMMAND mocapdb extract ${DB} --out ${CMAKE_CURRENT_BINARY_DIR}/none --clip nope)
set_tests_properties(cli.extract_unknown_clip PROPERTIES FIXTURES_REQUIRED cli_db WILL_FAIL TRUE)
