#!/usr/bin/env bash
# Fuzzes the scene parser, the glTF importer and the intersection routines with cargo-fuzz
# (libFuzzer), each for SECONDS (default 120), and prints the executions and findings of each.
# Not part of CI: it needs the nightly toolchain and `cargo install cargo-fuzz`. Findings land in
# fuzz/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds="${1:-120}"
if ! [[ "$seconds" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: scripts/fuzz.sh [SECONDS]   (a whole number from 1, not $seconds)" >&2
  exit 2
fi

# The parser starts from every shipped scene, the glTF importer from the shipped glTF scene.
mkdir -p corpus/parse_scene corpus/intersect corpus/load_gltf
cp ../scenes/*.toml ../scenes/stress/*.toml corpus/parse_scene/
cp ../scenes/*.glb corpus/load_gltf/

for target in parse_scene intersect load_gltf; do
  log="$(mktemp)"
  status=0
  cargo +nightly fuzz run -O "$target" -- -max_total_time="$seconds" -max_len=65536 \
    >"$log" 2>&1 || status=$?
  runs="$(grep -Eo 'Done [0-9]+ runs' "$log" | grep -Eo '[0-9]+' || echo '?')"
  findings="$(ls "artifacts/$target" 2>/dev/null | grep -cEv '^slow-unit' || true)"
  slow="$(ls "artifacts/$target" 2>/dev/null | grep -cE '^slow-unit' || true)"
  echo "fuzz $target: $runs executions in ${seconds} s, $findings finding(s), $slow slow input(s), exit $status"
  [ "$status" -eq 0 ] || tail -n 30 "$log"
  rm -f "$log"
done
