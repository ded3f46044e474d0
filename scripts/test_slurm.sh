#!/usr/bin/env bash
# make test-slurm: the sharded afm_rc sweep of docs/SWEEPS.md as an array job on a one-node Slurm
# cluster started here on localhost, proven equal to one unsharded run bit for bit.
# Installs Debian's slurm-wlm and munge (scripts/setup.sh: as root), writes a munge key and a
# slurm.conf for one node (no accounting, proctrack/linuxproc, task/none, state under a temporary
# folder), starts munged, slurmctld and slurmd in the foreground of this script, waits for the node
# (sinfo), submits scripts/slurm_sweep.sbatch (the recipe of docs/SWEEPS.md) with
# sbatch --wait --array=0-<SHARDS-1> --cpus-per-task=<CPUS_PER_TASK>, runs `spm-rc merge` (which
# checks every shard's manifest), runs the same config once unsharded and compares the two
# sweep.csv with cmp; the daemons are stopped and the folder removed on any exit.
# Parameters (environment): BIN (build/bin), CONFIG (studies/afm_rc/rc.toml), SHARDS (4),
# CPUS_PER_TASK (1: four 1-CPU tasks fit a 2-CPU node two at a time), KEEP=1 keeps the folder.
# The study's own [sweep] grid; the stage's other parts (tracking, margins) cut by --set, the same
# for every run (merge refuses shards of differing configs).
# Exit 0: equal; 1: the files differ or a job failed; 2: bad parameters; 3: environment (a
# daemon did not come up, missing stage executable).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin}
CONFIG=${CONFIG:-studies/afm_rc/rc.toml}
SHARDS=${SHARDS:-4}
CPUS_PER_TASK=${CPUS_PER_TASK:-1}
SETS=(--set tracking.truth=false --set tracking.trajectory_periods=0 --set 'tracking.scan_hz=[25.0]'
      --set tracking.periods=3 --set m1_sweep.periods=3 --set m1_sweep.m1_max=2 --set analysis.grid_points=1000)

fail() { echo "test-slurm: error: $2" >&2; exit "$1"; }
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || fail 2 "SHARDS must be a positive integer (got '$SHARDS')"
[[ "$CPUS_PER_TASK" =~ ^[1-9][0-9]*$ ]] || fail 2 "CPUS_PER_TASK must be a positive integer (got '$CPUS_PER_TASK')"
[ "$CPUS_PER_TASK" -le "$(nproc)" ] || fail 2 "CPUS_PER_TASK=$CPUS_PER_TASK exceeds the node's $(nproc) CPUs"
[ -f "$CONFIG" ] || fail 2 "no config $CONFIG"
[ -x "$BIN/spm-rc" ] || fail 3 "no $BIN/spm-rc: run make build first"
bash scripts/setup.sh slurm-wlm munge

tmp=$(mktemp -d /tmp/spm-slurm.XXXXXX)
pids=()
cleanup() {
  local rc=$?
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill "${pids[i]}" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ "$rc" -ne 0 ]; then
    for f in "$tmp"/log/*.log "$tmp"/jobs/*.out; do
      [ -s "$f" ] && { echo "--- $f (last lines)" >&2; tail -n 15 "$f" >&2; }
    done
  fi
  if [ "${KEEP:-0}" = 1 ]; then echo "test-slurm: kept $tmp"; else rm -rf "$tmp"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
mkdir -p "$tmp"/{munge,log,state,spool,jobs}
chmod 711 "$tmp/munge"

# munge: its own key and socket (the system's /etc/munge stays untouched).
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.sock" \
  --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" \
  --log-file="$tmp/log/munged.log" >"$tmp/log/munged.stderr.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$tmp/munge/munge.sock" ] && break; sleep 0.1; done
munge --socket="$tmp/munge/munge.sock" -n | unmunge --socket="$tmp/munge/munge.sock" >/dev/null ||
  fail 3 "munged did not come up ($tmp/log/munged.log)"

# One node on localhost with all its CPUs; no accounting; no cgroups.
export SLURM_CONF="$tmp/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=spmtest
SlurmctldHost=localhost
SlurmUser=$(id -un)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.sock
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=spm Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -i >"$tmp/log/slurmctld.stderr.log" 2>&1 &
pids+=($!)
slurmd -D -N localhost >"$tmp/log/slurmd.stderr.log" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -N -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail 3 "the node did not come up (sinfo: '${state}')"
echo "test-slurm: one-node cluster up ($(nproc) CPUs): $(sinfo -h -o '%P %a %D %t %c')"

# The recipe of docs/SWEEPS.md: the array job, then the merge.
start=$(date +%s)
SPM_BIN="$BIN" sbatch --wait --quiet --array=0-$((SHARDS - 1)) --cpus-per-task="$CPUS_PER_TASK" \
  --output="$tmp/jobs/%A_%a.out" scripts/slurm_sweep.sbatch "$CONFIG" "$tmp/sweep" "${SETS[@]}" ||
  fail 1 "the array job failed"
echo "test-slurm: array job of $SHARDS tasks x $CPUS_PER_TASK CPU done in $(($(date +%s) - start)) s"
"$BIN/spm-rc" merge --quiet --out "$tmp/merged" "$tmp"/sweep/shard-* || fail 1 "spm-rc merge refused the shards"

start=$(date +%s)
"$BIN/spm-rc" --config "$CONFIG" --threads "$(nproc)" --quiet --out "$tmp/full" "${SETS[@]}" ||
  fail 1 "the unsharded run failed"
echo "test-slurm: unsharded run done in $(($(date +%s) - start)) s"
cmp "$tmp/full/sweep.csv" "$tmp/merged/sweep.csv" || fail 1 "merged sweep.csv differs from the unsharded run"
echo "test-slurm: merged sweep.csv of $SHARDS shards equals the unsharded run bit for bit ($(($(wc -l < "$tmp/full/sweep.csv") - 1)) grid points)"
