#!/usr/bin/env bash
# Installs the Debian packages fracvol needs (idempotent) and builds it in ./build.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t packages < tools/packages.txt  # the Debian packages fracvol builds and runs with
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
# -DFRACVOL_MPI=ON: the packages above include OpenMPI, so the MPI ranks are built and tested
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFRACVOL_MPI=ON
cmake --build build -j"$(nproc)"
