#!/bin/bash
# make test-cluster: a farm render on a private one-node Slurm cluster.
#
#   bash tests/cluster/run.sh [BUILD_DIR]          (as root; exit 77 = skipped)
#
# Starts munged, slurmctld and slurmd from a temporary directory, every one of
# them on 127.0.0.1 only (no other address is listened on or talked to),
# renders a small path-traced scene as a 16-part job array plus a dependent
# merge through examples/slurm/submit.sh, renders the same scene in one
# process and compares the two images byte for byte. Everything it started is
# stopped and the directory removed on exit, whatever happens.
#
# Knobs (environment): CLUSTER_SCENE (default
# tests/references/pathtracing/cornell_diffuse.json), CLUSTER_SPP (16),
# CLUSTER_PARTS (16), CLUSTER_TIMEOUT (seconds for the farm render, 300),
# CLUSTER_KEEP=1 (keep the temporary directory, for its logs).
#
# The slurm.conf written below is also a template for trying the examples on
# one machine by hand: the lines that keep Slurm on 127.0.0.1 are
#   SlurmctldHost=localhost(127.0.0.1)
#   NodeName=localhost NodeAddr=127.0.0.1 NodeHostname=localhost
#   CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
# Without the last line slurmctld and slurmd (22.05) listen on 0.0.0.0 even
# though every host in the file is 127.0.0.1.

set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD_DIR=${1:-build}
case $BUILD_DIR in /*) ;; *) BUILD_DIR=$ROOT/$BUILD_DIR ;; esac
SCENE=${CLUSTER_SCENE:-$ROOT/tests/references/pathtracing/cornell_diffuse.json}
SPP=${CLUSTER_SPP:-16}
PARTS=${CLUSTER_PARTS:-16}
RENDER_TIMEOUT=${CLUSTER_TIMEOUT:-300}
KEEP=${CLUSTER_KEEP:-}

T0=$SECONDS
TMP=
say() { echo "test-cluster: $*"; }
skip() { echo "test-cluster: SKIP: $*"; exit 77; }
# fail MESSAGE [LOGFILE...]: one clear line, then the last lines of the logs that explain it
fail() {
    echo "test-cluster: FAIL: $1" >&2
    shift
    local f
    for f in "$@"; do
        [[ -s $f ]] || continue
        echo "  --- last lines of ${f#"$TMP"/} ---" >&2
        tail -n 8 "$f" | sed 's/^/  /' >&2
    done
    exit 1
}

# Nothing from an enclosing Slurm job or the user's Slurm set-up may leak in.
while read -r v; do unset "$v"; done < <(compgen -e | grep -E '^(SLURM|SBATCH|SQUEUE|SINFO|SCONTROL|SCANCEL)_')

# ---------------------------------------------------------------- root, packages
if [[ $(id -u) != 0 ]]; then
    skip "needs root: slurmd must run as root (it starts every job as the job's user); run 'sudo make test-cluster'"
fi

need=(munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel)
missing() { local c; for c in "${need[@]}"; do command -v "$c" >/dev/null 2>&1 || echo "$c"; done; }
if [[ -n $(missing) ]]; then
    say "installing slurm-wlm and munge (missing: $(missing | tr '\n' ' '))"
    command -v apt-get >/dev/null 2>&1 || fail "Slurm or munge missing and no apt-get: install slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    timeout 300 apt-get update -qq >/dev/null || fail "apt-get update failed"
    timeout 600 apt-get install -y -qq slurm-wlm munge >/dev/null || fail "apt-get install -y slurm-wlm munge failed"
    [[ -z $(missing) ]] || fail "still missing after installing slurm-wlm and munge: $(missing | tr '\n' ' ')"
fi

# ---------------------------------------------------------------- temporary directory, clean-up
TMP=$(mktemp -d /tmp/raytracer-cluster.XXXXXX) || fail "mktemp failed"
# munged insists that every directory above its socket be searchable by all
# ("Socket is inaccessible: execute permissions for all required"): 0711, not 0700.
chmod 711 "$TMP"
mkdir -p "$TMP"/{bin,munge,state,spool,log,work,out} && chmod 755 "$TMP/munge"
export SLURM_CONF=$TMP/slurm.conf
MUNGE_SOCKET=$TMP/munge/munge.socket.2
munged_pid= ctld_pid= slurmd_pid=

alive() { [[ -n $1 ]] && kill -0 "$1" 2>/dev/null; }
# stop PID: SIGTERM, up to 10 s to go, then SIGKILL; reaps it (it is our child)
stop() {
    local pid=$1 i
    alive "$pid" || return 0
    kill -TERM "$pid" 2>/dev/null
    for ((i = 0; i < 100; i++)); do alive "$pid" || break; sleep 0.1; done
    alive "$pid" && kill -KILL "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
    return 0
}
cleanup() {
    local rc=$? pid
    trap - EXIT INT TERM
    if alive "$ctld_pid"; then
        timeout 10 scancel --quiet --full --user=root >/dev/null 2>&1 || true
    fi
    stop "$slurmd_pid"
    stop "$ctld_pid"
    # Job processes (slurmstepd, the batch scripts, raytracer) carry our
    # SLURM_CONF in their environment: stop whichever outlived slurmd.
    for pid in $(grep -lsz "^SLURM_CONF=$SLURM_CONF\$" /proc/[0-9]*/environ 2>/dev/null | cut -d/ -f3); do
        [[ $pid != "$$" && $pid != "$munged_pid" ]] && kill -KILL "$pid" 2>/dev/null
    done
    stop "$munged_pid"
    if [[ -n $KEEP ]]; then
        say "kept $TMP (CLUSTER_KEEP is set)"
    else
        rm -rf "$TMP"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# wait_for SECONDS WHAT COMMAND...: poll COMMAND every 0.2 s; fail after SECONDS
