#!/usr/bin/env bash
# A one-machine Slurm cluster on localhost (munged, slurmctld, slurmd), for
# trying the slurm executor and for its tests. Debian 12, as root, no systemd
# needed. Idempotent: a cluster already answering is left running.
#
#   deploy/slurm/single-node-cluster.sh start [DIR]   # prints: export SLURM_CONF=DIR/slurm.conf
#   deploy/slurm/single-node-cluster.sh stop  [DIR]
#
# DIR (default /tmp/segfill-slurm) holds slurm.conf, state, spool and logs.
# Exit 0 only when `sinfo` shows the node idle or busy and a test job ran.
set -euo pipefail
action=${1:-start}
dir=${2:-${SEGFILL_SLURM_DIR:-/tmp/segfill-slurm}}
conf=$dir/slurm.conf
export SLURM_CONF=$conf

die() {
  echo "single-node-cluster: $*" >&2
  for log in "$dir"/slurmctld.log "$dir"/slurmd.log; do
    [ -f "$log" ] && { echo "--- $log (last lines)" >&2; tail -n 20 "$log" >&2; }
  done
  exit 1
}

stop() {
  for pidfile in "$dir"/slurmd.pid "$dir"/slurmctld.pid; do
    if [ -f "$pidfile" ]; then
      pid=$(cat "$pidfile")
      # only our daemon: a stale pid file may name another process by now
      case "$(cat "/proc/$pid/comm" 2>/dev/null)" in
        slurmd | slurmctld) kill "$pid" 2>/dev/null || true ;;
        *) rm -f "$pidfile"; continue ;;
      esac
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      rm -f "$pidfile"
    fi
  done
}

if [ "$action" = stop ]; then
  stop
  exit 0
fi
[ "$action" = start ] || die "usage: $0 start|stop [DIR]"
[ "$(id -u)" -eq 0 ] || die "needs root (slurmd runs jobs as their users)"
for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null || die "$tool not found: apt-get install slurm-wlm munge"
done

mkdir -p "$dir"/state "$dir"/spool
host=$(hostname -s)
cpus=$(nproc)
mem_mb=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 * 9 / 10))
cat > "$conf.new" <<CONF
# written by deploy/slurm/single-node-cluster.sh
ClusterName=segfill-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
# in containers: cgroup tracking reported jobs that failed in slurmd as
# COMPLETED with exit 0 (../shared/NOTES-platform.md)
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
SwitchType=switch/none
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MinJobAge=600
DefMemPerCPU=500
SchedulerParameters=sched_interval=1,bf_interval=1
JobRequeue=1
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
if ! cmp -s "$conf.new" "$conf"; then
  stop  # a cluster started from another config: start it again from this one
  mv "$conf.new" "$conf"
else
  rm -f "$conf.new"
fi

# munge: one key, the daemon as its own user
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  [ -s /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || /usr/sbin/create-munge-key -f; }
  mkdir -p /run/munge && chown munge:munge /run/munge
  runuser -u munge -- /usr/sbin/munged || die "munged did not start"
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n | unmunge >/dev/null || die "munge does not answer"
fi

if ! scontrol ping 2>/dev/null | grep -q UP; then
  stop
  slurmctld -c -f "$conf" || die "slurmctld did not start"
  for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
  scontrol ping | grep -q UP || die "slurmctld does not answer"
fi
if ! [ -f "$dir/slurmd.pid" ] || ! kill -0 "$(cat "$dir/slurmd.pid")" 2>/dev/null; then
  slurmd -f "$conf" || die "slurmd did not start"
fi
for _ in $(seq 100); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  case "$state" in idle* | mixed* | allocated*) break ;; esac
  sleep 0.2
done
case "$state" in idle* | mixed* | allocated*) ;; *) die "node $host is '$state', not idle" ;; esac

# a job that writes a file proves the node runs jobs (Slurm's own state is not enough)
probe=$dir/probe.$$
rm -f "$probe"
srun -t 1 -N1 -n1 sh -c "echo ok > '$probe'" >/dev/null 2>&1 || die "srun failed"
[ "$(cat "$probe" 2>/dev/null)" = ok ] || die "a test job did not run on $host"
rm -f "$probe"
echo "export SLURM_CONF=$conf"
