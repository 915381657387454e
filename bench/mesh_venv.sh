#!/usr/bin/env bash
# bench/mesh_venv.sh VENV_DIR
#
# A Python virtual environment for bench/bench_mesh_vs_open3d.py: Open3D from PyPI (the CPU-only
# `open3d-cpu` wheel, which has the same Python API as `open3d` without the CUDA build; OPEN3D_PACKAGE=open3d
# picks the full one) and numpy. Bench-only: the library and its tests never need it. Idempotent: a venv
# whose python already imports open3d is left as it is. On a fresh Debian 12 as root, python3-venv comes
# from Debian's archive. If no wheel exists for this Python, set PYTHON to another interpreter (pyenv).
set -euo pipefail
if [ $# -ne 1 ]; then
    echo "usage: $0 VENV_DIR" >&2
    exit 2
fi
venv=$1
py="$venv/bin/python"
pkg=${OPEN3D_PACKAGE:-open3d-cpu}
if [ -x "$py" ] && "$py" -c "import open3d, numpy" 2>/dev/null; then
    echo "mesh_venv: $venv already has open3d; nothing to do"
    exit 0
fi
# shellcheck source=bench/venv_common.sh
source "$(dirname "$0")/venv_common.sh"
make_venv mesh_venv "$venv" "${PYTHON:-python3}"
if ! "$py" -m pip install --quiet "$pkg" numpy; then
    echo "mesh_venv: no $pkg wheel for $("$py" --version) on PyPI; try PYTHON=<another python> $0 $venv" >&2
    exit 1
fi
# Open3D's Linux wheels load libusb (its sensor module), libGL and libgomp at import time, even headless.
if ! "$py" -c "import open3d" 2>/dev/null && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 libgl1 libgomp1 >/dev/null
fi
"$py" -c "import open3d, numpy; print('mesh_venv: open3d', open3d.__version__)"