wait_for() {
    local limit=$1 what=$2 end=$((SECONDS + $1))
    shift 2
    until "$@" >/dev/null 2>&1; do
        ((SECONDS < end)) || return 1
        sleep 0.2
    done
}

# ---------------------------------------------------------------- the binary
# Others rebuild it now and then: wait for it, then work on a private copy, so
# every part and the one-process render run the very same binary.
wait_for 120 binary test -x "$BUILD_DIR/raytracer" ||
    fail "no executable $BUILD_DIR/raytracer after 120 s (run 'make build')"
for _ in 1 2 3 4 5; do cp "$BUILD_DIR/raytracer" "$TMP/bin/raytracer" 2>/dev/null && break; sleep 2; done
RT=$TMP/bin/raytracer
[[ -x $RT ]] || fail "could not copy $BUILD_DIR/raytracer"
help=$("$RT" --help 2>&1)
grep -q -- '--part' <<<"$help" ||
    fail "$BUILD_DIR/raytracer --help has no --part: this binary cannot render farm parts"
[[ -r $SCENE ]] || fail "scene not readable: $SCENE"

# ---------------------------------------------------------------- ports
# Two free TCP ports on 127.0.0.1. A port taken in between shows up as a daemon
# that cannot bind, reported below.
port_free() {
    if command -v ss >/dev/null 2>&1; then
        [[ -z $(ss -Htan "( sport = :$1 )" 2>/dev/null) ]]
    else
        ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
    fi
}
pick_port() {
    local p i
    for ((i = 0; i < 200; i++)); do
        p=$((20000 + RANDOM % 40000))
        [[ $p != "${1:-}" ]] && port_free "$p" && { echo "$p"; return 0; }
    done
    return 1
}
CTLD_PORT=$(pick_port) || fail "no free TCP port on 127.0.0.1"
SLURMD_PORT=$(pick_port "$CTLD_PORT") || fail "no free TCP port on 127.0.0.1"

# ---------------------------------------------------------------- munge
if command -v mungekey >/dev/null 2>&1; then
    mungekey --create --keyfile="$TMP/munge/munge.key" --bits=1024 >/dev/null 2>&1
else   # munge < 0.5.14: no mungekey; create-munge-key only writes /etc/munge
    dd if=/dev/urandom of="$TMP/munge/munge.key" bs=128 count=1 status=none
fi
[[ -s $TMP/munge/munge.key ]] || fail "could not create a munge key"
chmod 600 "$TMP/munge/munge.key"
munged --foreground --socket="$MUNGE_SOCKET" --key-file="$TMP/munge/munge.key" \
    --pid-file="$TMP/munge/munged.pid" --seed-file="$TMP/munge/munged.seed" \
    --log-file="$TMP/log/munged.log" --origin=127.0.0.1 >"$TMP/log/munged.stderr" 2>&1 &
munged_pid=$!
munge_ok() { alive "$munged_pid" && munge -S "$MUNGE_SOCKET" -n | unmunge -S "$MUNGE_SOCKET"; }
wait_for 15 munged munge_ok ||
    fail "munged did not come up on $MUNGE_SOCKET within 15 s" "$TMP/log/munged.stderr"

