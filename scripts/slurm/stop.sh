#!/usr/bin/env bash
# Stops the one-node Slurm that scripts/slurm/start.sh started in $TEXTURE_SLURM_DIR (or $1).
set -uo pipefail
dir="${1:-${TEXTURE_SLURM_DIR:-}}"
[ -n "$dir" ] && [ -f "$dir/slurm.conf" ] || { echo "slurm/stop.sh: give the folder start.sh printed" >&2; exit 1; }
for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
  [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null
done
exit 0
