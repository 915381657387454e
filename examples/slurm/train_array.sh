#!/usr/bin/env bash
# train_array.sh: a Slurm job-array template: one `skirt train` per array index, one subject (dataset
# folder) per line of a list file, with the checkpoint layout of `python -m skirt.cluster`
# (<out>/<subject>/checkpoints, <out>/<subject>/avatar.avatar), so a preempted or requeued task resumes
# from its last checkpoint. Untested here (no Slurm on the development machines): adapt the #SBATCH lines.
#
#   ls -d /data/subjects/* > subjects.txt
#   sbatch --array=0-$(( $(wc -l < subjects.txt) - 1 )) examples/slurm/train_array.sh subjects.txt /shared/runs
#
#SBATCH --job-name=skirt-train
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=skirt-%A_%a.log
set -euo pipefail
list=${1:?usage: train_array.sh <subjects.txt> <out folder> [config.json]}
out=${2:?usage: train_array.sh <subjects.txt> <out folder> [config.json]}
config=${3:-}
SKIRT=${SKIRT:-skirt}
index=${SLURM_ARRAY_TASK_ID:?run through sbatch --array}
data=$(sed -n "$((index + 1))p" "$list")
[ -n "$data" ] || { echo "no line $((index + 1)) in $list" >&2; exit 2; }
subject=$(basename "$data")
dir="$out/$subject"
mkdir -p "$dir/checkpoints"
# PoCL's CPU device: as many threads as Slurm gave this task (a GPU task selects its device instead,
# e.g. SKIRT_PLATFORM / SKIRT_DEVICE; Slurm sets CUDA_VISIBLE_DEVICES for --gpus).
export POCL_MAX_PTHREAD_COUNT=${SLURM_CPUS_PER_TASK:-1} POCL_CPU_MAX_CU_NUM=${SLURM_CPUS_PER_TASK:-1}
args=(--checkpoints "$dir/checkpoints")
[ -n "$config" ] && args+=(--config "$config")
[ -s "$dir/avatar.avatar" ] || "$SKIRT" train "$data" "$dir/avatar.avatar" "${args[@]}"
"$SKIRT" eval "$data" "$dir/avatar.avatar" > "$dir/eval.md.tmp" && mv "$dir/eval.md.tmp" "$dir/eval.md"
