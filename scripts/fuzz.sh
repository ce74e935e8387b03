#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer) into
# build-fuzz/, replays every saved regression input, then fuzzes each target for FUZZ_SECONDS
# (default 60) from its seed corpus. Fails on any crash, hang (30 s per input), leak, sanitizer
# report or memory over 2 GB; the failing input is saved in build-fuzz/artifacts/TARGET/ (copy it
# into tests/fuzz/regressions/TARGET/ with the fix).
# Usage: scripts/fuzz.sh [target...]   (targets: bvh gltf codec database source_record)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${FUZZ_SECONDS:-60}"
# An input at the documented limits is legitimate work, not a hang: a glTF animation resampled to
# just under 10 million frames takes 1.1 s in a release build and 11 s under the sanitizers here.
TIMEOUT=30
TARGETS=("$@")
if ((${#TARGETS[@]} == 0)); then TARGETS=(bvh gltf codec database source_record); fi

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMOCAPDB_WERROR=ON \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1" \
  -DMOCAPDB_SANITIZE=address,undefined -DMOCAPDB_BUILD_FUZZERS=ON -DMOCAPDB_BUILD_TESTS=OFF \
  -DMOCAPDB_BUILD_BENCH=OFF -DMOCAPDB_BUILD_SAMPLES=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "${TARGETS[@]/#/fuzz_}"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
for t in "${TARGETS[@]}"; do
  bin="build-fuzz/tests/fuzz/fuzz_$t"
  artifacts="build-fuzz/artifacts/$t/"
  work="build-fuzz/corpus/$t"  # new inputs go here, not into the repository
  mkdir -p "$artifacts" "$work"
  regressions=(tests/fuzz/regressions/"$t"/*)
  if [ -e "${regressions[0]}" ]; then
    echo "fuzz $t: replaying ${#regressions[@]} regression inputs"
    "$bin" -timeout="$TIMEOUT" -rss_limit_mb=2048 "${regressions[@]}" >/dev/null 2>"$artifacts/replay.log" || {
      cat "$artifacts/replay.log"
      echo "fuzz $t: a regression input fails again" >&2
      exit 1
    }
  fi
  echo "fuzz $t: ${SECONDS_EACH} s"
  "$bin" "$work" "tests/fuzz/corpus/$t" -max_total_time="$SECONDS_EACH" -timeout="$TIMEOUT" \
    -rss_limit_mb=2048 -max_len=8192 -artifact_prefix="$artifacts" -print_final_stats=1 \
    >"$artifacts/fuzz.log" 2>&1 || {
    tail -60 "$artifacts/fuzz.log"
    echo "fuzz $t: FAILED (input saved in $artifacts)" >&2
    exit 1
  }
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$artifacts/fuzz.log" | tr '\n' ' '
  echo
done
echo "fuzz: all targets clean"
