#!/usr/bin/env bash
# The runtime on 64-bit ARM, where engines ship it too (phones, consoles, Apple silicon): built
# with Debian's cross toolchain (cmake/aarch64-linux-gnu.cmake; MOCAPDB_RUNTIME_ONLY, so only the
# runtime and its tests, GoogleTest from its sources) and its tests run under qemu-user. Without
# SSE2 the codec's symbol search, DTW's paired windows and the feature bounds' box distances take
# their portable paths (runtime/src/simd.h), which the tests check against their references.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake \
  -DMOCAPDB_RUNTIME_ONLY=ON -DMOCAPDB_GTEST_SOURCE=/usr/src/googletest -DMOCAPDB_WERROR=ON >/dev/null
cmake --build build-aarch64 -j"$(nproc)" --target runtime_tests
scripts/ctest_no_skips.sh --test-dir build-aarch64 --output-on-failure -j"$(nproc)"
