#!/bin/bash
# A sond sweep as a Slurm job array: array task i runs shard i+1 of 3 (sond reads
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT itself), writing its
# records and its manifest into one shared directory. Keep --array consecutive (no `:step`)
# and its size the number of shards you want; any size works, a shard may hold no job.
#
# Submit from the repository root (a shared file system), then merge once every task is done:
#
#   jobid=$(sbatch --parsable docs/cluster/sweep.sbatch)
#   sbatch --dependency=afterok:$jobid --wrap 'sond sweep merge out/sweep --out out/sweep/summary.json'
#
# SOND, SWEEP and OUT may be set in the environment (sbatch passes it on).
#SBATCH --job-name=sond-sweep
#SBATCH --array=0-2
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=sond-sweep-%A_%a.out

set -euo pipefail
SOND=${SOND:-sond}
SWEEP=${SWEEP:-configs/sweeps/sond_lag_noise.json}
OUT=${OUT:-out/sweep}

# --resume: a requeued (preempted) task keeps its finished jobs and continues the one it was in
"$SOND" sweep run "$SWEEP" --out "$OUT" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume
