#!/usr/bin/env bash
# One piece of a frame per array task: `sbatch --array=0-$((N-1)) render.sbatch SCENE N OUTDIR [traco render options...]`
# (submit.sh does this and queues the merge). Each task renders `--tile $SLURM_ARRAY_TASK_ID/N`
# into OUTDIR/piece-I.exr and logs its progress and summary as JSON lines.
#SBATCH --job-name=traco-piece
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
scene="$1"
pieces="$2"
outdir="$3"
shift 3
traco="${TRACO:-traco}"
i="$SLURM_ARRAY_TASK_ID"
# The task's own cores: traco's CPU path would otherwise take every core of the node.
"$traco" render "$scene" --tile "$i/$pieces" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --progress json -o "$outdir/piece-$i.exr" "$@" 2> "$outdir/piece-$i.log"
