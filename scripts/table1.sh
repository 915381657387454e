#!/usr/bin/env bash
# table1.sh: the paper's Table 1 on built-in data. For each outfit (two skirt-type outfits and two
# non-skirt outfits: a T-shirt and a loose jacket, each over trousers) `skirt demo` synthesises a capture,
# trains SkiRT, POP and ablations (a)-(c) with the quick preset, evaluates them on held-out poses (POP
# also with adaptive upsampling) and writes <out>/<outfit>/metrics.json; this script then joins them into
# <out>/table1.md.
# Usage: bash scripts/table1.sh [out=table1] [extra skirt demo arguments...]
# Environment: TRAIN_FRAMES (32), TEST_FRAMES (8), SCAN_POINTS (20000), OUTFITS ("long_skirt long_dress
# tshirt_trousers jacket_trousers"), SKIRT (the skirt binary; built when unset), SEEDS (unset: one run with
# the config's seed into <out>/<outfit>; "1 2 ...": one run per seed into <out>/seed<N>/<outfit>, and
# <out>/table1.md adds the means over the runs with standard errors and SkiRT's gaps to POP; with SEEDS,
# the seed is the `--config` of every run, so give the other overrides as CONFIG, a JSON object). About 15
# minutes per outfit and seed on 2 CPU cores. On 2 threads the float atomics make every run a new sample,
# so single-run differences are not findings: use SEEDS. METHODS ("skirt pop ablation_a ablation_b
# ablation_c") narrows the methods, e.g. to "skirt pop" for issue 15's two tests (about 8 minutes per outfit).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-table1}
shift || true
if [ -z "${SKIRT:-}" ]; then
  bash scripts/build.sh -DSKIRT_BUILD_TESTS=OFF -DSKIRT_BUILD_BENCH=OFF
  SKIRT=./build/examples/skirt
fi
mkdir -p "$out"
# run DIR [demo arguments]: every outfit into DIR/<outfit>, reusing finished ones.
run() {
  local dir=$1
  shift
  for outfit in ${OUTFITS:-long_skirt long_dress tshirt_trousers jacket_trousers}; do
    if [ -f "$dir/$outfit/metrics.json" ]; then
      echo "[table1] $outfit: reusing $dir/$outfit/metrics.json"
      continue
    fi
    "$SKIRT" demo --out "$dir/$outfit" --outfit "$outfit" --train-frames "${TRAIN_FRAMES:-32}" \
      --test-frames "${TEST_FRAMES:-8}" --scan-points "${SCAN_POINTS:-20000}" \
      --methods ${METHODS:-skirt pop ablation_a ablation_b ablation_c} "$@"
  done
}
dirs=()
if [ -z "${SEEDS:-}" ]; then
  run "$out" "$@"
  dirs=("$out")
else
  for seed in $SEEDS; do
    cfg=$(python3 -c 'import json, sys; c = json.loads(sys.argv[1]); c["seed"] = int(sys.argv[2]); print(json.dumps(c))' \
      "${CONFIG:-{\}}" "$seed")
    run "$out/seed$seed" --config "$cfg" "$@"
    dirs+=("$out/seed$seed")
  done
fi
python3 scripts/table1_join.py "${dirs[@]}" > "$out/table1.md.tmp"
mv "$out/table1.md.tmp" "$out/table1.md"
cat "$out/table1.md"
