#!/usr/bin/env bash
# Runs a softjet study as a Slurm job array: array task i runs shard i of N, N the array's size
# (every task writes its runs into the same study folder, which must be on a shared
# filesystem). Then `softjet sweep merge` builds the table. The two commands:
#
#   sbatch --wait --array=1-4 scripts/slurm/sweep.sbatch cases/studies/STUDY.toml -o runs/STUDY
#   softjet sweep merge cases/studies/STUDY.toml -o runs/STUDY
#
# Arguments after the study file go to `softjet sweep` (e.g. -o DIR). Each task runs
# `--jobs $SLURM_CPUS_PER_TASK` cases at a time (ask for more with `sbatch -c 8`). The binary is
# `softjet` on PATH unless SOFTJET names another. The array may start at any index (1-4, 0-3);
# it must be contiguous with step 1.
#SBATCH --job-name=softjet-sweep
#SBATCH --output=softjet-sweep-%A_%a.log
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: sbatch --array=1-N $0 STUDY.toml [softjet sweep options]" >&2
  exit 2
fi
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "error: not a job array task (submit with sbatch --array=1-N)" >&2
  exit 2
fi
study=$1
shift
softjet=${SOFTJET:-softjet}
min=${SLURM_ARRAY_TASK_MIN:-1}
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX - min + 1))}
k=$((SLURM_ARRAY_TASK_ID - min + 1))
echo "softjet sweep $study: shard $k/$count on $(hostname), job ${SLURM_ARRAY_JOB_ID:-?}" >&2
# Exit 3 (a run failed) is a result, recorded in the table; report it but let the array finish.
"$softjet" sweep "$study" --shard "$k/$count" --jobs "${SLURM_CPUS_PER_TASK:-1}" "$@"
