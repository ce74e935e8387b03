#!/usr/bin/env bash
# Runs ctest with the given arguments. Under CI=true a skipped test fails the run too: a test
# skips when its shared data is missing, and gtest skips every test of a suite whose
# SetUpTestSuite failed, which ctest would otherwise count as passed.
set -euo pipefail
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
ctest "$@" | tee "$log"
if [ "${CI:-}" = "true" ] && grep -q "The following tests did not run" "$log"; then
  echo "error: tests were skipped (listed above); under CI every test must run" >&2
  exit 1
fi
