#!/usr/bin/env bash
# A single-node SLURM on 127.0.0.1 for tests and trying `c2hrl submit --slurm` on one machine:
# Debian's slurm-wlm (installed if missing), both daemons as root with no authentication
# (auth/none, cred/none: for a local test cluster only), state and logs in one folder.
#
#   scripts/slurm-local.sh start    # prints the SLURM_CONF to export for sbatch/squeue/sinfo
#   scripts/slurm-local.sh stop     # stops exactly the daemons `start` started, by their pid
#
# The folder is $C2HRL_SLURM_DIR (default /tmp/c2hrl-slurm).
set -euo pipefail

dir="${C2HRL_SLURM_DIR:-/tmp/c2hrl-slurm}"
conf="$dir/slurm.conf"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

install() {
  if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null; then
    echo "installing slurm-wlm (Debian) ..." >&2
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm >/dev/null
  fi
}

write_conf() {
  mkdir -p "$dir/state" "$dir/spool"
  cat >"$conf" <<EOF
# Written by scripts/slurm-local.sh: one node, this machine, for tests.
ClusterName=c2hrl-local
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/none
CredType=cred/none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=${C2HRL_SLURMCTLD_PORT:-6817}
SlurmdPort=${C2HRL_SLURMD_PORT:-6818}
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

start() {
  install
  if running "$dir/slurmctld.pid" || running "$dir/slurmd.pid"; then
    echo "already running (pids in $dir); export SLURM_CONF=$conf" >&2
    echo "$conf"
    return
  fi
  write_conf
  as_root slurmctld -f "$conf"
  as_root slurmd -f "$conf" -N localhost
  export SLURM_CONF="$conf"
  for _ in $(seq 1 100); do
    if [ "$(sinfo -h -o %T 2>/dev/null | head -1)" = "idle" ]; then
      echo "local SLURM up; export SLURM_CONF=$conf" >&2
      echo "$conf"
      return
    fi
    sleep 0.2
  done
  echo "local SLURM did not become idle in 20 s; logs: $dir/slurmctld.log, $dir/slurmd.log" >&2
  sinfo >&2 || true
  exit 1
}

stop() {
  for daemon in slurmd slurmctld; do
    pidfile="$dir/$daemon.pid"
    if running "$pidfile"; then
      pid="$(cat "$pidfile")"
      as_root kill "$pid"
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
    rm -f "$pidfile"
  done
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: $0 start|stop" >&2; exit 2 ;;
esac
