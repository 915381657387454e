#!/usr/bin/env bash
# eta_accuracy.sh: how good training's one time estimate is on a real run. Synthesises a dataset,
# trains with the CLI's stderr going to a file (plain progress lines: elapsed and ETA), and prints,
# for every line, the share of the job done, the predicted end (elapsed + ETA) and its ratio to the
# actual end. Usage: bench/eta_accuracy.sh <skirt binary> <scratch dir> [train frames] [preset] [method]
set -euo pipefail
SKIRT=$1
T=$2
frames=${3:-16}
preset=${4:-quick}
method=${5:-skirt}
mkdir -p "$T"
[ -f "$T/data/subject.json" ] || "$SKIRT" synth "$T/data" --train-frames "$frames" --test-frames 2 --no-bvh 2> /dev/null
SECONDS=0
"$SKIRT" train "$T/data" "$T/$method.avatar" --preset "$preset" --method "$method" 2> "$T/train.err" > /dev/null
echo "wall: ${SECONDS} s"
python3 - "$T/train.err" <<'PY'
import re, sys
lines = open(sys.argv[1]).read().splitlines()
end = float(re.search(r"done in ([0-9.]+)s", lines[-1]).group(1))
print(f"actual end {end:.1f} s")
print("| done (time) | elapsed (s) | ETA (s) | predicted end (s) | predicted / actual | stage |")
print("|---|---|---|---|---|---|")
worst = 1.0
for l in lines:
    m = re.search(r"([0-9.]+)%  ([0-9]+)s, ETA ([0-9]+)s  (\w+)", l)
    if not m:
        continue
    el, eta = float(m.group(2)), float(m.group(3))
    r = (el + eta) / end
    if el >= 0.1 * end:
        worst = max(worst, r, 1 / r)
    print(f"| {el / end * 100:.0f} % | {el:.0f} | {eta:.0f} | {el + eta:.0f} | {r:.2f} | {m.group(4)} |")
print(f"worst ratio after the first 10 %: {worst:.2f}")
PY
