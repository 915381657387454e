#!/usr/bin/env bash
# table1.sh: the paper's Table 1 on built-in data. For each outfit (two skirt-type outfits and two
# non-skirt outfits: a T-shirt and a loose jacket, each over trousers) `skirt demo` synthesises a capture,
# trains SkiRT, POP and ablations (a)-(c) with the quick preset, evaluates them on held-out poses (POP
# also with adaptive upsampling) and writes <out>/<outfit>/metrics.json; this script then joins them into
# <out>/table1.md.
# Usage: bash scripts/table1.sh [out=table1] [extra skirt demo arguments...]
# Environment: TRAIN_FRAMES (32), TEST_FRAMES (8), SCAN_POINTS (20000), OUTFITS ("long_skirt long_dress
# tshirt_trousers jacket_trousers"), SKIRT (the skirt binary; built when unset). About 15 minutes per outfit on 2
# CPU cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-table1}
shift || true
if [ -z "${SKIRT:-}" ]; then
  bash scripts/build.sh -DSKIRT_BUILD_TESTS=OFF -DSKIRT_BUILD_BENCH=OFF
  SKIRT=./build/examples/skirt
fi
mkdir -p "$out"
for outfit in ${OUTFITS:-long_skirt long_dress tshirt_trousers jacket_trousers}; do
  if [ -f "$out/$outfit/metrics.json" ]; then
    echo "[table1] $outfit: reusing $out/$outfit/metrics.json"
    continue
  fi
  "$SKIRT" demo --out "$out/$outfit" --outfit "$outfit" --train-frames "${TRAIN_FRAMES:-32}" \
    --test-frames "${TEST_FRAMES:-8}" --scan-points "${SCAN_POINTS:-20000}" \
    --methods skirt pop ablation_a ablation_b ablation_c "$@"
done
python3 scripts/table1_join.py "$out" > "$out/table1.md.tmp"
mv "$out/table1.md.tmp" "$out/table1.md"
cat "$out/table1.md"
