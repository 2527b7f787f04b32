#!/usr/bin/env bash
# Stops the one-node SLURM cluster of ci/slurm/setup.sh (slurmd, slurmctld, munged), by pid file.
set -uo pipefail
[ "$(id -u)" -eq 0 ] || { echo "ci/slurm/stop.sh: must run as root" >&2; exit 1; }
stop() {
  local name=$1 pidfile=$2
  [ -f "$pidfile" ] || return 0
  local pid
  pid="$(cat "$pidfile")"
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 20); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "$name ($pid) ignored SIGTERM, killing it" >&2
      kill -9 "$pid"
    fi
    echo "stopped $name ($pid)"
  fi
  rm -f "$pidfile"
}
if command -v scancel >/dev/null && scontrol ping >/dev/null 2>&1; then
  scancel --user="$(id -un)" 2>/dev/null || true
fi
stop slurmd /run/slurmd.pid
stop slurmctld /run/slurmctld.pid
stop munged /run/munge/munged.pid
