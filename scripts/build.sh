#!/usr/bin/env bash
# Configures and builds mocapdb (Release, warnings as errors) into build/.
# Usage: scripts/build.sh [extra cmake -D options]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMOCAPDB_WERROR=ON "$@" >/dev/null
cmake --build build -j"$(nproc)"
