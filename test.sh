#!/usr/bin/env bash
# Runs every test of traco. The GPU tests need a Vulkan device: Mesa's lavapipe, installed (from
# Debian 12's backports suite, for Mesa 25) by scripts/install-lavapipe.sh where it is missing.
set -euo pipefail
cd "$(dirname "$0")"

scripts/install-lavapipe.sh

# Mesa's Wayland probe complains on every adapter without this; its shader cache stays in target/.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
export MESA_SHADER_CACHE_DIR="${MESA_SHADER_CACHE_DIR:-$PWD/target/mesa-shader-cache}"

# Build the tests of the renderer and of its harness (and the binaries they run), then say which
# driver the GPU tests run on. The `ci` profile is release without its cross-crate pass (Cargo.toml).
cargo test --profile ci --workspace --no-run --quiet "$@"
cargo build --profile ci --bin traco --quiet
target/ci/traco info

log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
cargo test --profile ci --workspace --no-fail-fast "$@" 2>&1 | tee "$log" || status=$?
# A render farm for real: the showcase as a Slurm job array on a one-node cluster, merged and
# compared with the whole render byte for byte (only for the whole suite, not a filtered run).
if [ "$#" -eq 0 ]; then
  if TRACO=target/ci/traco scripts/slurm-test.sh 8 2>&1 | tee -a "$log"; then
    echo "test result: ok. 1 passed; 0 failed; 0 ignored; slurm" >> "$log"
  else
    echo "test result: FAILED. 0 passed; 1 failed; 0 ignored; slurm" >> "$log"
    status=1
  fi
fi
# One closing line over every test binary.
awk '/^test result:/ { p += $4; f += $6; i += $8 } END { printf "tests: %d passed, %d failed, %d skipped\n", p, f, i }' "$log"
exit "$status"
