#!/usr/bin/env bash
# A real single-node Slurm on this machine, for lunarlab's Slurm tests and for
# trying `--backend slurm` out: Debian's munge, slurmctld and slurmd, run as
# root without systemd or cgroups, with every file under one state folder.
#
#   bash tools/slurm-local.sh start    # installs the packages if needed, starts the daemons
#   bash tools/slurm-local.sh status   # sinfo
#   bash tools/slurm-local.sh stop     # stops them by their pid files
#
# The cluster's configuration is $LUNARLAB_SLURM_DIR/slurm.conf (default
# /tmp/lunarlab-slurm); `start` prints the `export SLURM_CONF=...` that the
# Slurm commands need. Needs root (apt and the daemons).
set -euo pipefail

dir="${LUNARLAB_SLURM_DIR:-/tmp/lunarlab-slurm}"
conf="$dir/slurm.conf"
host="$(hostname -s)"
export SLURM_CONF="$conf"

need_root() {
  if [ "$(id -u)" != 0 ]; then
    echo "slurm-local: needs root (it installs packages and runs the daemons as root)" >&2
    exit 1
  fi
}

install_packages() {
  if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    return
  fi
  echo "slurm-local: installing slurm-wlm and munge from Debian's packages" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null 2>&1 || {
    apt-get update -q >/dev/null 2>&1
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null
  }
}

start_munge() {
  mkdir -p /etc/munge /run/munge /var/log/munge /var/lib/munge
  [ -f /etc/munge/munge.key ] || mungekey -c >/dev/null
  chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
  chmod 0700 /etc/munge
  if ! pgrep -u munge munged >/dev/null 2>&1; then
    su -s /bin/sh munge -c /usr/sbin/munged
  fi
}

write_conf() {
  mkdir -p "$dir/state" "$dir/spool" "$dir/log"
  cat >"$conf" <<EOF
ClusterName=lunarlab-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
# A requeued job waits cred_expire seconds before it may start again (120 by
# default); the tests requeue tasks and need not wait that long (5 s: a
# requeued task restarts 6 s later, 11 s with 10).
AuthInfo=cred_expire=5
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
# Look at pending jobs every second, not Slurm's 60: a requeued task becomes
# eligible by the clock, and only this loop notices. batch_sched_delay=0
# starts the next array task as soon as one ends (by default it waits for
# the loop): an array of 20 tasks of 0.7 s, two at a time, takes 10.5 s
# instead of 20.
SchedulerParameters=sched_interval=1,bf_interval=1,batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.log
ReturnToService=2
MpiDefault=none
KillWait=30
MinJobAge=300
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

running() {
  local pidfile="$1"
  [ -f "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null
}

start() {
  need_root
  install_packages
  start_munge
  write_conf
  running "$dir/slurmctld.pid" || slurmctld
  running "$dir/slurmd.pid" || slurmd
  for _ in $(seq 1 60); do
    if sinfo -h -o "%T" 2>/dev/null | grep -q -E "^(idle|mixed|allocated)"; then
      echo "slurm-local: up ($host, $(nproc) CPUs, partition debug)" >&2
      echo "export SLURM_CONF=$conf"
      return
    fi
    sleep 1
  done
  echo "slurm-local: the node did not come up; see $dir/log/" >&2
  sinfo >&2 || true
  exit 1
}

stop() {
  for daemon in slurmd slurmctld; do
    if running "$dir/$daemon.pid"; then
      kill "$(cat "$dir/$daemon.pid")"
    fi
  done
  echo "slurm-local: stopped" >&2
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) sinfo ;;
  *)
    echo "usage: bash tools/slurm-local.sh start|stop|status" >&2
    exit 2
    ;;
esac
