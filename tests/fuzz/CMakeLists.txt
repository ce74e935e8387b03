# libFuzzer targets (clang): scripts/fuzz.sh builds them with AddressSanitizer and
# UndefinedBehaviorSanitizer and runs each for a bounded time from its seed corpus in corpus/.
# Inputs that once crashed live in regressions/ and are replayed by every run.
find_package(PkgConfig REQUIRED)
foreach(target bvh gltf codec database source_record)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE mocapdb::importers mocapdb_warnings)
endforeach()
target_link_libraries(fuzz_database PRIVATE mocapdb::baker)  # the BVH re-export (ReadBvhFormat)
target_link_libraries(fuzz_source_record PRIVATE mocapdb::baker)
target_link_libraries(fuzz_bvh PRIVATE mocapdb::baker)  # packed BVH records
