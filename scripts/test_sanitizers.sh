#!/usr/bin/env bash
# The whole ctest suite under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/), then
# the concurrency tests under ThreadSanitizer (build-tsan/). Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs="$(nproc)"
# Line tables only and light optimization: reports keep file:line, builds and runs stay short.
FLAGS="-O1 -g1"

cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$FLAGS" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$FLAGS" -DMOCAPDB_WERROR=ON \
  -DMOCAPDB_SANITIZE=address,undefined >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1" \
UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp" \
  scripts/ctest_no_skips.sh --test-dir build-asan --output-on-failure -j"$jobs"

# Threads: database and search sharing, the plugin's per-thread errors and lookup worker, bakes on
# many threads, the load test.
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$FLAGS" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$FLAGS" -DMOCAPDB_WERROR=ON \
  -DMOCAPDB_SANITIZE=thread -DMOCAPDB_BUILD_BENCH=OFF -DMOCAPDB_BUILD_SAMPLES=OFF >/dev/null
cmake --build build-tsan -j"$jobs" --target baker_tests plugin_tests
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1" \
  scripts/ctest_no_skips.sh --test-dir build-tsan --output-on-failure -j"$jobs" \
  -R 'ManyThreads|PerThread|Worker|WhateverTheThreads|^Load\.|InTheBackground'
