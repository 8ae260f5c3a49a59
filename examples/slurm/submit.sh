#!/usr/bin/env bash
# Renders SCENE as N pieces on a Slurm cluster and merges them into OUTPUT:
#   examples/slurm/submit.sh SCENE N OUTDIR OUTPUT [traco render options...]
# Prints the array job's id and the merge job's, on one line; `squeue` follows them. OUTDIR must be on a
# disk every node sees (the pieces and their logs go there). TRACO names the binary (default:
# traco on PATH).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ $# -lt 4 ]; then
  echo "usage: submit.sh SCENE N OUTDIR OUTPUT [traco render options...]" >&2
  exit 2
fi
# render.sbatch sets these for each piece: given again, every task would fail on its own.
for a in "${@:5}"; do
  case "$a" in
    --tile | --tile=* | --crop | --crop=* | -o | -o* | --output | --output=* | --threads | \
      --threads=* | --progress | --progress=*)
      case "$a" in -o*) a=-o ;; esac
      why=""
      [ "${a%%=*}" = --threads ] && why=" (the task's --cpus-per-task)"
      echo "submit.sh: ${a%%=*} is set by render.sbatch for each piece$why" >&2
      exit 2
      ;;
  esac
done
pieces="$2"
[[ "$pieces" =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: N must be a whole number from 1, not $pieces" >&2; exit 2; }
mkdir -p "$3"
# The jobs run in OUTDIR: every path they are given is absolute.
scene="$(realpath "$1")"
outdir="$(realpath "$3")"
output="$(realpath -m "$4")"
shift 4
if [ -n "${TRACO:-}" ] && [ -x "$TRACO" ]; then
  export TRACO="$(realpath "$TRACO")"
fi
array=$(sbatch --parsable --array=0-$((pieces - 1)) --chdir="$outdir" \
  "$here/render.sbatch" "$scene" "$pieces" "$outdir" "$@")
merge=$(sbatch --parsable --dependency=afterok:"${array%%;*}" --chdir="$outdir" \
  "$here/merge.sbatch" "$outdir" "$output" "$pieces")
echo "${array%%;*} ${merge%%;*}"
