#!/usr/bin/env bash
# fuzz.sh: builds the libFuzzer targets (tests/fuzz, in build-san) and runs each for a bounded time or
# number of executions; fails on any crash, sanitizer report, leak, timeout or out-of-memory, printing
# the reproducer's path. Seeds: files skirt writes (fuzz_seeds), tests/fuzz/corpus/<target>, the
# regression reproducers (tests/data/fuzz_regressions/<target>) and, for PLY/OBJ/BVH, Debian's
# assimp-testmodels. The growing corpus stays in build-san/fuzz-corpus/<target>.
# Usage: scripts/fuzz.sh [--smoke] [--seconds N] [--runs N] [--jobs N] [target...]
#   --smoke      what CI runs: every target for 15 s (unless --seconds says otherwise)
#   --seconds N  run each target for N seconds (default 60)
#   --runs N     run each target for N executions instead (a long run: --runs 1000000)
#   --jobs N     run N targets at a time (default 1)
#   target       npy npz ply obj bvh png config avatar checkpoint field subject resynth smpl motion tuning
#                (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
seconds=60 runs="" jobs=1 smoke=0 targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --smoke) smoke=1; shift ;;
    --seconds) seconds=$2; explicit_seconds=1; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
[ "$smoke" = 1 ] && [ -z "${explicit_seconds:-}" ] && seconds=15
all=(npy npz ply obj bvh png config avatar checkpoint field subject resynth smpl motion tuning)
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")

bins=(fuzz_seeds)
for t in "${targets[@]}"; do bins+=("fuzz_$t"); done
bash scripts/san_build.sh "${bins[@]}"

out=$root/build-san/fuzz
seeds=$out/seeds
rm -rf "$seeds" && ./build-san/tests/fuzz/fuzz_seeds "$seeds"
assimp=/usr/share/assimp-testmodels
# Runtime options: leaks are bugs; one allocation over 512 MB or 2 GB resident from a small input is a bug.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:symbolize=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$root/tests/sanitize/lsan.supp:print_suppressions=0"
limit=()
if [ -n "$runs" ]; then limit=(-runs="$runs"); else limit=(-max_total_time="$seconds"); fi

run_one() {
  local t=$1 log=$out/logs/$1.log
  local corpus=$out/corpus/$t art=$out/artifacts/$t/
  mkdir -p "$corpus" "$art" "$out/logs"
  local dirs=("$corpus" "$seeds/$t")
  for d in "tests/fuzz/corpus/$t" "tests/data/fuzz_regressions/$t"; do [ -d "$d" ] && dirs+=("$d"); done
  case $t in
    ply|obj|bvh) [ -d "$assimp" ] && mkdir -p "$out/extra/$t" && \
      find "$assimp" -iname "*.$t" -size -64k -exec cp -f {} "$out/extra/$t/" \; 2>/dev/null && dirs+=("$out/extra/$t") ;;
    npz|resynth|smpl|motion) dirs+=(tests/data/io) ;;
  esac
  local rc=0
  nice -n 19 "./build-san/tests/fuzz/fuzz_$t" "${limit[@]}" -timeout=25 -rss_limit_mb=2048 -malloc_limit_mb=512 \
    -max_len=16384 -print_final_stats=1 -artifact_prefix="$art" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  local execs
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  if [ $rc -ne 0 ]; then
    echo "[fuzz] $t: FAILED (exit $rc) after ${execs:-?} executions; log $log"
    grep -E "ERROR: |BUG: |runtime error|Test unit written to|SUMMARY" "$log" | head -8 | sed 's/^/[fuzz]   /'
    return 1
  fi
  echo "[fuzz] $t: ok, ${execs:-?} executions, corpus $(ls "$corpus" | wc -l) files"
}

rm -f "$out"/failed.*
failed=0 running=0
for t in "${targets[@]}"; do
  if [ "$jobs" -gt 1 ]; then
    run_one "$t" || touch "$out/failed.$t" &
    running=$((running + 1))
    if [ $running -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
  else
    run_one "$t" || failed=1
  fi
done
wait
for f in "$out"/failed.*; do [ -e "$f" ] && failed=1 && rm -f "$f"; done
if [ $failed -ne 0 ]; then
  echo "[fuzz] FAILED: reproducers are under $out/artifacts/<target>/ (rerun: build-san/tests/fuzz/fuzz_<target> <file>)"
  exit 1
fi
echo "[fuzz] all ${#targets[@]} targets passed"
