#!/usr/bin/env bash
# bench_vs_torch.sh OUT_DIR: skirt's training step against the same step in PyTorch on the CPU, in
# one invocation: builds skirt (scripts/build.sh), runs bench/bench_train_step (fine and coarse steps
# at the paper and quick sizes, Google Benchmark JSON), makes a PyTorch venv (bench/torch_venv.sh:
# torch from PyPI, CPU only, never a library or test dependency), runs bench/torch_train_step.py at
# exactly the sizes skirt reported, prints the table and writes OUT_DIR/bench_vs_torch.json:
#   {"paper": {"skirt_step_ms", "torch_step_ms", "ratio", "phases": {"<phase>": {"skirt_ms",
#   "torch_ms", "ratio"}}}, "quick": {...}}   (ratio = skirt time / torch time; below 1 = skirt faster)
# Environment: SKIRT_TORCH_VENV (default ~/.cache/skirt/torch-venv), BENCH_THREADS (default 2: the
# torch threads; PoCL uses every core), BENCH_REPEATS (default 5), SKIRT_BENCH_STEP_PRESETS
# (default "paper quick").
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 OUT_DIR" >&2; exit 2; }
out=$(mkdir -p "$1" && cd "$1" && pwd)
cd "$(dirname "$0")/.."
venv=${SKIRT_TORCH_VENV:-$HOME/.cache/skirt/torch-venv}
threads=${BENCH_THREADS:-2}
repeats=${BENCH_REPEATS:-5}
export SKIRT_BENCH_STEP_PRESETS=${SKIRT_BENCH_STEP_PRESETS:-"paper quick"}

bash scripts/build.sh -DSKIRT_BUILD_BENCH=ON
echo "== machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$out/machine.txt"
echo "== skirt: bench_train_step (FineStep)"
./build/bench/bench_train_step --benchmark_filter='FineStep' \
  --benchmark_format=json --benchmark_out="$out/skirt_train_step.json" --benchmark_out_format=json >/dev/null
bash bench/torch_venv.sh "$venv"
for label in $SKIRT_BENCH_STEP_PRESETS; do
  args=$(python3 bench/bench_vs_torch_join.py --torch-args "$out/skirt_train_step.json" "$label")
  echo "== torch: $label ($args)"
  # shellcheck disable=SC2086
  "$venv/bin/python" bench/torch_train_step.py $args --threads "$threads" --repeats "$repeats" \
    --label "$label" --out "$out/torch_$label.json"
done
echo "== machine after: load $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out/machine.txt"
python3 bench/bench_vs_torch_join.py --join "$out/skirt_train_step.json" "$out" "$out/bench_vs_torch.json"
