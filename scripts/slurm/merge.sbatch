#!/usr/bin/env bash
# Merges the M shards of a batch run by trials.sbatch (OUTROOT/shard-K-of-M, K = 1..M) into
# OUTROOT/merged: trials.jsonl and summary.json byte-identical to one process's run of the batch.
# Chain it after the array so it runs only when every task succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch OUTROOT M
#SBATCH --job-name=binpick-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=binpick-merge-%j.out
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch --dependency=afterok:JOB $0 OUTROOT M" >&2
  exit 2
fi
outroot=$1 shards=$2
dirs=()
for k in $(seq 1 "$shards"); do dirs+=("$outroot/shard-$k-of-$shards"); done
exec "${BINPICK:-binpick}" merge "${dirs[@]}" --out "$outroot/merged"
