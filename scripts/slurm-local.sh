#!/usr/bin/env bash
# A single-node Slurm for the tests and for trying `psoc sweep slurm` on one machine:
#
#   scripts/slurm-local.sh start    # munged + slurmctld + slurmd, in their own folder
#   eval "$(scripts/slurm-local.sh env)"   # export SLURM_CONF for sbatch / squeue
#   scripts/slurm-local.sh status
#   scripts/slurm-local.sh stop     # ends exactly the daemons `start` started
#
# Needs Debian's slurm-wlm and munge (apt-get install slurm-wlm munge) and root (slurmd runs
# jobs as their submitting user). No systemd: every daemon runs with its own config, key,
# socket, log and pid file under $SLURM_LOCAL_DIR (default target/slurm-local).
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIR=${SLURM_LOCAL_DIR:-$ROOT/target/slurm-local}
CONF=$DIR/slurm.conf
MUNGE_SOCKET=$DIR/munge/munge.socket
PIDS=(munged slurmctld slurmd)

need() {
  command -v "$1" >/dev/null 2>&1 || { echo "slurm-local: $1 not found (apt-get install slurm-wlm munge)" >&2; exit 2; }
}

pid_of() { cat "$DIR/$1.pid" 2>/dev/null || true; }

running() {
  local p; p=$(pid_of "$1")
  [[ -n "$p" ]] && kill -0 "$p" 2>/dev/null
}

write_conf() {
  local host mem cpus node
  host=$(hostname -s)
  # The node line as slurmd sees the machine, with RealMemory a little under what it detects.
  node=$(slurmd -C | head -1)
  cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$node")
  mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node")
  mem=$(( mem * 9 / 10 ))
  cat >"$CONF" <<EOF
ClusterName=psoc-local
SlurmctldHost=${host}(127.0.0.1)
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MailProg=/bin/true
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MaxArraySize=100001
NodeName=${host} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=local Nodes=${host} Default=YES MaxTime=INFINITE State=UP
EOF
}

wait_for() {
  local what=$1 i
  for i in $(seq 1 100); do
    if eval "$what" >/dev/null 2>&1; then return 0; fi
    sleep 0.1
  done
  return 1
}

start() {
  need munged; need slurmctld; need slurmd; need sbatch
  if running slurmctld; then echo "slurm-local: already running in $DIR"; return 0; fi
  mkdir -p "$DIR"/{munge,state,spool}
  chmod 700 "$DIR/munge"
  [[ -f $DIR/munge/munge.key ]] || { head -c 1024 /dev/urandom >"$DIR/munge/munge.key"; chmod 400 "$DIR/munge/munge.key"; }
  munged --force --socket="$MUNGE_SOCKET" --key-file="$DIR/munge/munge.key" \
    --log-file="$DIR/munge/munged.log" --pid-file="$DIR/munged.pid" --seed-file="$DIR/munge/munged.seed"
  wait_for "[ -S $MUNGE_SOCKET ]" || { echo "slurm-local: munged did not start (see $DIR/munge/munged.log)" >&2; exit 1; }
  write_conf
  SLURM_CONF=$CONF slurmctld -f "$CONF"
  SLURM_CONF=$CONF slurmd -f "$CONF"
  if ! wait_for "SLURM_CONF=$CONF sinfo -h -o %T | grep -Eq '^(idle|mixed|allocated)'"; then
    echo "slurm-local: the node did not come up; see $DIR/slurmctld.log and $DIR/slurmd.log" >&2
    exit 1
  fi
  echo "slurm-local: running in $DIR; export SLURM_CONF=$CONF"
}

stop() {
  local d p
  # slurmd first (it runs the jobs), then the controller, then munged.
  for d in slurmd slurmctld munged; do
    p=$(pid_of "$d")
    if [[ -n "$p" ]] && kill -0 "$p" 2>/dev/null; then
      kill "$p"
      wait_for "! kill -0 $p" || kill -9 "$p" 2>/dev/null || true
    fi
    rm -f "$DIR/$d.pid"
  done
  echo "slurm-local: stopped"
}

status() {
  local d
  for d in "${PIDS[@]}"; do
    if running "$d"; then echo "$d: running (pid $(pid_of "$d"))"; else echo "$d: stopped"; fi
  done
  if running slurmctld; then SLURM_CONF=$CONF sinfo; fi
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  env) echo "export SLURM_CONF=$CONF" ;;
  *) echo "usage: $0 start|stop|status|env" >&2; exit 2 ;;
esac
