#!/usr/bin/env bash
# Installs terranav's build and run-time dependencies on Debian 12 (checked on Debian 12 bookworm).
# Idempotent: installs only what is missing; runs as root, or through sudo otherwise.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  mesa-vulkan-drivers libvulkan-dev vulkan-tools vulkan-validationlayers
  glslang-tools glslang-dev spirv-tools
  libeigen3-dev libopencv-dev libegl-dev libgles-dev libopengl-dev libgl-dev
  libgdal-dev gdal-bin libceres-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format
  # The fuzzing tree (tests/fuzz): clang with libFuzzer and the sanitizer runtimes, which
  # clang-14 only recommends (--no-install-recommends would leave them out).
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
)
# Peers that tests and benchmarks compare against (they skip visibly when absent):
# GRASS GIS r.horizon for the horizon renderer, scikit-image's route_through_array for the
# planner's stage 1 (tests/plan/skimage_route.py). TERRANAV_WITH_PEERS=0 leaves them out.
if [[ "${TERRANAV_WITH_PEERS:-1}" == "1" ]]; then
  PACKAGES+=(grass-core python3-skimage)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=()
if [[ "$(id -u)" != "0" ]]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo)
  else
    echo "install-deps: not root and no sudo; install these packages: ${missing[*]}" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
