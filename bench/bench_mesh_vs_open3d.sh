#!/usr/bin/env bash
# bench/bench_mesh_vs_open3d.sh OUT_DIR [VENV_DIR [bench_mesh_vs_open3d.py options: --runs 3 --cells ...]]
#
# skirt's mesh reconstruction against Open3D's Poisson on a built-in long-dress frame, in one run: builds
# skirt and bench_mesh (Release), synthesises one long-dress frame (`skirt synth`), makes the Open3D venv
# (bench/mesh_venv.sh; default VENV_DIR=OUT_DIR/venv) and runs bench/bench_mesh_vs_open3d.py, which
# prints the table and writes OUT_DIR/bench_mesh_vs_open3d.json.
set -euo pipefail
if [ $# -lt 1 ]; then
    echo "usage: $0 OUT_DIR [VENV_DIR]" >&2
    exit 2
fi
here=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$1"
out=$(cd "$1" && pwd)
venv=${2:-$out/venv}
shift $(($# < 2 ? $# : 2))
cd "$here"
if [ ! -x build/bench/bench_mesh ] || [ ! -x build/examples/skirt ]; then
    bash scripts/build.sh -DSKIRT_BUILD_BENCH=ON
fi
cmake --build build -j"$(nproc)" --target bench_mesh skirt_cli >/dev/null
bash bench/mesh_venv.sh "$venv"
if [ ! -f "$out/data/frames/train/frame_0000.ply" ]; then
    build/examples/skirt synth "$out/data" --outfit long_dress --train-frames 1 --test-frames 1
fi
"$venv/bin/python" bench/bench_mesh_vs_open3d.py "$out/data/frames/train/frame_0000.ply" build/bench/bench_mesh "$out" "$@"
