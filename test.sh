#!/usr/bin/env bash
# Runs every test of traco. The GPU tests need a Vulkan device; where no lavapipe driver is
# installed, Mesa's (Debian package mesa-vulkan-drivers) is installed first.
set -euo pipefail
cd "$(dirname "$0")"

if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  echo "test.sh: installing Mesa's lavapipe Vulkan driver (mesa-vulkan-drivers)"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq mesa-vulkan-drivers >/dev/null
fi

# Mesa's Wayland probe complains on every adapter without this; its shader cache stays in target/.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
export MESA_SHADER_CACHE_DIR="${MESA_SHADER_CACHE_DIR:-$PWD/target/mesa-shader-cache}"

log="$(mktemp)"
trap 'rm -f "$log"' EXIT
status=0
cargo test --release "$@" 2>&1 | tee "$log" || status=$?
# One closing line over every test binary.
awk '/^test result:/ { p += $4; f += $6; i += $8 } END { printf "tests: %d passed, %d failed, %d skipped\n", p, f, i }' "$log"
exit "$status"
