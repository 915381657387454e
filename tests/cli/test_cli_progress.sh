#!/usr/bin/env bash
# test_cli_progress.sh: the CLI's progress on a non-terminal (stderr to a file, as in CI logs): plain
# lines without terminal escapes, few of them, one time estimate per line ("ETA", never a second
# "eta"), sane values, training's stages coarse, field and fine in one estimate ending at 100 %, and
# `skirt eval`'s frame progress. Usage: test_cli_progress.sh <path to skirt> <scratch dir>
set -euo pipefail
SKIRT="$1"
T="$2"
rm -rf "$T" && mkdir -p "$T"
fail() { echo "FAIL: $*" >&2; exit 1; }
cat > "$T/tiny.json" <<'JSON'
{"batch": 2, "scan_points": 1500, "coarse": {"query_res": 32, "epochs": 3, "code_dim": 16, "width": 32},
 "fine": {"query_res": 32, "epochs": 3, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
          "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 5}, "field": {"res_xy": 24, "res_z": 10}}
JSON

"$SKIRT" synth "$T/data" --outfit short_skirt --train-frames 4 --test-frames 9 --scan-points 3000 --no-bvh \
  2> "$T/synth.err" > /dev/null
"$SKIRT" train "$T/data" "$T/a.avatar" --config "$T/tiny.json" 2> "$T/train.err" > /dev/null

# Checks of one stderr log: no escapes or carriage returns, one ETA per progress line, sane numbers.
check_log() {
  local log=$1 max_lines=$2
  if grep -q $'\r\|\033' "$log"; then fail "$log: terminal control characters on a non-terminal"; fi
  local n
  n=$(grep -c '%' "$log" || true)
  [ "$n" -ge 1 ] || fail "$log: no progress lines: $(cat "$log")"
  [ "$n" -le "$max_lines" ] || fail "$log: $n progress lines (spammy, at most $max_lines): $(cat "$log")"
  grep '%' "$log" | while IFS= read -r line; do
    [ "$(grep -o 'ETA' <<< "$line" | wc -l)" = 1 ] || fail "not one ETA: $line"
    if grep -qi 'eta [0-9]' <<< "${line/ETA /}"; then fail "a second estimate: $line"; fi
    eta=$(sed -n 's/.*ETA \([0-9-]*\)s.*/\1/p' <<< "$line")
    if [ -n "$eta" ]; then
      [ "$eta" -ge 0 ] && [ "$eta" -lt 100000 ] || fail "insane ETA $eta: $line"
    else
      grep -q 'ETA --' <<< "$line" || fail "unreadable ETA: $line"
    fi
    pct=$(sed -n 's/^[^%]* \([0-9.]*\)%.*/\1/p' <<< "$line")
    awk -v p="$pct" 'BEGIN { exit !(p >= 0 && p <= 100) }' || fail "bad percentage '$pct': $line"
  done
  grep -q 'done in' "$log" || fail "$log: no final line"
}

# Training: 2 steps per epoch x 3 epochs per stage; lines per 10 %, per stage change, the first.
check_log "$T/train.err" 16
for st in coarse field fine; do
  grep -q "% .* $st " "$T/train.err" || fail "training stage $st not shown: $(cat "$T/train.err")"
done
grep -q ' 100.0%  .*ETA 0s  fine epoch 3/3 step 2/2' "$T/train.err" ||
  fail "training does not end at 100 % with ETA 0s: $(cat "$T/train.err")"

# eval: the frames as they are evaluated (batches of 4: 0, 4, 8, 9 of 9 frames), then the table.
"$SKIRT" eval "$T/data" "$T/a.avatar" 2> "$T/eval.err" > "$T/eval.md"
grep -q 'a.avatar |' "$T/eval.md" || fail "eval table: $(cat "$T/eval.md")"
check_log "$T/eval.err" 6
grep -q 'evaluate frames 0/9' "$T/eval.err" || fail "eval start not shown: $(cat "$T/eval.err")"
grep -q '100.0%.*evaluate frames 9/9' "$T/eval.err" || fail "eval end not shown: $(cat "$T/eval.err")"
grep -q 'evaluate frames 4/9' "$T/eval.err" || fail "eval batches not shown: $(cat "$T/eval.err")"
"$SKIRT" eval "$T/data" "$T/a.avatar" --upsample 1 --upsample-samples 50 2> "$T/eval_up.err" > /dev/null
grep -q '^eval up .*100.0%.*evaluate frames 9/9' "$T/eval_up.err" || fail "eval --upsample progress: $(cat "$T/eval_up.err")"
echo "test_cli_progress: passed"
