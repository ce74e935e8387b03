#!/usr/bin/env bash
# The runtime on 64-bit Windows, the first platform of most engines: built with Debian's
# MinGW-w64 cross toolchain (cmake/x86_64-w64-mingw32.cmake; MOCAPDB_RUNTIME_ONLY, so only the
# runtime and its tests, GoogleTest from its sources) and its tests run under Wine. There the
# database file is read through the Win32 API (runtime/src/database_source.cc) and the runtime
# is built by another compiler's headers and C library.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cmake -S . -B build-mingw -DCMAKE_TOOLCHAIN_FILE=cmake/x86_64-w64-mingw32.cmake \
  -DMOCAPDB_RUNTIME_ONLY=ON -DMOCAPDB_GTEST_SOURCE=/usr/src/googletest -DMOCAPDB_WERROR=ON >/dev/null
# Wine's own state stays in the build folder, quiet; the first start creates it. One wineserver,
# and the Windows services its first process starts, serve the build's test listing and every
# test, and are stopped at the end: no test then starts while a server shuts down, and no
# service holds a test's output open (ctest would wait for it).
export WINEPREFIX="$PWD/build-mingw/wine" WINEDEBUG=-all
mkdir -p "$WINEPREFIX"
/usr/lib/wine/wineserver -p
trap '/usr/lib/wine/wineserver -k || true' EXIT
if ! /usr/lib/wine/wine64 cmd.exe /c exit </dev/null >/dev/null 2>&1; then
  echo "test_windows: Wine does not start a Windows program (WINEPREFIX=$WINEPREFIX)" >&2
  exit 1
fi
cmake --build build-mingw -j"$(nproc)" --target runtime_tests
# Each test takes seconds: a hang fails in two minutes rather than ctest's 25.
scripts/ctest_no_skips.sh --test-dir build-mingw --output-on-failure -j"$(nproc)" --timeout 120
