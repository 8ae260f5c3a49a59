#!/usr/bin/env bash
# Runs after every piece (`--dependency=afterok:ARRAY_JOB`): merges OUTDIR/piece-0.exr to
# piece-(N-1).exr into OUTPUT, by name rather than a glob, so that pieces left from an earlier
# run with more of them are not taken. traco refuses (exit 2, nothing written) unless the pieces
# are one whole frame.
# Where a piece fails the dependency can never be met: a cluster with
# `SchedulerParameters=kill_invalid_depend` cancels this job then; elsewhere `scancel` it.
#SBATCH --job-name=traco-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.out
set -euo pipefail
outdir="$1"
output="$2"
pieces="$3"
files=()
for ((i = 0; i < pieces; i++)); do files+=("$outdir/piece-$i.exr"); done
"${TRACO:-traco}" merge "${files[@]}" -o "$output"
