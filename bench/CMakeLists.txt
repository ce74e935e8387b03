# Codec benchmark against general-purpose and float compressors (README "Compression").
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZMA REQUIRED IMPORTED_TARGET liblzma)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET blosc)
find_package(BZip2 REQUIRED)
find_package(fpzip REQUIRED)
find_package(zfp REQUIRED)
add_executable(codec_bench codec_bench.cc peers.cc)
target_link_libraries(codec_bench PRIVATE mocapdb::baker CLI11::CLI11
  nlohmann_json::nlohmann_json PkgConfig::LZMA PkgConfig::ZSTD PkgConfig::BLOSC BZip2::BZip2
  fpzip::fpzip zfp::zfp mocapdb_warnings)

add_executable(bake_bench bake_bench.cc peers.cc)
target_link_libraries(bake_bench PRIVATE mocapdb::baker CLI11::CLI11 nlohmann_json::nlohmann_json
  PkgConfig::LZMA PkgConfig::ZSTD PkgConfig::BLOSC BZip2::BZip2 fpzip::fpzip zfp::zfp
  mocapdb_warnings)

# Motion-matching lookup latency through the engine plugin's C interface.
add_executable(lookup_bench lookup_bench.cc)
target_link_libraries(lookup_bench PRIVATE mocapdb_plugin mocapdb::baker CLI11::CLI11
  nlohmann_json::nlohmann_json mocapdb_warnings)
