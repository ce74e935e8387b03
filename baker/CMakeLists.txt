# The offline baker library (database construction) and the command-line tool.
add_library(mocapdb_baker src/bake.cc src/bvh_record.cc src/clustering.cc src/source_record.cc
            src/takes.cc src/zstd_frame.cc)
add_library(mocapdb::baker ALIAS mocapdb_baker)
target_include_directories(mocapdb_baker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)  # glTF source records, packed BVH records
# nlohmann-json is public: json_text.h, the tools' JSON output, is in the baker's headers.
target_link_libraries(mocapdb_baker PUBLIC mocapdb::importers nlohmann_json::nlohmann_json
                      PRIVATE Threads::Threads PkgConfig::ZSTD mocapdb_warnings)

add_executable(mocapdb cli/main.cc cli/list_command.cc cli/db_commands.cc cli/query_command.cc
               cli/bench_query_command.cc cli/bench_query_report.cc)
target_link_libraries(mocapdb PRIVATE mocapdb::baker mocapdb::importers CLI11::CLI11
                      nlohmann_json::nlohmann_json mocapdb_warnings)
