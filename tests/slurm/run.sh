#!/usr/bin/env bash
# A real single-node Slurm cluster runs the job script of docs/batch.md
# (docs/slurm/extract.sbatch) over a folder of clips in 4 shards; one task
# is cancelled part way with scancel and submitted again with --resume; the
# parts are merged with `gwo-keys merge --inputs`, and the merged records
# must equal one single-machine run, timings aside.
#
# Needs root (munged and slurmd run as root here), munge, slurmctld, slurmd,
# the Slurm clients and jq: .ci/install installs them. Without them the test
# says so and passes, except with CI=true, where it fails. Every daemon it
# starts is its own (own munge socket, own ports, state in a temporary
# folder) and is stopped by pid on exit, whatever happens.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)

missing=()
for tool in munged slurmctld slurmd sbatch squeue scancel sinfo jq; do
    command -v "$tool" >/dev/null || missing+=("$tool")
done
if [ "$(id -u)" != 0 ]; then
    missing+=("root")
fi
if [ ${#missing[@]} -gt 0 ]; then
    if [ "${CI:-}" = true ]; then
        echo "slurm test: FAILED: missing ${missing[*]} (run .ci/install as root)" >&2
        exit 1
    fi
    echo "slurm test: SKIPPED: missing ${missing[*]}" >&2
    exit 0
fi

cargo build --release --locked --quiet
export PATH="$repo/target/release:$PATH"
started=$(date +%s)

tmp=$(mktemp -d /tmp/gwo-keys-slurm.XXXXXX)
pids=()
cleanup() {
    local status=$?
    # Jobs first (every job of this cluster is ours), while slurmctld can
    # still end their processes; then the daemons.
    if [ -n "${SLURM_CONF:-}" ] && [ -n "$(squeue -h 2>/dev/null)" ]; then
        scancel --user=root 2>/dev/null || true
        for _ in $(seq 100); do
            [ -z "$(squeue -h 2>/dev/null)" ] && break
            sleep 0.1
        done
    fi
    for pid in "${pids[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -KILL "$pid" 2>/dev/null || true
    done
    if [ $status != 0 ]; then
        echo "slurm test: FAILED (exit $status); logs:" >&2
        tail -n 20 "$tmp"/*.log "$tmp"/*.out "$tmp"/work/*.log 2>/dev/null >&2 || true
    fi
    rm -rf "$tmp"
    exit $status
}
trap cleanup EXIT
trap 'exit 130' INT TERM

fail() {
    echo "slurm test: $*" >&2
    exit 1
}

# wait_for SECONDS DESCRIPTION COMMAND...: until COMMAND succeeds.
wait_for() {
    local limit=$1 what=$2
    shift 2
    local until=$(($(date +%s) + limit))
    until "$@"; do
        [ "$(date +%s)" -lt $until ] || fail "timed out after ${limit}s waiting for $what"
        sleep 0.2
    done
}

# munge with its own key and socket, so that a munged already running is left alone.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge.key"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" \
    --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munged.seed" \
    --foreground >"$tmp/munged.out" 2>&1 &
pids+=($!)
wait_for 10 "munged" test -S "$tmp/munge.sock"

node=$(hostname -s)
in_use() { (echo >"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=$((20000 + RANDOM % 20000))
while in_use $port || in_use $((port + 1)); do
    port=$((20000 + RANDOM % 20000))
done
mkdir -p "$tmp/state" "$tmp/spool" "$tmp/work"
# The node as slurmd sees it: real CPUs, sockets, cores and memory.
hardware=$(slurmd -C | head -n 1 | sed "s/^NodeName=[^ ]*//")
cat >"$tmp/slurm.conf" <<EOF
ClusterName=gwokeys
SlurmctldHost=$node
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.sock
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
KillWait=30
NodeName=$node NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i >"$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$node" >"$tmp/slurmd.out" 2>&1 &
pids+=($!)
node_idle() { [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ]; }
wait_for 60 "the node to be idle" node_idle

# Clips: 24 of about 0.8 s each with default settings (6,000 frames of the
# wave fixture), and one that fails.
clips="$tmp/clips"
mkdir -p "$clips/b"
awk '/^MOTION/ { motion = 1; next }
     !motion { print > head; next }
     /^Frames:|^Frame Time:/ { next }
     { rows[n++] = $0 }
     END {
         print "MOTION" > head
         print "Frames: 6000" > head
         print "Frame Time: 0.03333333333333333" > head
         for (k = 0; k < 6000; k++) print rows[k % n] > head
     }' head="$clips/long.bvh.tmp" fixtures/wave.bvh
for k in $(seq -w 1 24); do
    cp "$clips/long.bvh.tmp" "$clips/$([ "$k" -le 12 ] && echo a || echo b)$k.bvh"
done
rm "$clips/long.bvh.tmp"
cp fixtures/bad/short_row.bvh "$clips/b/short_row.bvh"

# The single-machine run to compare with.
set +e
gwo-keys extract "$clips" -r -q -o "$tmp/single.jsonl"
code=$?
set -e
[ $code = 3 ] || fail "single run exited $code, expected 3 (one clip fails)"

cd "$tmp/work"
submit() {
    sbatch --parsable "$@" --cpus-per-task=1 \
        --export="ALL,CLIPS=$clips,PARTS=$tmp/work/keys,SHARDS=4" \
        "$repo/docs/slurm/extract.sbatch"
}
job=$(submit --array=1-4)
job=${job%%;*}
# Task 2 is cancelled once it has written a record, before it finishes.
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
has_a_record() { [ "$(lines keys.part2.jsonl.partial)" -ge 1 ] || [ -f keys.part2.jsonl ]; }
wait_for 120 "task 2 to write a record" has_a_record
[ -f keys.part2.jsonl ] && fail "task 2 finished before it could be cancelled"
scancel "${job}_2"
queue_empty() { [ -z "$(squeue -h -j "$job" 2>/dev/null)" ]; }
wait_for 120 "the array to end" queue_empty
[ -f keys.part2.jsonl ] && fail "task 2 completed although it was cancelled"
kept=$(lines keys.part2.jsonl.partial)
[ "$kept" -ge 1 ] && [ "$kept" -lt 6 ] || fail "task 2 kept $kept records, expected 1 to 5"
cp keys.part2.jsonl.partial cancelled.jsonl
echo "slurm test: task 2 cancelled with $kept of its 6 records written; its log says:"
sed 's/^/    /' "gwo-keys-${job}_2.log"
gwo-keys merge keys.part*.jsonl -q -o "$tmp/incomplete.jsonl" --inputs "$clips" -r 2>merge.err &&
    fail "merge accepted a set of parts without task 2"
grep -q "clips have no record" merge.err || fail "merge did not name the missing clips: $(cat merge.err)"

job=$(submit --array=2)
job=${job%%;*}
wait_for 120 "task 2 again" queue_empty
[ -f keys.part2.jsonl ] || fail "task 2 submitted again did not complete: $(cat ./*.log)"
# The records of the cancelled run were kept as they were, timings and all.
head -n "$kept" keys.part2.jsonl | cmp -s - cancelled.jsonl ||
    fail "task 2 submitted again did not keep the records of its first run"

# Merged exactly as docs/batch.md says.
set +e
gwo-keys merge keys.part*.jsonl -o keys.jsonl --inputs "$clips" -r
code=$?
set -e
[ $code = 3 ] || fail "merge exited $code, expected 3 (one failure record)"
if ! diff <(jq -c 'del(.elapsed_ms)' keys.jsonl) <(jq -c 'del(.elapsed_ms)' "$tmp/single.jsonl") >/dev/null; then
    fail "merged records differ from the single-machine run"
fi
echo "slurm test: ok, $(wc -l <keys.jsonl) records merged from 4 shards equal one run ($(($(date +%s) - started)) s after the build)"
