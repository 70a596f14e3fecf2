#!/usr/bin/env bash
# Installs the Debian packages drape builds with, only those that are missing.
# Safe to run again; used by run-default.sh, test.sh and CI.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev nlohmann-json3-dev libcli11-dev libfmt-dev libstb-dev libtinyobjloader-dev
  opencl-headers ocl-icd-opencl-dev pocl-opencl-icd clinfo
  libopenmpi-dev openmpi-bin
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  pybind11-dev python3-dev python3-numpy python3-pytest python3-jsonschema
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "drape: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
