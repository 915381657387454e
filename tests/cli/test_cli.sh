#!/usr/bin/env bash
# test_cli.sh: every `skirt` subcommand on tiny inputs, checking exit codes, outputs and that bad
# input gives an actionable message. Usage: test_cli.sh <path to skirt> <scratch dir>
set -euo pipefail
SKIRT="$1"
T="$2"
rm -rf "$T" && mkdir -p "$T"
fail() { echo "FAIL: $*" >&2; exit 1; }
TINY='{"scan_points": 1500, "coarse": {"query_res": 32, "epochs": 1, "code_dim": 16, "width": 32},
  "fine": {"query_res": 32, "epochs": 1, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
  "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 5}, "field": {"res_xy": 24, "res_z": 10}, "batch": 2}'
echo "$TINY" > "$T/tiny.json"

"$SKIRT" --help > "$T/help.txt"
for sub in info tune synth train animate fit outfits eval render demo; do
  grep -q "$sub" "$T/help.txt" || fail "--help does not list $sub"
  "$SKIRT" "$sub" --help > /dev/null || fail "$sub --help"
done

"$SKIRT" info --no-selftest > "$T/info.txt"
grep -q "GEMM tuning entry" "$T/info.txt" || fail "info shows no tuning entry"
"$SKIRT" info --m 1024 --n 64 --k 64 | grep -q "PASS" || fail "info self-test"
"$SKIRT" info --json --no-selftest | grep -q '"gemm_tuning"' || fail "info --json"

"$SKIRT" synth "$T/data" --outfit short_skirt --train-frames 4 --test-frames 2 --scan-points 3000 --no-bvh
[ -f "$T/data/subject.json" ] || fail "synth wrote no subject.json"
[ "$(ls "$T/data/frames/train" | grep -c '\.ply$')" = 4 ] || fail "synth train frames"

"$SKIRT" train "$T/data" "$T/a.avatar" --config "$T/tiny.json" --checkpoints "$T/ckpt"
[ -s "$T/a.avatar" ] || fail "train wrote no avatar"
"$SKIRT" train "$T/data" "$T/pop.avatar" --method pop --config "$T/tiny.json"
"$SKIRT" train "$T/data" "$T/x.avatar" --print-config | grep -q '"lbs_weights"' || fail "print-config"
if "$SKIRT" train "$T/data" "$T/x.avatar" --method nonsense 2> "$T/err.txt"; then fail "bad method accepted"; fi
grep -q "valid: skirt, pop" "$T/err.txt" || fail "bad method message: $(cat "$T/err.txt")"
echo '{"fine": {"epochz": 3}}' > "$T/bad.json"
if "$SKIRT" train "$T/data" "$T/x.avatar" --config "$T/bad.json" 2> "$T/err.txt"; then fail "unknown key accepted"; fi
grep -q "epochs" "$T/err.txt" || fail "unknown key message lists no valid keys: $(cat "$T/err.txt")"

"$SKIRT" animate "$T/a.avatar" "$T/anim" --dataset "$T/data" --png
[ -f "$T/anim/frame_0000.ply" ] && [ -f "$T/anim/frame_0001.png" ] || fail "animate --dataset outputs"
"$SKIRT" animate "$T/a.avatar" "$T/up" --dataset "$T/data" --max-frames 1 --upsample 2 --upsample-samples 50
n_base=$(grep -a "element vertex" "$T/anim/frame_0000.ply" | awk '{print $3}')
n_up=$(grep -a "element vertex" "$T/up/frame_0000.ply" | awk '{print $3}')
[ "$n_up" -gt "$n_base" ] && [ "$n_up" -le $((n_base + 75)) ] || fail "animate --upsample: $n_base -> $n_up points"
BVH=/usr/share/assimp/models/BVH/01_01.bvh
if [ -f "$BVH" ]; then
  "$SKIRT" animate "$T/a.avatar" "$T/bvh" --motion "$BVH" --stride 40 --max-frames 3
  [ "$(ls "$T/bvh" | grep -c '\.ply$')" = 3 ] || fail "animate --motion frames"
fi

"$SKIRT" eval "$T/data" "$T/a.avatar" "$T/pop.avatar" > "$T/eval.md"
[ "$(grep -c '\.avatar |' "$T/eval.md")" = 2 ] || fail "eval rows: $(cat "$T/eval.md")"
"$SKIRT" eval "$T/data" "$T/pop.avatar" --upsample 1 > "$T/eval_up.md"
grep -q "pop.avatar + adpt. up. |" "$T/eval_up.md" || fail "eval --upsample row: $(cat "$T/eval_up.md")"

# Several outfits in one avatar, and a new outfit fitted to one scan.
"$SKIRT" synth "$T/dress" --outfit long_dress --train-frames 2 --test-frames 1 --scan-points 3000 --no-bvh
"$SKIRT" train "$T/data" "$T/dress" "$T/two.avatar" --config "$T/tiny.json" > "$T/two.txt"
grep -q "outfits: short_skirt, long_dress" "$T/two.txt" || fail "multi-outfit train: $(cat "$T/two.txt")"
"$SKIRT" outfits "$T/two.avatar" > "$T/outfits.txt"
[ "$(cat "$T/outfits.txt")" = "$(printf 'short_skirt *\nlong_dress')" ] || fail "outfits: $(cat "$T/outfits.txt")"
"$SKIRT" animate "$T/two.avatar" "$T/anim_dress" --dataset "$T/dress" --outfit long_dress
[ -f "$T/anim_dress/frame_0000.ply" ] || fail "animate --outfit"
if "$SKIRT" animate "$T/two.avatar" "$T/x" --dataset "$T/dress" --outfit jacket 2> "$T/err.txt"; then
  fail "unknown outfit accepted"
fi
grep -q "no outfit 'jacket' (its outfits: short_skirt, long_dress)" "$T/err.txt" || fail "outfit message: $(cat "$T/err.txt")"
"$SKIRT" eval "$T/dress" "$T/two.avatar" --outfit long_dress | grep -q "two.avatar |" || fail "eval --outfit"
"$SKIRT" eval "$T/dress" "$T/two.avatar" --naked | grep -q "| naked body | 1 |" || fail "eval --naked"
if "$SKIRT" train "$T/data" "$T/dress" "$T/x.avatar" --names a 2> "$T/err.txt"; then fail "--names count accepted"; fi
F="$T/dress/frames/train/frame_0000"
"$SKIRT" fit "$T/a.avatar" "$F.ply" "$F.npz" "$T/fit.avatar" --name dress --coarse-steps 3 --fine-steps 3 > "$T/fit.txt"
grep -q "outfits: short_skirt, dress" "$T/fit.txt" || fail "fit: $(cat "$T/fit.txt")"
"$SKIRT" animate "$T/fit.avatar" "$T/anim_fit" --dataset "$T/dress" --outfit dress
[ -f "$T/anim_fit/frame_0000.ply" ] || fail "animate a fitted outfit"
if "$SKIRT" fit "$T/fit.avatar" "$F.ply" "$F.npz" "$T/x.avatar" --name dress 2> "$T/err.txt"; then fail "fit name clash"; fi
grep -q "already has an outfit named 'dress'" "$T/err.txt" || fail "fit clash message: $(cat "$T/err.txt")"
if "$SKIRT" fit "$T/a.avatar" "$T/none.ply" "$F.npz" "$T/x.avatar" 2> "$T/err.txt"; then fail "fit missing scan"; fi
grep -q "none.ply: no such file (the scan to fit)" "$T/err.txt" || fail "fit missing message: $(cat "$T/err.txt")"
if "$SKIRT" fit "$T/a.avatar" "$F.ply" "$T/bad.json" "$T/x.avatar" 2> "$T/err.txt"; then fail "fit bad pose file"; fi

"$SKIRT" render "$T/anim/frame_0000.ply" "$T/r.png" --width 128 --height 96
[ -s "$T/r.png" ] || fail "render wrote nothing"
"$SKIRT" render "$T/anim/frame_0000.ply" "$T/turn" --turntable 3 --width 64 --height 64
[ -f "$T/turn_02.png" ] || fail "turntable"
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5\n' > "$T/bad.ply"
if "$SKIRT" render "$T/bad.ply" "$T/x.png" 2> "$T/err.txt"; then fail "malformed PLY accepted"; fi
grep -q "bad.ply line 9" "$T/err.txt" || fail "malformed PLY message: $(cat "$T/err.txt")"
if "$SKIRT" eval "$T/nowhere" "$T/a.avatar" 2> "$T/err.txt"; then fail "missing dataset accepted"; fi
head -c 100 "$T/a.avatar" > "$T/cut.avatar"
if "$SKIRT" eval "$T/data" "$T/cut.avatar" 2> "$T/err.txt"; then fail "damaged avatar accepted"; fi
grep -q "damaged" "$T/err.txt" || fail "damaged avatar message: $(cat "$T/err.txt")"

"$SKIRT" demo --out "$T/report" --outfit short_skirt --train-frames 4 --test-frames 2 --scan-points 3000 \
  --config "$TINY" > "$T/demo.txt"
[ -f "$T/report/report.html" ] && [ -f "$T/report/report.md" ] || fail "demo wrote no report"
grep -q "SkiRT" "$T/report/report.md" && grep -q "POP" "$T/report/report.md" || fail "demo table"
grep -q "POP + adpt. up." "$T/report/report.md" || fail "demo table lacks POP + adpt. up."
grep -q '"method": "pop_up"' "$T/report/metrics.json" || fail "demo metrics.json"
# One model, two writers: the HTML has a row for each Markdown table line (header and rows, not the rules).
md_rows=$(grep -c '^| ' "$T/report/report.md")
html_rows=$(grep -o '<tr>' "$T/report/report.html" | wc -l)
[ "$md_rows" = "$html_rows" ] && [ "$md_rows" -gt 8 ] || fail "demo report: $md_rows Markdown rows, $html_rows HTML rows"
python3 "$(dirname "$0")/../../scripts/table1_join.py" "$T" > "$T/table1.md"
grep -q "short_skirt | SkiRT (full) |" "$T/table1.md" && grep -q "SkiRT's CD is" "$T/table1.md" ||
  fail "table1_join: $(cat "$T/table1.md")"
# table1.sh with SEEDS: one run per seed (the seed merged into CONFIG), then the means over the runs.
SKIRT="$SKIRT" SEEDS="1 2" CONFIG="$TINY" METHODS="skirt pop" OUTFITS=short_skirt TRAIN_FRAMES=3 TEST_FRAMES=1 SCAN_POINTS=2000 \
  bash "$(dirname "$0")/../../scripts/table1.sh" "$T/t1" > "$T/t1.txt"
for s in 1 2; do [ -f "$T/t1/seed$s/short_skirt/metrics.json" ] || fail "table1.sh SEEDS: no seed $s run"; done
cmp -s "$T/t1/seed1/short_skirt/skirt.avatar" "$T/t1/seed2/short_skirt/skirt.avatar" && fail "table1.sh SEEDS: seeds 1 and 2 trained the same avatar"
grep -q "## Mean over 2 runs" "$T/t1/table1.md" && grep -q "short_skirt | SkiRT (full) | 2 | " "$T/t1/table1.md" &&
  grep -q "short_skirt (2 runs): SkiRT vs POP CD .* NML within 2 %: " "$T/t1/table1.md" ||
  fail "table1.sh SEEDS: $(cat "$T/t1/table1.md")"
grep -q "(a) POP" "$T/t1/table1.md" && fail "table1.sh METHODS: ablation (a) ran"
# The verdicts decide only past one standard error: a mean gap inside the noise is not a "yes".
python3 -c "
import sys; sys.path.insert(0, '$(dirname "$0")/../../scripts'); import table1_join as t
nan = float('nan')
assert t.decide(-3.0, 1.0, 0.0) == 'yes' and t.decide(-0.5, 1.0, 0.0) == 'within noise'
assert t.decide(0.5, 1.0, 0.0) == 'no' and t.decide(1.5, 0.4, 2.0) == 'yes' and t.decide(1.8, 0.4, 2.0) == 'within noise'
assert t.decide(-3.0, nan, 0.0) == 'within noise'" || fail "table1_join.decide"
[ -f "$T/report/ply/skirt/frame_0001.ply" ] || fail "demo PLYs"
ls "$T/report/images" | grep -q "skirt_frame_0000_front.png" || fail "demo renders"
echo "test_cli: all subcommands passed"
