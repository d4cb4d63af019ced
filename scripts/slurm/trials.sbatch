#!/usr/bin/env bash
# One shard of a binpick Monte-Carlo batch per Slurm array task: task K of an array 1-M runs
# `binpick trials --shard K/M` (the trials i with i mod M = K-1) into OUTROOT/shard-K-of-M,
# resuming what an earlier attempt of the same task left there.
#
#   sbatch --array=1-M scripts/slurm/trials.sbatch SCENE TRIALS SEED OUTROOT M [extra trials options]
#
# M may be left out when the array is 1-M (SLURM_ARRAY_TASK_COUNT); give it when resubmitting one
# task (`sbatch --array=3 ... OUTROOT M`). BINPICK names the binary (default: binpick on PATH);
# sbatch exports the submitting shell's environment. A task exits like `binpick trials`: 0 done,
# 1 runtime failure or failed trials, 2 bad input, 143 cancelled (SIGTERM; resumable).
#SBATCH --job-name=binpick-trials
#SBATCH --cpus-per-task=1
#SBATCH --output=binpick-trials-%A_%a.out
set -euo pipefail
if [ $# -lt 4 ]; then
  echo "usage: sbatch --array=1-M $0 SCENE TRIALS SEED OUTROOT [M] [extra binpick trials options]" >&2
  exit 2
fi
scene=$1 trials=$2 seed=$3 outroot=$4
shards=${5:-${SLURM_ARRAY_TASK_COUNT:-}}
shift $(($# < 5 ? $# : 5))
k=${SLURM_ARRAY_TASK_ID:-}
if [ -z "$k" ] || [ -z "$shards" ]; then
  echo "trials.sbatch: SLURM_ARRAY_TASK_ID and the shard count M are needed (sbatch --array=1-M ... OUTROOT M)" >&2
  exit 2
fi
dir="$outroot/shard-$k-of-$shards"
resume=()
[ -f "$dir/run.json" ] && resume=(--resume)
exec "${BINPICK:-binpick}" trials "$scene" --trials "$trials" --seed "$seed" --shard "$k/$shards" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$dir" "${resume[@]}" "$@"
