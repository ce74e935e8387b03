#!/usr/bin/env bash
# The main job on a fresh machine: install, build, and run mocapdb on the bundled assets.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
build/baker/mocapdb list assets
