#!/usr/bin/env bash
# Renders every shipped scene and every stress scene on both paths with the traco binary $1,
# into the directory $2 (EXR: every bit of every pixel), so that two builds can be compared byte for byte:
#   scripts/render-all.sh old/traco /tmp/a; scripts/render-all.sh target/release/traco /tmp/b
#   diff -r /tmp/a /tmp/b && echo "same bytes"
set -euo pipefail
bin="$1"
out="$2"
cd "$(dirname "$0")/.."
mkdir -p "$out"
for scene in scenes/*.toml scenes/*.glb scenes/stress/*.toml; do
  file="$(basename "$scene")"
  name="$(basename "$(dirname "$scene")")-${file%.*}"
  for backend in cpu gpu; do
    "$bin" render "$scene" --backend "$backend" --quiet -o "$out/$name-$backend.exr" 2>/dev/null
  done
done
# The adaptive sampler (CPU path) and the generic kernel, on the showcase.
"$bin" render scenes/showcase.toml --backend cpu --sampler adaptive --samples 16 --quiet \
  -o "$out/showcase-adaptive-cpu.exr" 2>/dev/null
"$bin" render scenes/showcase.toml --backend gpu --no-specialize --quiet \
  -o "$out/showcase-generic-gpu.exr" 2>/dev/null
ls "$out" | wc -l
