#!/usr/bin/env bash
# A one-node Slurm for tests, without systemd: munged, slurmctld and slurmd as background
# daemons, all state in one folder (default: a new temp folder). Prints the line to eval:
#   eval "$(scripts/slurm/start.sh)"     # sets SLURM_CONF (and TEXTURE_SLURM_DIR)
#   scripts/slurm/stop.sh                # stops the daemons of $TEXTURE_SLURM_DIR
# Needs Debian's slurm-wlm and munge (scripts/install-deps.sh) and root (slurmd runs jobs as
# their users). The node is `hostname -s` with proctrack/linuxproc and task/none (no cgroups).
set -euo pipefail
dir="${1:-$(mktemp -d /tmp/texture-slurm.XXXXXX)}"
mkdir -p "$dir"/{munge,state,spool,log}
chmod 700 "$dir/munge"
host="$(hostname -s)"
for tool in munged mungekey slurmctld slurmd scontrol; do
  command -v "$tool" >/dev/null || { echo "slurm/start.sh: $tool not found (apt-get install slurm-wlm munge)" >&2; exit 1; }
done
# Ports of our own, so that several test clusters (or a real one) on the machine do not meet.
base=$(( 20000 + RANDOM % 20000 ))
ctld_port=$base
slurmd_port=$((base + 1))
cpus=$(( $(nproc) > 4 ? $(nproc) : 4 ))  # oversubscribed on small machines: an array of 3 runs at once

mungekey --create --keyfile="$dir/munge/munge.key" --force >/dev/null
chmod 600 "$dir/munge/munge.key"
munged --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munge.seed" \
  --force

cat > "$dir/slurm.conf" <<CONF
ClusterName=texture-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/slurmd-%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
KillWait=20
SchedulerParameters=defer_batch=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=YES
CONF
export SLURM_CONF="$dir/slurm.conf"
slurmctld -f "$SLURM_CONF" -i >/dev/null 2>&1 </dev/null
slurmd -f "$SLURM_CONF" >/dev/null 2>&1 </dev/null
for _ in $(seq 1 60); do
  if scontrol ping 2>/dev/null | grep -q UP && sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
    echo "export SLURM_CONF='$SLURM_CONF' TEXTURE_SLURM_DIR='$dir'"
    exit 0
  fi
  sleep 1
done
echo "slurm/start.sh: the node did not come up; logs in $dir/log" >&2
tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
exit 1
