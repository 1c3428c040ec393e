#!/usr/bin/env bash
# `gpu-align study slurm` against a real Slurm on this one machine: installs
# slurm-wlm and munge if missing, starts munged, slurmctld and slurmd with a
# minimal config of its own (one node, this host), submits a tiny study (2 conditions ×
# 2 seeds, one array task per seed), requeues one array task mid-run, waits
# (bounded), and checks the collected results against `study run` of the
# same file, bit for bit on the CPU path. Stops the daemons it started.
# Needs root. Usage: tests/slurm.sh [path/to/gpu-align]
set -euo pipefail
cd "$(dirname "$0")/.."
G=$(realpath "${1:-target/release/gpu-align}")
W=$(mktemp -d /tmp/gpu-align-slurm.XXXXXX)
chmod 755 "$W"
say() { echo "slurm test: $*" >&2; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    say "installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurm-wlm munge >/dev/null
fi

started=()
cleanup() {
    for pid in "${started[@]}"; do kill "$pid" 2>/dev/null || true; done
    sleep 1
    for pid in "${started[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT

# munge: a key if there is none, and a daemon of our own on its own socket.
if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
if ! munge -n >/dev/null 2>&1; then
    runuser -u munge -- munged --force
    sleep 1
    started+=("$(cat /run/munge/munged.pid)")
fi
munge -n | unmunge >/dev/null

# Slurm: one node with this machine's CPUs, as root, no cgroups, from a
# config of its own (SLURM_CONF) on ports of its own, so a Slurm already
# set up on this machine is left alone.
S="$W/slurm-state"
mkdir -p "$S/ctld" "$S/d"
cpus=$(nproc)
host=$(hostname -s)
export SLURM_CONF="$W/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=gpu-align-test
SlurmctldHost=$host
SlurmctldPort=6917
SlurmdPort=6918
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$S/ctld
SlurmdSpoolDir=$S/d
SlurmctldPidFile=$S/slurmctld.pid
SlurmdPidFile=$S/slurmd.pid
SlurmctldLogFile=$S/slurmctld.log
SlurmdLogFile=$S/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobRequeue=1
KillWait=5
MpiDefault=none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=YES
EOF
slurmctld -i
slurmd
sleep 2
started+=("$(cat "$S/slurmd.pid")" "$(cat "$S/slurmctld.pid")")
for _ in $(seq 30); do
    sinfo -h -o %T 2>/dev/null | grep -qE "idle|mix|alloc" && break
    sleep 1
done
sinfo

# The tiny study. The second condition's trials are ten times longer, so
# that its tasks take a second or so to evolve rather than a few milliseconds.
cat > "$W/tiny.toml" <<'EOF'
name = "tiny"
seeds = [1, 2]
generations = 40
post_trials = 20

[base.arena]
steps = 200

[base.ga]
population = 16

[base.fitness]
trials = 4

[[conditions]]
label = "slotted"

[[conditions]]
label = "ideal"
overrides = { "channel.medium" = "ideal", "arena.steps" = 2000 }

[analyses]
polarisation = { robots = [3, 4], trials = 3, seed = 7 }
communication = { robots = 2, seed = 7 }
EOF

say "study run (local reference)"
"$G" study run "$W/tiny.toml" --out "$W/local" --backend cpu > /dev/null

say "study slurm"
# A study directory with a space in its path: sbatch must read the quoted
# #SBATCH --output line, and the shell the quoted exec line.
#
# Requeue array task 3 (ideal, seed 2) mid-evolution. Every process of
# the study stops itself (SIGSTOP) just before its 16th write
# (GPU_ALIGN_STOP_AT_WRITE, src/files.rs; sbatch passes the environment
# on), a few generations in whatever the machine's speed. The loop below
# continues every stopped process but the first of task 3, which it
# requeues while stopped, so the requeue cannot race the end of the run.
# The stopped process saves nothing more: the requeued task must resume
# from its last checkpoint.
C="$W/my cluster"
ids=$(GPU_ALIGN_STOP_AT_WRITE=16 "$G" study slurm "$W/tiny.toml" --out "$C" --seeds-per-task 1 --cpus 1 --time 00:10:00)
array=${ids%% *}
collector=${ids##* }
say "array $array, collection $collector"

csv="$C/ideal/seeds-2-2/fitness.csv"
requeued=""
# A hang guard, not a speed test.
deadline=$((SECONDS + 900))
while squeue -h -j "$array,$collector" 2>/dev/null | grep -q .; do
    [ $SECONDS -lt $deadline ] || { say "hang guard: the jobs ran past 900 s"; squeue; cat "$C"/slurm/*.out || true; exit 1; }
    for pid in $(pgrep -f -- "$G study" || true); do
        [ "$(ps -o state= -p "$pid" 2>/dev/null)" = T ] || continue
        if [ -z "$requeued" ] && tr '\0' ' ' < "/proc/$pid/cmdline" | grep -q -- "--out $C --index 3 "; then
            before=$(($(wc -l < "$csv") - 1))
            scontrol requeue "${array}_3"
            requeued=$pid
            say "requeued task 3, stopped after $before generations"
        elif [ "$pid" != "$requeued" ]; then
            kill -CONT "$pid" 2>/dev/null || true
        fi
    done
    sleep 0.2
done
[ -n "$requeued" ] || { say "task 3 never stopped at its write"; exit 1; }
sacct_state=$(scontrol show job "$collector" 2>/dev/null | grep -o "JobState=[A-Z]*" || true)
say "collection job: ${sacct_state:-gone}"

# Task 3 resumed: its log says it went on from a generation after the first.
log="$C/slurm/${array}_3.out"
grep -q "from generation [1-9]" "$log" || { say "task 3 did not resume"; cat "$log"; exit 1; }
grep "from generation" "$log" >&2

# The collected results equal the local study's, bit for bit.
for f in results.csv results.md; do
    cmp "$W/local/$f" "$C/$f" || { say "$f differs"; diff "$W/local/$f" "$C/$f" || true; exit 1; }
done
cat "$C/results.md"
rm -rf "$W"
say "passed"
