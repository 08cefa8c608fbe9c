#!/usr/bin/env bash
# Evaluate a policy on a Slurm cluster as a job array: each array task runs
# one shard of the plan (wiser reads SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT) into its own run folder, resumable like any run.
# When every task has finished, join the shards:
#
#   sbatch --array=0-3 --export=ALL,RUNS=$PWD/runs/my-policy wiser-eval.sbatch \
#       --policy ws://gpu-node:8000 --split both
#   wiser merge --out runs/my-policy/merged runs/my-policy/shard_*
#
# Everything after the script name is passed to `wiser eval` unchanged.
# Re-submitting the same array resumes unfinished shards. See docs/policies.md.
#SBATCH --job-name=wiser-eval
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=wiser-eval-%A_%a.out
set -euo pipefail
: "${WISER:=wiser}"  # the wiser binary
: "${RUNS:=runs}"    # the folder that receives shard_0, shard_1, ...
mkdir -p "$RUNS"
exec "$WISER" eval --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --run-dir "$RUNS/shard_${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task}" "$@"
