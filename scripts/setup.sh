#!/usr/bin/env bash
# Installs the Debian packages mocapdb needs, skipping those already installed.
# Usage: scripts/setup.sh   (as root, or with sudo available)
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git clang-format
  libeigen3-dev          # runtime: linear algebra
  libtinygltf-dev        # importers: glTF
  libmeshoptimizer-dev   # importers: glTF buffer views compressed by gltfpack (EXT_meshopt_compression)
  gltfpack               # tests: glTF files as gltfpack writes them, from the shared data
  nlohmann-json3-dev     # JSON (tinygltf, CLI output)
  libstb-dev             # tinygltf's image headers
  libcli11-dev           # command-line options
  libxxhash-dev          # codec blob hash (header-only use)
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev       # benchmarks
  liblzma-dev libzstd-dev libbz2-dev libfpzip-dev libzfp-dev libblosc-dev  # codec_bench peers
  libglfw3-dev libimgui-dev libgl-dev    # sample_app: window, UI (with its GLFW/OpenGL3 backends), GL
  xvfb xauth libgl1-mesa-dri libglx-mesa0  # sample_app's screenshot tests: X server, software GL
  clang libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer (and its sanitizer runtimes)
  g++-aarch64-linux-gnu qemu-user googletest  # scripts/test_aarch64.sh: the runtime on 64-bit ARM
  g++-mingw-w64-x86-64-posix wine64  # scripts/test_windows.sh: the runtime on 64-bit Windows
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
