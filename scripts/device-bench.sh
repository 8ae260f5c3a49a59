#!/usr/bin/env bash
# On a machine with a real GPU, in one go (about 8 minutes at most): the adapter, the GPU tests
# on it, the showcase and the instancing scene at 1920×1080 and 3840×2160 with 1 and 16 samples
# per pixel on the GPU path (median of 3 warm runs, Mrays/s), and the agreement of the GPU path
# with the CPU path at 1920×1080. The results go to stdout and, as Markdown, to $OUT (or
# target/device-bench) for docs/BENCHMARKS.md.
#   scripts/device-bench.sh
# TRACO names a prebuilt binary (default: target/release/traco, built here where cargo is);
# DEVICE_BENCH_SIZES overrides the sizes (e.g. "320x180" to try the script on lavapipe).
set -uo pipefail
cd "$(dirname "$0")/.."
out="${OUT:-target/device-bench}"
mkdir -p "$out"
report="$out/device-bench.md"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
traco="${TRACO:-target/release/traco}"
if [ -n "${TRACO:-}" ] && [ ! -x "$TRACO" ]; then
  echo "device-bench: TRACO=$TRACO is not an executable traco" >&2
  exit 2
fi
if [ ! -x "$traco" ]; then
  cargo build --release --quiet || { echo "device-bench: no binary and no build" >&2; exit 1; }
fi
sizes=(${DEVICE_BENCH_SIZES:-1920x1080 3840x2160})
deadline=$((SECONDS + 480))
# Seconds a step may take: at most CAP, and no more than is left of the 8 minutes.
budget() {
  local left=$((deadline - SECONDS))
  if [ "$left" -lt "$1" ]; then echo "$((left > 1 ? left : 1))"; else echo "$1"; fi
}

{
  echo "# Device benchmark, $(date -u +%Y-%m-%d)"
  echo
  echo '```'
  "$traco" info
  echo '```'
} | tee "$report"

# The GPU tests on this adapter, where the tests can be built here.
if command -v cargo > /dev/null; then
  echo "## GPU tests" | tee -a "$report"
  if timeout 240 cargo test --profile ci --test gpu --test farm --test ray_queries 2>&1 | tee "$out/gpu-tests.log" | grep -E '^test result|FAILED|panicked'; then
    grep -E '^test result' "$out/gpu-tests.log" | tee -a "$report" > /dev/null
  else
    echo "GPU tests: failed or timed out (log: $out/gpu-tests.log)" | tee -a "$report"
  fi
else
  echo "GPU tests: not run (no cargo on this machine)" | tee -a "$report"
fi

# The kernel's own BVH walks, and the adapter's ray queries where it has them (`traco info`
# says: "ray queries yes").
traversals="software"
if "$traco" info 2> /dev/null | grep -q "ray queries yes"; then
  traversals="software hardware"
fi
echo | tee -a "$report"
echo "| scene | size | spp | traversal | median wall (s) | Mrays/s |" | tee -a "$report"
echo "|---|---|---:|---|---:|---:|" | tee -a "$report"
for scene in showcase instancing; do
  for size in "${sizes[@]}"; do
    w="${size%x*}"
    h="${size#*x}"
    for spp in 1 16; do
      for traversal in $traversals; do
        if [ "$SECONDS" -gt "$deadline" ]; then
          echo "| $scene | $size | $spp | $traversal | not run: past the time budget | |" | tee -a "$report"
          continue
        fi
        # `bench` prints | backend | device | traversal | spp | median | min / max | Mrays/s | …
        row=$(timeout "$(budget 120)" "$traco" bench "scenes/$scene.toml" --width "$w" --height "$h" \
          --samples "$spp" --backends gpu --traversal "$traversal" --runs 3 2> /dev/null | grep '^| gpu')
        median=$(echo "$row" | cut -d'|' -f6 | tr -d ' ')
        mrays=$(echo "$row" | cut -d'|' -f8 | tr -d ' ')
        echo "| $scene | $size | $spp | $traversal | ${median:-failed} | ${mrays:-} |" | tee -a "$report"
      done
    done
  done
done

# The GPU path against the CPU reference, as the tests compare them.
echo | tee -a "$report"
w="${sizes[0]%x*}"
h="${sizes[0]#*x}"
for scene in showcase instancing; do
  if [ "$SECONDS" -gt "$deadline" ]; then
    echo "$scene at ${w}x${h}: GPU against CPU not compared: past the time budget" | tee -a "$report"
    continue
  fi
  for backend in gpu cpu; do
    timeout "$(budget 120)" "$traco" render "scenes/$scene.toml" --width "$w" --height "$h" --samples 1 \
      --backend "$backend" --quiet -o "$out/$scene-$backend.exr" 2> /dev/null || true
  done
  echo "$scene at ${w}x${h}, 1 spp, GPU against CPU: $("$traco" compare "$out/$scene-cpu.exr" "$out/$scene-gpu.exr" 2>&1)" | tee -a "$report"
done
echo "device-bench: $((SECONDS)) s; report in $report"
