#!/usr/bin/env bash
# run.sh: the main job on built-in data. Installs dependencies, builds, then runs `skirt info`
# (devices, GEMM tuning, GEMM self-test); later: synthesise, train, animate, evaluate, report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DSKIRT_BUILD_TESTS=OFF -DSKIRT_BUILD_BENCH=OFF
./build/examples/skirt info "$@"
