#!/usr/bin/env bash
# A Monte Carlo campaign as a Slurm job array, then the merge.
#
#   OUT=$PWD/mc-hover examples/montecarlo/slurm.sh      # on a login node: submits both jobs
#
# Run outside a job, this script submits itself as an array of SHARDS tasks and a merge job
# that starts when every task has ended. Inside the array, each task flies its shard:
# `quadsitl montecarlo` reads SLURM_ARRAY_TASK_ID, _MIN, _STEP and _COUNT itself, so no
# --shard is given. A shard whose trials failed exits 1 (its results are written); the merge
# therefore waits with afterany, and its own exit code is the campaign's verdict (0: every
# trial passed, 1: some failed, 2: a shard missing, twice, or of another campaign).
#SBATCH --job-name=quadsitl-mc
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=quadsitl-mc-%A_%a.out
set -euo pipefail

SHARDS=${SHARDS:-16}
OUT=${OUT:-$PWD/mc-hover}
# The campaign's identity: every shard must be given exactly the same.
CAMPAIGN=(--trials 10000 --scenario hover --duration 20 --sensors default --seed 1)

if [[ -z ${SLURM_ARRAY_TASK_ID:-} ]]; then
    mkdir -p "$OUT"
    array=$(sbatch --parsable --array="0-$((SHARDS - 1))" \
        --export="ALL,OUT=$OUT" "$0")
    sbatch --dependency="afterany:${array%%;*}" --job-name=quadsitl-mc-merge \
        --output="$OUT/merge.out" \
        --wrap="quadsitl montecarlo merge $OUT/shard-* --out $OUT/merged"
    echo "submitted array $array and its merge into $OUT/merged"
    exit 0
fi

exec quadsitl montecarlo "${CAMPAIGN[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
