#!/usr/bin/env bash
# Brings up a one-node Slurm on localhost (munged, slurmctld and slurmd from
# Debian's munge and slurm-wlm, with their own key, sockets, ports, state and
# pid files under a scratch folder), runs a sweep through it as a job array,
# runs the same sweep in local mode, and checks that the results are equal.
# The daemons are stopped by their process ids. Exit 77 (CTest: skipped)
# with the reason when the daemons cannot start.
#   tests/slurm/slurm_sweep.sh GPUSIM SOURCE_DIR SCRATCH
set -uo pipefail
gpusim=$1 src=$2 work=$3
skip() { echo "SKIPPED: $*"; exit 77; }
for t in munged mungekey slurmctld slurmd sbatch sinfo; do
  command -v "$t" >/dev/null || skip "$t is not installed (Debian packages munge and slurm-wlm)"
done
[ "$(id -u)" -eq 0 ] || skip "slurmd runs jobs as root here; run as root"

rm -rf "$work"; mkdir -p "$work"/{munge,state,spool,log}
chmod 700 "$work/munge"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null
  done
}
trap cleanup EXIT

# munged with its own key and socket.
mungekey --create --keyfile="$work/munge/munge.key" --force >/dev/null 2>&1 ||
  dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$work/munge/munge.key"
sock="$work/munge/munge.socket"
munged --foreground --force --socket="$sock" --key-file="$work/munge/munge.key" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" \
  --seed-file="$work/munge/munged.seed" >"$work/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || skip "munged did not start: $(tail -3 "$work/log/munged.log" "$work/log/munged.out" 2>/dev/null)"

# Ports of our own, away from the defaults (6817/6818).
base=$(( 20000 + ($$ % 20000) ))
node=$(hostname -s)
conf="$work/slurm.conf"
cat >"$conf" <<CONF
ClusterName=gpusimtest
SlurmctldHost=$node
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
# Start each array task as soon as a CPU frees up (the defaults wait seconds).
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,default_queue_depth=1000
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SwitchType=switch/none
PlugStackConfig=/dev/null
NodeName=$node CPUs=$(nproc) State=UNKNOWN
PartitionName=gpusim Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$conf
slurmctld -D -i -f "$conf" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" -N "$node" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'; then up=1; break; fi
  sleep 0.2
done
[ $up -eq 1 ] || skip "the Slurm daemons did not come up: $(tail -5 "$work/log/slurmctld.log" "$work/log/slurmd.log" "$work/log/"*.out 2>/dev/null)"
echo "slurm up: $(sinfo -h)"

# A 3 x 3 x 3 sweep: three traces, three core counts, three DRAM standards.
spec="$work/spec.yaml"
cat >"$spec" <<SPEC
traces:
  - $src/traces/glmark2/shading-shading_phong.trace
  - $src/traces/glmark2/texture-texture-filter_linear.trace
  - $src/traces/glmark2/effect2d-kernel_0_1_0_1-4_1_0_1_0.trace
grid:
  gpu.cores: [2, 4, 8]
  dram.preset: [lpddr4-3200, gddr5-7000, gddr6-14000]
  tex.l1.size_kb: [8, 16, 32]
fidelity: approximate
frames: 0-1
SPEC
"$gpusim" sweep "$spec" -o "$work/slurm-out" --slurm --wait --sbatch=--partition=gpusim -q || {
  echo "slurm sweep failed"; tail -20 "$work/log/slurmctld.log" "$work/log/slurmd.log"; exit 1; }
"$gpusim" sweep "$spec" -o "$work/local-out" -j "$(nproc)" -q || { echo "local sweep failed"; exit 1; }
ntasks=$(ls "$work/slurm-out/slurm/" | grep -c '^task-.*\.out$')
echo "array tasks run: $ntasks"
[ "$ntasks" -eq 81 ] || { echo "expected 81 array tasks"; exit 1; }
# Equal results: every column but the host seconds.
strip() { /usr/bin/python3 - "$1" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for r in rows:
    r.pop("host_seconds", None)
    print(sorted(r.items()))
PY
}
if ! diff <(strip "$work/slurm-out/results.csv") <(strip "$work/local-out/results.csv") >"$work/diff.txt"; then
  echo "Slurm and local results differ:"; head -20 "$work/diff.txt"; exit 1
fi
ok=$(grep -c ',ok,' "$work/slurm-out/results.csv")
echo "81 jobs through Slurm equal to local mode ($ok ok)"
[ "$ok" -eq 81 ] || exit 1
