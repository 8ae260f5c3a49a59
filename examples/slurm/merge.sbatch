#!/usr/bin/env bash
# Runs after every piece (`--dependency=afterok:ARRAY_JOB`): merges OUTDIR/piece-*.exr into
# OUTPUT, which traco refuses (exit 2, nothing written) unless the pieces are one whole frame.
# Where a piece fails the dependency can never be met: a cluster with
# `SchedulerParameters=kill_invalid_depend` cancels this job then; elsewhere `scancel` it.
#SBATCH --job-name=traco-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.out
set -euo pipefail
outdir="$1"
output="$2"
"${TRACO:-traco}" merge "$outdir"/piece-*.exr -o "$output"
