#!/usr/bin/env bash
# The main job on a fresh machine: install, build, list the bundled assets, bake them into a
# database, describe it, and search it with a part of one clip.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
build/baker/mocapdb list assets
build/baker/mocapdb bake build/assets.mocapdb assets
build/baker/mocapdb info build/assets.mocapdb
build/baker/mocapdb query build/assets.mocapdb assets/bvh/wave_002.bvh --frames 10:50 --top 5
