#!/usr/bin/env bash
# run.sh: the main job on built-in data. Installs dependencies, builds, then runs `skirt demo`:
# synthesise a long-dress capture, train SkiRT and POP (quick config), animate the held-out poses,
# evaluate, and write a report folder (report/report.html and report.md, renders, PLYs).
# Extra arguments go to `skirt demo` (see `build/examples/skirt demo --help`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DSKIRT_BUILD_TESTS=OFF -DSKIRT_BUILD_BENCH=OFF
./build/examples/skirt info --no-selftest
./build/examples/skirt demo --out report "$@"
