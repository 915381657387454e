#!/usr/bin/env bash
# outfits_figures.sh: many outfits in one avatar and a new outfit from one scan, on built-in data. The
# synthesiser's outfits on one body: TRAINED outfits train one avatar together; the HELD outfit is fitted
# from a single training frame (networks frozen) and, as the yardstick, trained alone on its whole
# sequence; `skirt eval` then reports both, and the posed naked body, on the held outfit's held-out
# poses. Writes <out>/outfits.md.
# Usage: bash scripts/outfits_figures.sh [out=outfits] [extra skirt train arguments, e.g. --config f.json]
# Environment: TRAINED ("tshirt_trousers long_dress short_skirt"), HELD (long_skirt), TRAIN_FRAMES (16),
# TEST_FRAMES (8), SCAN_POINTS (8000), FIT_STEPS ("150 300": coarse and fine), SKIRT (built when unset).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-outfits}
shift || true
if [ -z "${SKIRT:-}" ]; then
  bash scripts/build.sh -DSKIRT_BUILD_TESTS=OFF -DSKIRT_BUILD_BENCH=OFF
  SKIRT=./build/examples/skirt
fi
held=${HELD:-long_skirt}
read -r coarse_steps fine_steps <<< "${FIT_STEPS:-150 300}"
mkdir -p "$out"
data=()
for outfit in ${TRAINED:-tshirt_trousers long_dress short_skirt} "$held"; do
  [ -f "$out/data/$outfit/subject.json" ] || "$SKIRT" synth "$out/data/$outfit" --outfit "$outfit" \
    --train-frames "${TRAIN_FRAMES:-16}" --test-frames "${TEST_FRAMES:-8}" --scan-points "${SCAN_POINTS:-8000}" --no-bvh
  [ "$outfit" = "$held" ] || data+=("$out/data/$outfit")
done
"$SKIRT" train "${data[@]}" "$out/shared.avatar" "$@"
frame=$out/data/$held/frames/train/frame_0000
"$SKIRT" fit "$out/shared.avatar" "$frame.ply" "$frame.npz" "$out/fitted.avatar" --name "$held" \
  --coarse-steps "$coarse_steps" --fine-steps "$fine_steps"
"$SKIRT" train "$out/data/$held" "$out/alone.avatar" "$@"
{
  echo "# $held fitted from one scan vs trained on its sequence (held-out poses)"
  echo
  "$SKIRT" eval "$out/data/$held" "$out/fitted.avatar" --outfit "$held" --naked
  "$SKIRT" eval "$out/data/$held" "$out/alone.avatar" | tail -n 1
  for outfit in ${TRAINED:-tshirt_trousers long_dress short_skirt}; do
    echo
    echo "## $outfit in the shared avatar"
    "$SKIRT" eval "$out/data/$outfit" "$out/shared.avatar" --outfit "$outfit"
  done
} > "$out/outfits.md.tmp"
mv "$out/outfits.md.tmp" "$out/outfits.md"
cat "$out/outfits.md"
