#!/usr/bin/env bash
# One task of a sharded jetflex sweep on a Slurm cluster: submitted as a job array, each task
# runs its shard of the sweep (`--shard auto` reads K and N from SLURM_ARRAY_TASK_*) and resumes
# where an earlier, killed attempt stopped (`--resume`). Merge the shards with a dependent job:
#
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm-sweep.sbatch OUT SCENE... --flow 10:80:5 --engine rapier)
#   sbatch --dependency=afterok:$jid --wrap "jetflex merge OUT"
#
# or let scripts/slurm-submit do both. Arguments: the output directory, then the arguments of
# `jetflex sweep` (scenes, --flow or --vary, --engine, --segments, …). JETFLEX names the binary
# (default: jetflex on PATH).
#
#SBATCH --job-name=jetflex-sweep
#SBATCH --cpus-per-task=1
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: sbatch --array=a-b scripts/slurm-sweep.sbatch OUT SWEEP-ARGS..." >&2; exit 2; }
out=$1
shift
exec "${JETFLEX:-jetflex}" sweep "$@" --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard auto --resume --out "$out"