# ---------------------------------------------------------------- slurm.conf
CPUS=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { print int($2 / 1024) }' /proc/meminfo 2>/dev/null)
REAL_MEMORY=1024
[[ -n $mem_mb ]] && ((mem_mb / 2 < REAL_MEMORY)) && REAL_MEMORY=$((mem_mb / 2))
cat >"$SLURM_CONF" <<EOF
# Private one-node cluster of tests/cluster/run.sh: every address is 127.0.0.1.
ClusterName=rtlocal
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
# Bind to the configured addresses (127.0.0.1), not to 0.0.0.0, which is
# what slurmctld (NoCtldInAddrAny) and slurmd/clients (NoInAddrAny) do otherwise.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
TmpFS=$TMP
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/log/slurmctld.log
SlurmdLogFile=$TMP/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
# No accounting (no slurmdbd, no sacct); finished jobs are logged to a file instead.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$TMP/log/jobcomp.log
MailProg=/bin/true
# Start the next batch job as soon as one ends (default: up to 3 s later).
SchedulerParameters=batch_sched_delay=0
NodeName=localhost NodeAddr=127.0.0.1 NodeHostname=localhost CPUs=$CPUS RealMemory=$REAL_MEMORY State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF

# ---------------------------------------------------------------- slurmctld, slurmd
cd "$TMP/work" || fail "cd $TMP/work"
slurmctld -D >"$TMP/log/slurmctld.stderr" 2>&1 &
ctld_pid=$!
ctld_up() {
    alive "$ctld_pid" || return 0     # stop waiting: reported below
    scontrol ping | grep -q 'is UP'
}
wait_for 30 slurmctld ctld_up ||
    fail "slurmctld not answering on 127.0.0.1:$CTLD_PORT within 30 s" "$TMP/log/slurmctld.log"
alive "$ctld_pid" || fail "slurmctld exited" "$TMP/log/slurmctld.stderr"

slurmd -D -N localhost >"$TMP/log/slurmd.stderr" 2>&1 &
slurmd_pid=$!
node_state() { sinfo -h -n localhost -o %t 2>/dev/null; }
node_idle() {
    alive "$slurmd_pid" || return 0     # stop waiting: reported below
    [[ $(node_state) == idle ]]
}
wait_for 60 slurmd node_idle ||
    fail "node not idle within 60 s (state: $(node_state); $(sinfo -h -R -o '%E' 2>/dev/null))" "$TMP/log/slurmd.log" "$TMP/log/slurmctld.log"
alive "$slurmd_pid" || fail "slurmd exited" "$TMP/log/slurmd.stderr" "$TMP/log/slurmd.log"
say "slurmctld on 127.0.0.1:$CTLD_PORT, slurmd on 127.0.0.1:$SLURMD_PORT, munged on $MUNGE_SOCKET; node idle with $CPUS CPUs ($((SECONDS - T0)) s)"

