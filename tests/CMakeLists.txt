# One test executable per module. Tests that need ../shared/data skip with a message when it is
# missing, except in CI (CI=true), where they fail.
include(GoogleTest)

add_library(mocapdb_test_support INTERFACE)
target_include_directories(mocapdb_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(mocapdb_test_support INTERFACE
  MOCAPDB_SHARED_DATA="${MOCAPDB_SHARED_DATA}"
  MOCAPDB_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
  MOCAPDB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

add_executable(runtime_tests runtime/codec_test.cc runtime/kinematics_test.cc
  runtime/motion_index_test.cc runtime/skeleton_test.cc runtime/dtw_test.cc
  runtime/feature_bounds_test.cc runtime/entropy_coder_test.cc runtime/codec_decimals_test.cc
  runtime/status_test.cc runtime/codec_portability_test.cc runtime/file_source_test.cc
  runtime/database_portability_test.cc)
target_link_libraries(runtime_tests PRIVATE mocapdb::runtime mocapdb_test_support GTest::gtest_main
                      mocapdb_warnings)
# The entropy coder's own test reaches into the runtime's sources.
target_include_directories(runtime_tests PRIVATE ${PROJECT_SOURCE_DIR}/runtime/src)
gtest_discover_tests(runtime_tests DISCOVERY_TIMEOUT 60)
if(MOCAPDB_RUNTIME_ONLY)
  return()  # the other modules are not built
endif()

add_executable(importers_tests
  importers/bvh_test.cc
  importers/bvh_decimals_test.cc
  importers/bvh_digits_test.cc
  importers/bvh_channel_formats_test.cc
  importers/bvh_errors_test.cc
  importers/bvh_shared_data_test.cc
  importers/codec_shared_data_test.cc
  importers/file_io_test.cc
  importers/gltf_accessors_test.cc
  importers/gltf_meshopt_test.cc
  importers/gltf_test.cc
  importers/import_test.cc
  importers/limits_test.cc
)
target_link_libraries(importers_tests PRIVATE mocapdb::importers mocapdb_test_support
                      nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer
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
add_test(NAME cli.list_assets_json COMMAND mocapdb list ${PROJECT_SOURCE_DIR}/assets --json)
set_tests_properties(cli.list_assets_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"frames\": 61,[^}]*\"joints\": 21,[^}]*\"content\": \"walk\",[^}]*},[^{]*\"name\": \"walk_001\".*\"format\": \"gltf\"")
add_test(NAME cli.list_bad_file COMMAND mocapdb list ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.bvh)
set_tests_properties(cli.list_bad_file PROPERTIES WILL_FAIL TRUE)

# Search from the command line: a bundled clip finds its own kind, in JSON; errors are errors.
add_test(NAME cli.bake_assets_for_query
  COMMAND mocapdb bake ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb ${PROJECT_SOURCE_DIR}/assets)
set_tests_properties(cli.bake_assets_for_query PROPERTIES FIXTURES_SETUP query_db)
add_test(NAME cli.query_file_json
  COMMAND mocapdb query ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb
          ${PROJECT_SOURCE_DIR}/assets/bvh/wave_002.bvh --frames 10:50 --top 3 --json)
set_tests_properties(cli.query_file_json PROPERTIES FIXTURES_REQUIRED query_db
  PASS_REGULAR_EXPRESSION "\"clip\": \"wave_002\",.*\"end_frame\": 50,.*\"start_frame\": 10.*\"timings_ms\"")
add_test(NAME cli.query_empty_range
  COMMAND mocapdb query ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb walk_001 --frames 20:20)
set_tests_properties(cli.query_empty_range PROPERTIES FIXTURES_REQUIRED query_db WILL_FAIL TRUE)
add_test(NAME cli.query_unmatched_skeleton
  COMMAND mocapdb query ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb
          ${CMAKE_CURRENT_SOURCE_DIR}/data/no_hands.bvh)
set_tests_properties(cli.query_unmatched_skeleton PROPERTIES FIXTURES_REQUIRED query_db WILL_FAIL TRUE)
# --label: a kick among the walks finds walks only; a label no clip has is an error, named.
add_test(NAME cli.query_label_json
  COMMAND mocapdb query ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb kick_002
          --label content=walk --top 3 --json)
set_tests_properties(cli.query_label_json PROPERTIES FIXTURES_REQUIRED query_db
  PASS_REGULAR_EXPRESSION "\"eligible_clips\": 4,.*\"results\": \\[[^]]*\"clip\": \"walk_"
  FAIL_REGULAR_EXPRESSION "\"content\": \"(kick|run|jump|wave|turn)\"")
add_test(NAME cli.query_label_unknown
  COMMAND mocapdb query ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb kick_002
          --label content=wlak)
set_tests_properties(cli.query_label_unknown PROPERTIES FIXTURES_REQUIRED query_db
  PASS_REGULAR_EXPRESSION "query_assets.mocapdb: --label 'content=wlak': no clip of the database has it")
# File names that are not UTF-8 in every --json output.
add_test(NAME cli.json_non_utf8_names COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/baker/json_names.sh
  $<TARGET_FILE:mocapdb> ${PROJECT_SOURCE_DIR}/assets/bvh/walk_001.bvh
  ${CMAKE_CURRENT_BINARY_DIR}/json_names)
# An --out folder that cannot be made fails before the benchmark runs, with the reason.
add_test(NAME cli.bench_query_bad_out COMMAND mocapdb bench query ${PROJECT_SOURCE_DIR}/assets/bvh
  --out ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.bvh/out --repeat 0 --takes 0)
set_tests_properties(cli.bench_query_bad_out PROPERTIES
  PASS_REGULAR_EXPRESSION "truncated.bvh/out: cannot create the output folder \\(Not a directory\\)")
add_test(NAME cli.query_not_a_database
  COMMAND mocapdb query ${CMAKE_CURRENT_SOURCE_DIR}/data/no_hands.bvh walk_001)
set_tests_properties(cli.query_not_a_database PROPERTIES WILL_FAIL TRUE)
# The retrieval benchmark runs end to end on the bundled clips (two folders, both, repeated, the
# BVH clips at 4x their rate, evaluated with their labels, and both joined into long takes), with
# the configurations of fewer results.
add_test(NAME bench.query_assets
  COMMAND mocapdb bench query ${PROJECT_SOURCE_DIR}/assets/bvh ${PROJECT_SOURCE_DIR}/assets/gltf
          --labels ${PROJECT_SOURCE_DIR}/assets/labels.csv --repeat 2 --repeat-queries 5
          --rate-multiple 4 --out ${CMAKE_CURRENT_BINARY_DIR}/bench_query)
set_tests_properties(bench.query_assets PROPERTIES
  PASS_REGULAR_EXPRESSION "proposed, top 1 .*bvh \\+ gltf x2.*bvh at 4x its frame rate: 18 clips[^\n]*, 18 queries;.*long takes \\(20 clips each\\): 2 clips.*long takes at 4x \\(20 clips each\\): 2 clips.*wrote")

# The benchmark runs and every method in it round-trips exactly (no timing is asserted).
if(MOCAPDB_BUILD_BENCH)
  add_test(NAME bench.codec_bench_assets
    COMMAND codec_bench ${PROJECT_SOURCE_DIR}/assets/bvh --no-ablation)
  set_tests_properties(bench.codec_bench_assets PROPERTIES
    PASS_REGULAR_EXPRESSION "mocapdb \\(best\\) .* yes"
    FAIL_REGULAR_EXPRESSION " NO\n")
  # The same files printed from doubles (more digits than float32 keeps): every method, mocapdb
  # with the digits its blobs carry, still gives them back exactly.
  add_test(NAME bench.codec_bench_double_printed_assets
    COMMAND codec_bench ${PROJECT_SOURCE_DIR}/assets/bvh --double-printed --no-ablation)
  set_tests_properties(bench.codec_bench_double_printed_assets PROPERTIES
    PASS_REGULAR_EXPRESSION "re-printed from doubles.*mocapdb \\(best\\) .* yes"
    FAIL_REGULAR_EXPRESSION " NO\n")
  # Clips shorter than a second: the window timing says so instead of summarizing no windows.
  add_test(NAME bench.codec_bench_short_clips
    COMMAND codec_bench ${CMAKE_CURRENT_SOURCE_DIR}/data/no_hands.bvh --no-ablation)
  set_tests_properties(bench.codec_bench_short_clips PROPERTIES
    PASS_REGULAR_EXPRESSION "mocapdb \\(best\\) .* yes.*no clip lasts a second, nothing timed"
    FAIL_REGULAR_EXPRESSION " NO\n")
  add_test(NAME bench.bake_bench_assets COMMAND bake_bench ${PROJECT_SOURCE_DIR}/assets
    --out ${CMAKE_CURRENT_BINARY_DIR}/bake_bench.mocapdb)
  set_tests_properties(bench.bake_bench_assets PROPERTIES PASS_REGULAR_EXPRESSION "paper DB1")
  # Poses given as a rig's own feature points in metres find the clip playing (the bundled set
  # has BVH and glTF twins of each take, which a lookup may take for it).
  add_test(NAME bench.lookup_bench_points_assets
    COMMAND lookup_bench ${PROJECT_SOURCE_DIR}/assets --points)
  # The clip playing left out of each lookup, as at a clip's end: another clip is found.
  add_test(NAME bench.lookup_bench_leave_out_assets
    COMMAND lookup_bench ${PROJECT_SOURCE_DIR}/assets --leave-out-playing)
  set_tests_properties(bench.lookup_bench_leave_out_assets PROPERTIES PASS_REGULAR_EXPRESSION
    "clip playing left out.*found another clip to go on with in (9[0-9]|100)\\.[0-9]% of lookups")
  # The best eight continuations asked for, and those within twice the best cost: the best of
  # them is still the clip playing.
  add_test(NAME bench.lookup_bench_candidates_assets
    COMMAND lookup_bench ${PROJECT_SOURCE_DIR}/assets --candidates 8)
  set_tests_properties(bench.lookup_bench_candidates_assets PROPERTIES PASS_REGULAR_EXPRESSION
    "8 candidates,.*found the clip being played in (9[0-9]|100)\\.[0-9]% of lookups")
  add_test(NAME bench.lookup_bench_close_candidates_assets
    COMMAND lookup_bench ${PROJECT_SOURCE_DIR}/assets --candidates 8 --cost-factor 2)
  set_tests_properties(bench.lookup_bench_close_candidates_assets PROPERTIES
    PASS_REGULAR_EXPRESSION
    "8 candidates within 2x the best.*found the clip being played in (9[0-9]|100)\\.[0-9]% of lookups")
  # At four times the clips' rate, compared every fourth frame: still the clip playing, its frame.
  add_test(NAME bench.lookup_bench_faster_assets
    COMMAND lookup_bench ${PROJECT_SOURCE_DIR}/assets/bvh --rate-multiple 4)
  set_tests_properties(bench.lookup_bench_faster_assets PROPERTIES PASS_REGULAR_EXPRESSION
    "found the clip being played in (9[0-9]|100)\\.[0-9]% of lookups; frame error p50 [0-2]\\.")
  set_tests_properties(bench.lookup_bench_points_assets PROPERTIES PASS_REGULAR_EXPRESSION
    "found the clip being played in (9[0-9]|100)\\.[0-9]% of lookups.*push_points")
endif()

# The sources follow .clang-format.
add_test(NAME style.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)

add_executable(baker_tests baker/clustering_test.cc baker/database_test.cc baker/damage_test.cc
  baker/database_format_test.cc baker/interrupt_test.cc baker/load_test.cc baker/search_test.cc
  baker/search_shared_data_test.cc baker/feature_frame_test.cc baker/root_motion_test.cc baker/database_source_test.cc baker/source_record_test.cc
  baker/bvh_record_test.cc baker/unindexed_test.cc baker/frame_rate_test.cc)
find_package(Threads REQUIRED)
target_link_libraries(baker_tests PRIVATE mocapdb::baker mocapdb_test_support GTest::gtest_main Threads::Threads
                      mocapdb_warnings)
target_compile_definitions(baker_tests PRIVATE MOCAPDB_CLI="$<TARGET_FILE:mocapdb>")
add_dependencies(baker_tests mocapdb)
gtest_discover_tests(baker_tests DISCOVERY_TIMEOUT 60)

# Steady-state searches, playback and matching allocate nothing: counted by replacing the global
# operator new, so in an executable of its own (the others keep the sanitizers' new/delete checks).
add_executable(allocation_tests baker/allocation_test.cc)
target_link_libraries(allocation_tests PRIVATE mocapdb::baker mocapdb_test_support
                      GTest::gtest_main mocapdb_warnings)
gtest_discover_tests(allocation_tests DISCOVERY_TIMEOUT 60)

# The database commands on the bundled assets: bake, info, verify, extract (BVH byte for byte).
set(DB ${CMAKE_CURRENT_BINARY_DIR}/cli_assets.mocapdb)
add_test(NAME cli.bake_assets COMMAND mocapdb bake ${DB} ${PROJECT_SOURCE_DIR}/assets)
set_tests_properties(cli.bake_assets PROPERTIES FIXTURES_SETUP cli_db
  PASS_REGULAR_EXPRESSION "24 clips from 24 files")
add_test(NAME cli.bake_skip_failed COMMAND mocapdb bake --skip-failed
  ${CMAKE_CURRENT_BINARY_DIR}/cli_skip.mocapdb ${PROJECT_SOURCE_DIR}/assets/bvh/walk_001.bvh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.bvh)
set_tests_properties(cli.bake_skip_failed PROPERTIES
  PASS_REGULAR_EXPRESSION "skipped 1 of 2 files")
add_test(NAME cli.bake_json COMMAND mocapdb bake --json --skip-failed
  ${CMAKE_CURRENT_BINARY_DIR}/cli_json.mocapdb ${PROJECT_SOURCE_DIR}/assets/bvh/walk_001.bvh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/truncated.bvh)
set_tests_properties(cli.bake_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"clips\": 1,.*\"files_skipped\": 1,.*\"section_bytes\": {[ \n]*\"compressed\": [1-9][0-9]*,.*\"skipped\": \\[[ \n]*\"[^\"]*truncated\\.bvh:12: file ends")
add_test(NAME cli.info_json COMMAND mocapdb info ${DB} --json)
set_tests_properties(cli.info_json PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "\"clips\": 24")
add_test(NAME cli.info_clips COMMAND mocapdb info ${DB} --clips)
set_tests_properties(cli.info_clips PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "jump_001 +[0-9]+ +[0-9]+ +61 +30\\.00 +[1-9][0-9]* +[1-9][0-9]* +[0-9]+ +[0-9.]+%  content=jump take=001")
add_test(NAME cli.info_clips_json COMMAND mocapdb info ${DB} --clips --json)
set_tests_properties(cli.info_clips_json PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "\"clip_table\".*\"name\": \"wave_004\",[ \n]*\"original_bytes\": [1-9]")
add_test(NAME cli.info_feature_joints COMMAND mocapdb info ${DB})
set_tests_properties(cli.info_feature_joints PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "features on left_hand 'LeftHand' right_hand 'RightHand' left_foot 'LeftFoot' right_foot 'RightFoot' head 'Head', up \\+y, legs 94\\.8167")
add_test(NAME cli.bake_bad_up_axis
  COMMAND mocapdb bake ${CMAKE_CURRENT_BINARY_DIR}/never.mocapdb ${PROJECT_SOURCE_DIR}/assets/bvh --up-axis w)
set_tests_properties(cli.bake_bad_up_axis PROPERTIES
  PASS_REGULAR_EXPRESSION "--up-axis 'w': expected auto, \\+x")
add_test(NAME cli.query_bad_up_axis
  COMMAND mocapdb query ${DB} ${PROJECT_SOURCE_DIR}/assets/bvh/walk_001.bvh --up-axis q)
set_tests_properties(cli.query_bad_up_axis PROPERTIES FIXTURES_REQUIRED cli_db
  PASS_REGULAR_EXPRESSION "--up-axis 'q': expected auto")
add_test(NAME cli.verify COMMAND mocapdb verify ${DB})
set_tests_properties(cli.verify PROPERTIES FIXTURES_REQUIRED cli_db)
add_test(NAME cli.extract_byte_exact COMMAND ${CMAKE_COMMAND} -DMOCAPDB=$<TARGET_FILE:mocapdb>
  -DDB=${DB} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_extracted
  "-DORIGINALS=${PROJECT_SOURCE_DIR}/assets/bvh/*.bvh|${PROJECT_SOURCE_DIR}/assets/gltf/*.gltf"
  -DMIN_COUNT=24 -P ${CMAKE_CURRENT_SOURCE_DIR}/baker/extract_compare.cmake)
set_tests_properties(cli.extract_byte_exact PROPERTIES FIXTURES_REQUIRED cli_db)
# gltfpack's files (external .bin buffers, a .glb, meshopt-compressed views) come back the same.
set(GLTFPACK ${CMAKE_CURRENT_SOURCE_DIR}/data/gltfpack)
add_test(NAME cli.bake_gltfpack COMMAND mocapdb bake ${CMAKE_CURRENT_BINARY_DIR}/gltfpack.mocapdb ${GLTFPACK})
set_tests_properties(cli.bake_gltfpack PROPERTIES FIXTURES_SETUP gltfpack_db)
add_test(NAME cli.extract_gltfpack_byte_exact COMMAND ${CMAKE_COMMAND} -DMOCAPDB=$<TARGET_FILE:mocapdb>
  -DDB=${CMAKE_CURRENT_BINARY_DIR}/gltfpack.mocapdb -DOUT=${CMAKE_CURRENT_BINARY_DIR}/gltfpack_extracted
  "-DORIGINALS=${GLTFPACK}/*.gltf|${GLTFPACK}/*.bin|${GLTFPACK}/*.glb"
  -DMIN_COUNT=5 -P ${CMAKE_CURRENT_SOURCE_DIR}/baker/extract_compare.cmake)
set_tests_properties(cli.extract_gltfpack_byte_exact PROPERTIES FIXTURES_REQUIRED gltfpack_db)
# The shared glTF samples, RiggedSimple among them (two bones: no hands, feet or head, stored
# unindexed), all bake and come back byte for byte.
if(EXISTS ${MOCAPDB_SHARED_DATA}/gltf/RiggedSimple.gltf OR "$ENV{CI}" STREQUAL "true")
  add_test(NAME cli.bake_shared_gltf
    COMMAND mocapdb bake ${CMAKE_CURRENT_BINARY_DIR}/shared_gltf.mocapdb ${MOCAPDB_SHARED_DATA}/gltf)
  set_tests_properties(cli.bake_shared_gltf PROPERTIES FIXTURES_SETUP shared_gltf_db)
  add_test(NAME cli.extract_shared_gltf_byte_exact COMMAND ${CMAKE_COMMAND}
    -DMOCAPDB=$<TARGET_FILE:mocapdb> -DDB=${CMAKE_CURRENT_BINARY_DIR}/shared_gltf.mocapdb
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/shared_gltf_extracted
    "-DORIGINALS=${MOCAPDB_SHARED_DATA}/gltf/*.gltf" -DMIN_COUNT=3
    -P ${CMAKE_CURRENT_SOURCE_DIR}/baker/extract_compare.cmake)
  set_tests_properties(cli.extract_shared_gltf_byte_exact PROPERTIES FIXTURES_REQUIRED shared_gltf_db)
  add_test(NAME cli.info_shared_gltf_unindexed
    COMMAND mocapdb info ${CMAKE_CURRENT_BINARY_DIR}/shared_gltf.mocapdb --clips)
  set_tests_properties(cli.info_shared_gltf_unindexed PROPERTIES FIXTURES_REQUIRED shared_gltf_db
    PASS_REGULAR_EXPRESSION "skeleton of 4 joints, no features.*\nRiggedSimple +- +2 +50 ")
endif()
# The same for the shared Fox, written by gltfpack when the test runs (scripts/setup.sh installs
# it; without it the test is left out, except in CI).
find_program(GLTFPACK_EXECUTABLE gltfpack)
if(GLTFPACK_EXECUTABLE)
  add_test(NAME cli.gltfpack_shared_fox COMMAND ${CMAKE_COMMAND} -DMOCAPDB=$<TARGET_FILE:mocapdb>
    -DGLTFPACK=${GLTFPACK_EXECUTABLE} -DSHARED=${MOCAPDB_SHARED_DATA}
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/gltfpack_fox -P ${CMAKE_CURRENT_SOURCE_DIR}/importers/gltfpack_shared.cmake)
  set_tests_properties(cli.gltfpack_shared_fox PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
elseif("$ENV{CI}" STREQUAL "true")
  message(FATAL_ERROR "gltfpack not found (scripts/setup.sh installs it)")
endif()
# A glTF file given to the bake twice is two files in the database, each with its own record.
add_test(NAME cli.bake_gltf_twice COMMAND mocapdb bake ${CMAKE_CURRENT_BINARY_DIR}/gltf_twice.mocapdb
  ${PROJECT_SOURCE_DIR}/assets/gltf/walk_004.gltf ${PROJECT_SOURCE_DIR}/assets/gltf/walk_004.gltf)
set_tests_properties(cli.bake_gltf_twice PROPERTIES FIXTURES_SETUP gltf_twice)
add_test(NAME cli.verify_gltf_twice COMMAND mocapdb verify ${CMAKE_CURRENT_BINARY_DIR}/gltf_twice.mocapdb)
set_tests_properties(cli.verify_gltf_twice PROPERTIES FIXTURES_REQUIRED gltf_twice
  PASS_REGULAR_EXPRESSION "ok \\(2 clips")
add_test(NAME cli.verify_foreign_file COMMAND mocapdb verify ${PROJECT_SOURCE_DIR}/assets/labels.csv)
set_tests_properties(cli.verify_foreign_file PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.extract_unknown_clip COMMAND mocapdb extract ${DB} --out ${CMAKE_CURRENT_BINARY_DIR}/none --clip nope)
set_tests_properties(cli.extract_unknown_clip PROPERTIES FIXTURES_REQUIRED cli_db WILL_FAIL TRUE)

# The engine plugin: a C host loads it with dlopen and plays, matches and checks allocations;
# only mocapdb_ symbols leave the library; every C function, error paths included.
add_test(NAME plugin.c_host
  COMMAND mocapdb_c_host $<TARGET_FILE:mocapdb_plugin> ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb
          kick_002)
set_tests_properties(plugin.c_host PROPERTIES FIXTURES_REQUIRED query_db
  PASS_REGULAR_EXPRESSION "c host: all checks passed")
add_test(NAME plugin.exports_only_c_interface
  COMMAND ${CMAKE_COMMAND} -DLIBRARY=$<TARGET_FILE:mocapdb_plugin>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/plugin/check_exports.cmake)
# The C interface's struct layouts and function table, pinned at compile time (C11).
add_executable(plugin_abi_layout plugin/abi_layout_test.c)
target_include_directories(plugin_abi_layout PRIVATE ${PROJECT_SOURCE_DIR}/plugin/include)
target_compile_options(plugin_abi_layout PRIVATE -std=c11 -Wall -Wextra -Wpedantic
                       $<$<BOOL:${MOCAPDB_WERROR}>:-Werror>)
add_test(NAME plugin.abi_layout COMMAND plugin_abi_layout)
set_tests_properties(plugin.abi_layout PROPERTIES PASS_REGULAR_EXPRESSION "layouts as pinned")
add_executable(plugin_tests plugin/plugin_test.cc plugin/database_api_test.cc
                            plugin/search_api_test.cc plugin/root_motion_api_test.cc
                            plugin/matcher_candidates_api_test.cc)
target_link_libraries(plugin_tests PRIVATE mocapdb_plugin mocapdb::baker mocapdb_test_support
                      GTest::gtest_main mocapdb_warnings)
gtest_discover_tests(plugin_tests DISCOVERY_TIMEOUT 60)

# The sample app: its state and scene without a window, then screenshots under Xvfb checked for
# the UI panel and Figure 3's colors (and, as a control, a screenshot without a search has none
# of those colors). One test at a time uses an X server.
if(MOCAPDB_BUILD_SAMPLES)
  add_executable(sample_app_tests sample_app/app_test.cc)
  target_link_libraries(sample_app_tests PRIVATE mocapdb_sample_core mocapdb::baker
                        mocapdb_test_support GTest::gtest_main mocapdb_warnings)
  gtest_discover_tests(sample_app_tests DISCOVERY_TIMEOUT 60)

  add_executable(check_screenshot sample_app/check_screenshot.cc)
  target_link_libraries(check_screenshot PRIVATE PkgConfig::STB mocapdb_warnings)
  set(SHOT_DB ${CMAKE_CURRENT_BINARY_DIR}/query_assets.mocapdb)
  function(mocapdb_screenshot_test name args colors)
    add_test(NAME sample_app.${name} COMMAND ${CMAKE_COMMAND}
      -DAPP=$<TARGET_FILE:sample_app> -DCHECKER=$<TARGET_FILE:check_screenshot>
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/screenshot_${name}.png -DWIDTH=1280 -DHEIGHT=720
      "-DARGS=${args}" "-DCOLORS=${colors}" ${ARGN}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/sample_app/screenshot_test.cmake)
    set_tests_properties(sample_app.${name} PROPERTIES FIXTURES_REQUIRED query_db
                         RESOURCE_LOCK xvfb)
  endfunction()
  mocapdb_screenshot_test(search_screenshot
    "${SHOT_DB};--query;wave_002;--query-frames;10:50;--search;--method;nofilter;--top;6;--time;0.5"
    "red;blue;green")
  mocapdb_screenshot_test(file_query_screenshot
    "${SHOT_DB};--query-file;${PROJECT_SOURCE_DIR}/assets/gltf/kick_004.gltf;--search;--top;2"
    "red;blue")
  mocapdb_screenshot_test(no_search_has_no_result_colors "${SHOT_DB};--query;walk_001"
    "no-red;no-blue;no-green")
  # Motion matching for 5 s: one figure (the clip playing), going on from clip to clip.
  mocapdb_screenshot_test(motion_matching_screenshot "${SHOT_DB};--query;walk_001;--match;5"
    "no-red;no-blue;no-green")
  mocapdb_screenshot_test(bad_database_shows_error "/nonexistent/none.mocapdb" ""
    "-DEXPECT_STDERR=cannot open database /nonexistent/none.mocapdb")
endif()
