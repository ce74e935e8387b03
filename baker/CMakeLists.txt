# The offline command-line tool. Later: the baker library (database construction) beside it.
add_executable(mocapdb cli/main.cc cli/list_command.cc)
target_link_libraries(mocapdb PRIVATE mocapdb::importers CLI11::CLI11
                      nlohmann_json::nlohmann_json mocapdb_warnings)
