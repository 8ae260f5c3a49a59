#!/usr/bin/env bash
# Renders every shipped scene and every stress scene on both paths with the traco binary $1,
# into the directory $2 (EXR: every bit of every pixel), so that two builds can be compared byte for byte:
#   scripts/render-all.sh old/traco /tmp/a; scripts/render-all.sh target/release/traco /tmp/b
#   diff -r /tmp/a /tmp/b && echo "same bytes"
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: scripts/render-all.sh TRACO OUTDIR" >&2
  exit 2
fi
# Both paths as given, before the script moves to the repository's root.
bin="$(realpath "$1")"
out="$(realpath -m "$2")"
if [ ! -x "$bin" ]; then
  echo "render-all: $1 is not an executable traco" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
mkdir -p "$out"
# A render that fails names its scene and shows its error, then the script stops.
render() {
  "$bin" render "$@" --quiet 2> "$out/.err" || {
    echo "render-all: traco render $* failed:" >&2
    cat "$out/.err" >&2
    exit 1
  }
}
for scene in scenes/*.toml scenes/*.glb scenes/stress/*.toml; do
  file="$(basename "$scene")"
  name="$(basename "$(dirname "$scene")")-${file%.*}"
  for backend in cpu gpu; do
    render "$scene" --backend "$backend" -o "$out/$name-$backend.exr"
  done
done
# The adaptive sampler (CPU path) and the generic kernel, on the showcase.
render scenes/showcase.toml --backend cpu --sampler adaptive --samples 16 \
  -o "$out/showcase-adaptive-cpu.exr"
render scenes/showcase.toml --backend gpu --no-specialize -o "$out/showcase-generic-gpu.exr"
rm -f "$out/.err"
ls "$out" | wc -l
