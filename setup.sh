#!/usr/bin/env bash
# Sets up a Debian 12 machine for gpusim and builds it:
#   ./setup.sh              install the packages (once), configure and build ./build
#   ./setup.sh --deps-only  install the packages only
# Safe to run again: it installs only what is missing and rebuilds incrementally.
set -euo pipefail
cd "$(dirname "$0")"

packages=(
  # toolchain
  build-essential cmake pkg-config git clang-format
  # the simulator's libraries
  libsystemc-dev libglm-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev
  glslang-dev glslang-tools spirv-tools libsnappy-dev libpng-dev libyaml-cpp-dev
  libcli11-dev nlohmann-json3-dev libgles-dev libegl-dev libgl-dev libglx-dev libopengl-dev libx11-dev
  # the GL registry (gl.xml): the driver takes each entry point's aliases
  khronos-api python3
  # capturing traces and Mesa's reference frames (traces/capture.sh)
  apitrace glmark2-es2-x11 mesa-utils libgl1-mesa-dri xvfb xauth
  # the conformance tests (tests/conformance/piglit.py): piglit's shader_runner
  piglit
  # analysis/ (run with /usr/bin/python3)
  python3-matplotlib python3-numpy python3-yaml
  # gpusim sweep --slurm, and the test that brings up a one-node Slurm
  slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup.sh: installing ${missing[*]}"
  $sudo apt-get update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi

[ "${1:-}" = "--deps-only" ] && exit 0

cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build -j"$(nproc)"
echo "setup.sh: built ./build/gpusim"