# Everything our daemons listen on must be 127.0.0.1 (munged: a Unix socket only).
if command -v ss >/dev/null 2>&1; then
    listening=$(ss -Htulnp 2>/dev/null | grep -E "pid=($ctld_pid|$slurmd_pid|$munged_pid)," || true)
    [[ -n $listening ]] || fail "ss shows no listening socket of slurmctld/slurmd"
    while read -r line; do say "  listening: $(awk '{ print $1, $5 }' <<<"$line") $(grep -o '(("[^"]*"' <<<"$line" | tr -d '("')"; done <<<"$listening"
    bad=$(awk '$5 !~ /^127\.0\.0\.1:/' <<<"$listening")
    [[ -z $bad ]] || fail "a daemon listens beyond 127.0.0.1: $(tr -s ' ' <<<"$bad" | head -n 1)"
else
    say "ss not found: listening addresses not checked"
fi

# ---------------------------------------------------------------- the farm render
say "rendering $(basename "$SCENE") at $SPP spp as $PARTS parts + merge via examples/slurm/submit.sh"
t_farm=$SECONDS
ids=$(OUT=$TMP/out RAYTRACER=$RT CPUS=1 FINAL=$TMP/out/final.png \
    timeout 60 bash "$ROOT/examples/slurm/submit.sh" "$SCENE" "$SPP" "$PARTS" 2>"$TMP/log/submit.stderr") ||
    fail "examples/slurm/submit.sh failed" "$TMP/log/submit.stderr" "$TMP/log/slurmctld.log"
ARRAY_JOB_ID=$(sed -n 's/^ARRAY_JOB_ID=\([0-9]*\)$/\1/p' <<<"$ids")
MERGE_JOB_ID=$(sed -n 's/^MERGE_JOB_ID=\([0-9]*\)$/\1/p' <<<"$ids")
[[ -n $ARRAY_JOB_ID && -n $MERGE_JOB_ID ]] || fail "submit.sh printed no job ids: $ids"
say "array job $ARRAY_JOB_ID, merge job $MERGE_JOB_ID"

# Poll squeue until neither job is queued, running or completing (there is no
# sacct without accounting; the outcome is read from the jobcomp log below).
end=$((SECONDS + RENDER_TIMEOUT)) last=
while :; do
    alive "$ctld_pid" || fail "slurmctld died during the render" "$TMP/log/slurmctld.log"
    alive "$slurmd_pid" || fail "slurmd died during the render" "$TMP/log/slurmd.log"
    queue=$(timeout 10 squeue -h -j "$ARRAY_JOB_ID,$MERGE_JOB_ID" -t PD,CF,R,CG,S -o '%i %T' 2>&1) ||
        fail "squeue failed: $queue"
    [[ -z $queue ]] && break
    done_parts=$(find "$TMP/out" -maxdepth 1 -name 'part-*.exr' | wc -l)
    now="$done_parts/$PARTS parts written, $(grep -c ' RUNNING$' <<<"$queue") jobs running"
    [[ $now != "$last" ]] && say "  $now ($((SECONDS - t_farm)) s)" && last=$now
    if ((SECONDS >= end)); then
        fail "farm render not finished after $RENDER_TIMEOUT s: $(tr '\n' ' ' <<<"$queue")" "$TMP/log/slurmctld.log"
    fi
    sleep 1
done
farm_s=$((SECONDS - t_farm))

# Every array task and the merge must have COMPLETED with exit code 0:0.
# slurmctld appends a jobcomp line as a job ends; give the last one a moment.
jobs_logged() { [[ $(grep -c "ArrayJobId=$ARRAY_JOB_ID \|JobId=$MERGE_JOB_ID " "$TMP/log/jobcomp.log" 2>/dev/null) -ge $((PARTS + 1)) ]]; }
wait_for 10 jobcomp jobs_logged || true
for ((k = 1; k <= PARTS; k++)); do
    rec=$(grep -E "ArrayJobId=$ARRAY_JOB_ID ArrayTaskId=$k " "$TMP/log/jobcomp.log" 2>/dev/null | tail -n 1)
    state=$(grep -o 'JobState=[A-Z_]*' <<<"$rec"); code=$(grep -o ' ExitCode=[0-9:]*' <<<"$rec")
    [[ $state == JobState=COMPLETED && $code == " ExitCode=0:0" ]] ||
        fail "part $k/$PARTS (array job ${ARRAY_JOB_ID}_$k): ${state:-no completion record}${code}" "$TMP/out/logs/part-$k.out"
    [[ -s $TMP/out/part-$k.exr ]] || fail "part $k/$PARTS completed but $TMP/out/part-$k.exr is missing" "$TMP/out/logs/part-$k.out"
done
rec=$(grep -E "^JobId=$MERGE_JOB_ID " "$TMP/log/jobcomp.log" 2>/dev/null | tail -n 1)
state=$(grep -o 'JobState=[A-Z_]*' <<<"$rec"); code=$(grep -o ' ExitCode=[0-9:]*' <<<"$rec")
[[ $state == JobState=COMPLETED && $code == " ExitCode=0:0" ]] ||
    fail "merge job $MERGE_JOB_ID: ${state:-no completion record}${code}" "$TMP/out/logs/merge.out"
[[ -s $TMP/out/final.png ]] || fail "merge completed but wrote no $TMP/out/final.png" "$TMP/out/logs/merge.out"
say "farm render done in $farm_s s: $PARTS parts and the merge COMPLETED with exit code 0"

# ---------------------------------------------------------------- one process, byte comparison
t_one=$SECONDS
timeout 300 "$RT" "$SCENE" "$SPP" "$TMP/single.png" --quiet >"$TMP/log/single.log" 2>&1 ||
    fail "one-process render failed" "$TMP/log/single.log"
one_s=$((SECONDS - t_one))
if cmp -s "$TMP/out/final.png" "$TMP/single.png"; then
    say "PASS: merged $PARTS-part farm render is byte-identical to the one-process render ($(stat -c %s "$TMP/single.png") bytes; farm $farm_s s, one process $one_s s, total $((SECONDS - T0)) s)"
    exit 0
fi
fail "merged farm render differs from the one-process render: $(cmp "$TMP/out/final.png" "$TMP/single.png" 2>&1 | head -n 1)"
