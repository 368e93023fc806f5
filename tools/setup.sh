#!/usr/bin/env bash
# Installs what pcvr needs to build and test, from Debian's packages; does nothing when all is there.
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config git
  libglfw3-dev libglm-dev libepoxy-dev libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  libopenimageio-dev nlohmann-json3-dev libcli11-dev libpugixml-dev libproj-dev libcurl4-openssl-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libopenxr-dev xvfb xauth
  clang libclang-rt-14-dev
  libfreetype-dev fonts-dejavu-core
  gnuplot-nox
  libtinygltf-dev libtinyobjloader-dev libmeshoptimizer-dev libstb-dev
  libcpp-httplib-dev chromium chromium-driver openssl
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "pcvr setup: installing ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
