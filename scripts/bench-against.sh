#!/usr/bin/env bash
# Times this tree's release build against commit REV's on the showcase at 1280×720, 9 spp
# (`traco bench`), the two builds alternating for ROUNDS rounds so that the machine's drift,
# up to 1.6× between hours here, stays out of the ratio. Prints each round's M rays/s per
# backend, the medians over the rounds and their ratio, and whether the two builds render the
# showcase to the same pixel values on each path (and if not, by how much).
#   scripts/bench-against.sh REV [ROUNDS]        e.g. scripts/bench-against.sh 1802995 5
set -euo pipefail
if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: scripts/bench-against.sh REV [ROUNDS]" >&2
  exit 2
fi
rev="$1"
rounds="${2:-5}"
if ! [[ "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "bench-against: ROUNDS must be a whole number from 1, not $rounds" >&2
  exit 2
fi
cd "$(dirname "$0")/.."
git rev-parse --verify --quiet "$rev^{commit}" > /dev/null || {
  echo "bench-against: $rev is no commit of this repository" >&2
  exit 2
}
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
  made_xdg="$XDG_RUNTIME_DIR"
fi
# Outside the tree: a checkout inside it would take itself for a member of this workspace.
old="${TMPDIR:-/tmp}/traco-against/$(git rev-parse --short "$rev")"
if [ ! -d "$old" ]; then
  git worktree add --detach "$old" "$rev" > /dev/null
fi
# Each build in its own target directory, so that neither rebuilds the other.
(cd "$old" && cargo build --release --quiet --bin traco)
cargo build --release --quiet --bin traco
bins=("$old/target/release/traco" "target/release/traco")
names=("$rev" "this tree")
log="$(mktemp)"
tmp=""
# What the script made goes however it ends.
trap 'rm -rf "$log" ${tmp:+"$tmp"} ${made_xdg:+"$made_xdg"}' EXIT
for round in $(seq "$rounds"); do
  for i in 0 1; do
    # One line per backend: round, build, backend, M rays/s (found by the table's header).
    "${bins[$i]}" bench --samples 9 --runs 3 --backends cpu,gpu 2> /dev/null | awk -F'|' \
      -v round="$round" -v build="$i" '
        /Mrays\/s/ { for (c = 1; c <= NF; c++) if ($c ~ /Mrays/) col = c }
        col && $2 ~ /^ *(cpu|gpu) *$/ { gsub(/ /, "", $2); print round, build, $2, $col + 0 }' \
      | tee -a "$log"
  done
done
python3 - "$log" "${names[@]}" <<'EOF'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1])]
names = sys.argv[2:]
for backend in ("cpu", "gpu"):
    med = [statistics.median(float(r[3]) for r in rows if r[1] == str(b) and r[2] == backend)
           for b in (0, 1)]
    print(f"{backend}: {names[0]} {med[0]:.2f}, {names[1]} {med[1]:.2f} M rays/s "
          f"(median of the rounds): {med[1] / med[0]:.2f}x")
EOF
tmp="$(mktemp -d)"
for backend in cpu gpu; do
  for i in 0 1; do
    "${bins[$i]}" render scenes/showcase.toml --backend "$backend" --quiet -o "$tmp/$i-$backend.exr" \
      > /dev/null 2>&1
  done
  # Pixel values, not file bytes: the EXR header carries the build's version and settings.
  # `traco compare` fails beyond the CPU-versus-GPU tolerance; its line says by how much.
  line="$(target/release/traco compare "$tmp/0-$backend.exr" "$tmp/1-$backend.exr" 2>&1 || true)"
  case "$line" in
    *"max 0.00e0 in linear light"*"non-finite 0+0"*) echo "$backend: the same pixel values" ;;
    *) echo "$backend: the images differ: $line" ;;
  esac
done
rm -rf "$tmp" "$log"
