#!/usr/bin/env bash
# A real Slurm cluster on this one machine as a test fixture: installs Slurm and munge from the
# distribution's packages where missing, starts munged, slurmctld and slurmd with their own
# configuration, key and state in a temporary directory, submits the showcase as an array of
# PIECES tasks with examples/slurm/submit.sh, waits for the merge job, and checks the merged image
# against a whole render, byte for byte. Everything it started is stopped, whatever happens.
#   scripts/slurm-test.sh [PIECES ...]      (default: 8; several counts are timed in turn)
# TRACO names the binary (default: target/release/traco, built first if missing). Needs root
# (slurmd runs the tasks as the submitting user, and apt-get installs): run by another user it
# runs itself again through sudo, once the binary is built.
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$PWD"
counts=("${@:-8}")
traco="${TRACO:-$repo/target/release/traco}"
if [ -n "${TRACO:-}" ] && [ ! -x "$TRACO" ]; then
  echo "slurm-test: TRACO=$TRACO is not an executable traco" >&2
  exit 2
fi
for n in "${counts[@]}"; do
  [[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "slurm-test: PIECES must be whole numbers from 1, not $n" >&2; exit 2; }
done
[ -x "$traco" ] || cargo build --release --quiet
scene="$repo/scenes/showcase.toml"

if [ "$(id -u)" != 0 ]; then
  if command -v sudo > /dev/null; then
    traco="$(realpath "$traco")"
    exec sudo env TRACO="$traco" bash "$0" "${counts[@]}"
  fi
  echo "slurm-test: needs root or sudo (to install Slurm and to run slurmd)" >&2
  exit 1
fi
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  echo "slurm-test: installing slurm-wlm and munge"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    slurm-wlm munge > /dev/null
fi

dir="$(mktemp -d /tmp/traco-slurm.XXXXXX)"
pids=()
stop() {
  # The daemons by their pid files, and anything else still naming this directory.
  for f in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
    [ -s "$f" ] && pids+=("$(cat "$f")")
  done
  # Jobs still queued or running first (their steps end with them), then the daemons.
  if [ -n "${SLURM_CONF:-}" ]; then
    scancel --quiet --full -u "$(id -un)" 2> /dev/null || true
    sleep 1
  fi
  pkill -f "$dir" 2> /dev/null || true
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$p" 2> /dev/null || true
  done
  rm -rf "$dir"
}
trap stop EXIT
mkdir -p "$dir"/{key,munge,state,spool,log,out}
# munged wants its key private and its socket's directory open to all.
chmod 755 "$dir" "$dir/munge"
chmod 700 "$dir/key"
head -c 1024 /dev/urandom > "$dir/key/munge.key"
chmod 400 "$dir/key/munge.key"
munged --key-file="$dir/key/munge.key" --socket="$dir/munge/munge.sock" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/seed"

host="$(hostname)"
# Ports of our own, so that a Slurm already on the machine is not disturbed.
cat > "$dir/slurm.conf" << EOF
ClusterName=traco-test
SlurmctldHost=$host
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.sock
CryptoType=crypto/munge
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/builtin
# A merge whose pieces failed is cancelled instead of waiting forever.
SchedulerParameters=kill_invalid_depend
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$dir/slurm.conf"
slurmctld
slurmd
node_state() { sinfo -h -o %t 2> /dev/null || true; }
for _ in $(seq 100); do
  [[ "$(node_state)" == *idle* ]] && break
  sleep 0.2
done
[[ "$(node_state)" == *idle* ]] || { echo "slurm-test: the node never came up" >&2; cat "$dir/log/"* >&2; exit 1; }
echo "slurm-test: a one-node cluster ($(sinfo -h -o '%c CPUs, %P')) is up, Slurm $(sinfo -V | cut -d' ' -f2)"

# The reference: the whole frame in one process, on the CPU path like the pieces.
start=$(date +%s.%N)
"$traco" render "$scene" --backend cpu --quiet -o "$dir/whole.png" 2> /dev/null
whole=$(echo "$(date +%s.%N) - $start" | bc)
printf 'slurm-test: whole frame in one process: %.2f s\n' "$whole"

status=0
for n in "${counts[@]}"; do
  out="$dir/out/$n"
  # A piece left in OUTDIR by an earlier run with twice the pieces: the merge takes pieces 0 to
  # n-1 by name, so this one, which overlaps them, must not reach it.
  mkdir -p "$out"
  "$traco" render "$scene" --backend cpu --tile "$n/$((2 * n))" --quiet -o "$out/piece-$n.exr" 2> /dev/null
  start=$(date +%s.%N)
  ids=$(TRACO="$traco" examples/slurm/submit.sh "$scene" "$n" "$out" "$out/frame.png" --backend cpu) || {
    echo "slurm-test: $n pieces: submission failed" >&2
    status=1
    continue
  }
  read -r array_job merge_job <<< "$ids"
  # Wait for the merge job, which waits for every piece.
  for _ in $(seq 3000); do
    state=$( (scontrol show job "$merge_job" 2> /dev/null || true) | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 || true)
    case "$state" in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
    sleep 0.2
  done
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  if [ "$state" != COMPLETED ]; then
    echo "slurm-test: $n pieces: the merge job ended $state" >&2
    cat "$out"/*.out "$out"/*.log >&2 || true
    status=1
    continue
  fi
  # Each piece's render time (its JSON summary) against its process's whole life in Slurm.
  render_s=$(cat "$out"/piece-*.log | grep '"event":"done"' | sed 's/.*"seconds":\([0-9.e-]*\).*/\1/' | paste -sd+ | bc)
  # Where the time went, from Slurm's own start and end times (whole seconds).
  epoch() { date -d "$1" +%s; }
  times() { scontrol show job "$1" | grep -o "$2=[0-9T:-]*" | cut -d= -f2 | sort; }
  first_start=$(epoch "$(times "$array_job" StartTime | head -1)")
  last_end=$(epoch "$(times "$array_job" EndTime | tail -1)")
  merge_start=$(epoch "$(times "$merge_job" StartTime)")
  merge_end=$(epoch "$(times "$merge_job" EndTime)")
  if cmp -s "$dir/whole.png" "$out/frame.png"; then
    printf 'slurm-test: %d pieces: the merged frame equals the whole render byte for byte; %.2f s from submission to merged; the pieces ran %d s from the first start to the last end, %.2f s of rendering in all; the merge started %d s after the last piece and took %d s\n' \
      "$n" "$wall" $((last_end - first_start)) "$render_s" $((merge_start - last_end)) $((merge_end - merge_start))
  else
    echo "slurm-test: $n pieces: the merged frame differs from the whole render" >&2
    status=1
  fi
done
exit "$status"
