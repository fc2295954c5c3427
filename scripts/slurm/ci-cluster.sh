#!/usr/bin/env bash
# CI test of scripts/slurm/sweep.sbatch against a real Slurm: installs Debian's slurm-wlm and
# munge (as root, or with sudo), starts a single-node cluster on this machine (controller and
# node daemon here, state in a scratch folder), runs the 4-run lumped study
# cases/studies/ci-slurm.toml locally and as a 2-task array with `sbatch --wait`, merges the
# shards and checks that the merged table equals the local one, byte for byte.
# Needs target/release/softjet (cargo build --release, as .ci/run and the quick start). Cost:
# the apt install (seconds when cached, about 30 s with downloads) plus about 10 s (daemons,
# 8 lumped 4 s runs).
# The daemons are stopped by the pids in their pid files, whatever happens.
set -euo pipefail
cd "$(dirname "$0")/../.."
softjet=$PWD/target/release/softjet
study=cases/studies/ci-slurm.toml
out=$PWD/target/ci-slurm
[ -x "$softjet" ] || { echo "error: build first (cargo build --release)" >&2; exit 1; }

sudo_cmd=""
[ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
  echo "installing slurm-wlm and munge (Debian packages)" >&2
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq slurm-wlm munge >&2
fi

scratch=$(mktemp -d)
cleanup() {
  for pid_file in "$scratch/d.pid" "$scratch/ctld.pid" "$scratch/munged.pid"; do
    if [ -s "$pid_file" ]; then $sudo_cmd kill "$(cat "$pid_file")" 2>/dev/null || true; fi
  done
  sleep 1
  $sudo_cmd rm -rf "$scratch"
}
trap cleanup EXIT

# munge: the key exists after install on Debian; owner and mode, then its own daemon.
$sudo_cmd chown munge:munge /etc/munge/munge.key
$sudo_cmd chmod 400 /etc/munge/munge.key
$sudo_cmd mkdir -p /run/munge
$sudo_cmd chown munge:munge /run/munge
chmod 755 "$scratch"
$sudo_cmd touch "$scratch/munged.pid"
$sudo_cmd chown munge:munge "$scratch/munged.pid"
$sudo_cmd su -s /bin/sh munge -c "/usr/sbin/munged --pid-file=$scratch/munged.pid"

host=$(hostname)
$sudo_cmd mkdir -p /etc/slurm "$scratch/state" "$scratch/spool"
$sudo_cmd tee /etc/slurm/slurm.conf >/dev/null <<CONF
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$scratch/state
SlurmdSpoolDir=$scratch/spool
SlurmctldLogFile=$scratch/ctld.log
SlurmdLogFile=$scratch/d.log
SlurmctldPidFile=$scratch/ctld.pid
SlurmdPidFile=$scratch/d.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
NodeName=$host CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
$sudo_cmd slurmctld
$sudo_cmd slurmd
for _ in $(seq 30); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo

rm -rf "$out"
mkdir -p "$out"
"$softjet" sweep "$study" -o "$out/local" --jobs 2 >/dev/null
SOFTJET=$softjet sbatch --wait --array=1-2 --chdir="$out" --output="$out/task-%a.log" \
  scripts/slurm/sweep.sbatch "$PWD/$study" -o "$out/sharded"
cat "$out"/task-*.log >&2
"$softjet" sweep merge "$study" -o "$out/sharded" >/dev/null
cmp "$out/local/study.csv" "$out/sharded/study.csv"
cmp "$out/local/study.json" "$out/sharded/study.json"
echo "slurm: the 2-task array's merged table equals the local run's ($(($(wc -l < "$out/local/study.csv") - 1)) runs)"
