# Generator of the bundled procedural sample motions (see assets/README.md).
add_executable(mocapdb_make_assets generator/make_assets.cc generator/humanoid.cc)
target_include_directories(mocapdb_make_assets PRIVATE generator)
target_link_libraries(mocapdb_make_assets PRIVATE mocapdb::importers mocapdb_warnings)
