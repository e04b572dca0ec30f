#!/usr/bin/env bash
# Installs sluice's build and run dependencies from Debian 12 packages, only if missing (idempotent).
# Arguments: further packages to install the same way (scripts/fuzz.sh: clang and libFuzzer).
set -euo pipefail
pkgs=(build-essential cmake libeigen3-dev libsuitesparse-dev libxsimd-dev libhdf5-dev hdf5-tools doctest-dev
      libtomlplusplus-dev libcli11-dev libfmt-dev libbenchmark-dev
      python3 python3-numpy python3-h5py python3-matplotlib "$@")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "sluice: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
