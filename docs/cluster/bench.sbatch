#!/usr/bin/env bash
# A quadplan bench as a Slurm job array: each array task runs one shard
# (`--shard auto` reads SLURM_ARRAY_TASK_ID and the array's range), into
# $OUT/shard-<task id>. Submit it, then merge once every task is done:
#
#   job=$(sbatch --parsable docs/cluster/bench.sbatch)
#   sbatch --dependency=afterok:$job --wrap \
#     "quadplan-cli bench merge bench-$job/shard-* --out bench-$job/merged"
#
# The merged directory holds results.csv, summary.md, the plots and
# ompl/PROBLEM.log for Planner Arena. Change --array to change the number
# of shards; nothing else needs to follow. The settings below can be
# overridden from the environment (sbatch --export=ALL,SEEDS=3,...).
#SBATCH --job-name=quadplan-bench
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=quadplan-bench-%A_%a.out
set -euo pipefail

QUADPLAN_CLI="${QUADPLAN_CLI:-quadplan-cli}"
OUT="${OUT:-bench-${SLURM_ARRAY_JOB_ID}}"
PROBLEMS="${PROBLEMS:-assets/problems/*.toml}"
PLANNERS="${PLANNERS:-global-local,rrt,sst,rrt+sqp}"
SEEDS="${SEEDS:-10}"
TIME_LIMIT="${TIME_LIMIT:-10}"

# PROBLEMS is a glob or a list of files: split and expanded on purpose.
# shellcheck disable=SC2086
"$QUADPLAN_CLI" bench $PROBLEMS \
  --planners "$PLANNERS" --seeds "$SEEDS" --time-limit "$TIME_LIMIT" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --shard auto --quiet \
  --out "$OUT/shard-${SLURM_ARRAY_TASK_ID}"
