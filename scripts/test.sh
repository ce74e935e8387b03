#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest.
# Tests that read ../shared/data skip when it is missing, and fail when CI=true (as does any
# skipped test: scripts/ctest_no_skips.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
scripts/ctest_no_skips.sh --test-dir build --output-on-failure -j"$(nproc)"
