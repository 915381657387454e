#!/usr/bin/env bash
# setup.sh: installs skirt's build and test dependencies from Debian's archive, idempotently and
# non-interactively. Safe to run repeatedly; does nothing when everything is already present.
# Usage: setup.sh [extra Debian packages...] (the sanitizer and Rusticl stages add theirs this way)
set -euo pipefail

PKGS=(
  build-essential cmake pkg-config
  ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers pocl-opencl-icd clinfo
  libclblast-dev clblast-utils
  libeigen3-dev libflann-dev liblz4-dev
  googletest libgtest-dev libbenchmark-dev libopenblas-dev
  nlohmann-json3-dev libcli11-dev libfmt-dev libpng-dev zlib1g-dev
  assimp-testmodels
  python3 python3-venv python3-pip
  "$@"
)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[setup] all dependencies present"
fi
