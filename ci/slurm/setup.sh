#!/usr/bin/env bash
# A one-node SLURM cluster on this machine (Debian's slurmctld, slurmd, slurm-client, munge),
# for tests/test_slurm.py: bash ci/slurm/setup.sh   (as root; idempotent; ci/slurm/stop.sh ends it)
# No systemd, no cgroups, no accounting database: the daemons are started by hand and job
# status comes from squeue (see profiles/slurm/config.yaml).
# Exits non-zero, with the reason, when the cluster could not be brought up.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
conf=/etc/slurm/slurm.conf
marker="written by ci/slurm/setup.sh"

fail() {
  echo "ci/slurm/setup.sh: $*" >&2
  exit 1
}
log_tail() {
  for f in /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log /var/log/munge/munged.log; do
    [ -f "$f" ] && { echo "--- tail of $f" >&2; tail -n 15 "$f" >&2; }
  done
  return 0
}

[ "$(id -u)" -eq 0 ] || fail "must run as root (it installs packages and starts daemons)"

# 1. packages
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
  || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
  echo "installing slurmctld slurmd slurm-client munge (log: /tmp/ci-slurm-apt.log)"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get install -y -q slurmctld slurmd slurm-client munge \
    || { apt-get update -q && apt-get install -y -q slurmctld slurmd slurm-client munge; }; } \
    >/tmp/ci-slurm-apt.log 2>&1 || fail "apt-get install failed, see /tmp/ci-slurm-apt.log"
fi
id slurm >/dev/null 2>&1 || fail "no 'slurm' user after installing the packages"
id munge >/dev/null 2>&1 || fail "no 'munge' user after installing the packages"

# 2. munge: a key, /run/munge owned by munge, the daemon
install -d -o munge -g munge -m 0700 /etc/munge /var/lib/munge /var/log/munge
install -d -o munge -g munge -m 0755 /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile=/etc/munge/munge.key
  else
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
  fi
fi
chown munge:munge /etc/munge/munge.key
chmod 0400 /etc/munge/munge.key
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged || { log_tail; fail "munged did not start"; }
  for _ in $(seq 20); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.5; done
  munge -n | unmunge >/dev/null 2>&1 || { log_tail; fail "munge does not answer (munge -n | unmunge)"; }
fi

# 3. slurm.conf for one node named after this host, sized from the machine
host="$(hostname -s)"
hardware="$(slurmd -C 2>/dev/null | head -n 1 || true)"
cpus="$(nproc)"
mem_total="$(free -m | awk '/^Mem:/ {print $2}')"
topology=""
if [ -n "$hardware" ]; then
  value() { tr ' ' '\n' <<<"$hardware" | sed -n "s/^$1=//p"; }
  cpus="$(value CPUs)"
  mem_total="$(value RealMemory)"
  topology="Boards=$(value Boards) SocketsPerBoard=$(value SocketsPerBoard)"
  topology+=" CoresPerSocket=$(value CoresPerSocket) ThreadsPerCore=$(value ThreadsPerCore)"
fi
# leave a margin for the daemons, the submitting snakemake and the rest of the machine
margin=$((mem_total / 10 > 512 ? mem_total / 10 : 512))
mem=$((mem_total - margin))
[ "$mem" -ge 1000 ] || fail "only ${mem_total} MB of memory: too little for the workflow's jobs"
defmem=$((mem / cpus < 2000 ? mem / cpus : 2000))
mkdir -p /etc/slurm
new_conf="$(mktemp)"
sed -e "s/@HOST@/$host/g" -e "s/@CPUS@/$cpus/" -e "s/@MEM@/$mem/" -e "s/@DEFMEM@/$defmem/" \
  -e "s/@TOPOLOGY@/$topology/" "$here/slurm.conf.in" >"$new_conf"
sed -i "1i # $marker" "$new_conf"
if [ -f "$conf" ] && ! grep -q "$marker" "$conf"; then
  cp "$conf" "$conf.before-ci"
  echo "kept the previous $conf as $conf.before-ci"
fi
changed=1
if [ -f "$conf" ] && cmp -s "$new_conf" "$conf"; then changed=0; fi
install -m 0644 "$new_conf" "$conf"
rm -f "$new_conf"

# 4. state directories and daemons
install -d -o slurm -g slurm -m 0755 /var/spool/slurmctld /var/log/slurm
install -d -m 0755 /var/spool/slurmd
running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
if [ "$changed" -eq 1 ]; then
  # a new configuration: restart whatever runs with the old one
  for pidfile in /run/slurmd.pid /run/slurmctld.pid; do
    if running "$pidfile"; then
      kill "$(cat "$pidfile")"
      for _ in $(seq 20); do running "$pidfile" || break; sleep 0.5; done
    fi
  done
fi
running /run/slurmctld.pid || slurmctld || { log_tail; fail "slurmctld did not start"; }
for _ in $(seq 30); do scontrol ping >/dev/null 2>&1 && break; sleep 1; done
scontrol ping >/dev/null 2>&1 || { log_tail; fail "slurmctld does not answer (scontrol ping)"; }
running /run/slurmd.pid || slurmd || { log_tail; fail "slurmd did not start"; }

# 5. wait for the node to be idle
state=""
for i in $(seq 60); do
  state="$(sinfo -h -n "$host" -o %T 2>/dev/null | head -n 1)"
  case "$state" in
    idle | mixed | allocated) break ;;
    down* | drain* | drained*)
      [ "$i" -gt 5 ] && scontrol update NodeName="$host" State=RESUME >/dev/null 2>&1 || true ;;
  esac
  sleep 1
done
case "$state" in
  idle | mixed | allocated) ;;
  *)
    sinfo -N -l >&2 || true
    scontrol show node "$host" >&2 || true
    log_tail
    fail "node $host is '${state:-unknown}' after 60 s, not idle"
    ;;
esac
echo "SLURM is up: node $host, $cpus CPUs, ${mem} MB (DefMemPerCPU=$defmem), partition 'debug'"
sinfo
