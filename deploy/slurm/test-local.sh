#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, the array of deploy/slurm/sweep.sbatch for a
# 10 000-point sweep in 4 shards plus its dependent merge, and a byte-for-byte comparison of the
# merged file with the unsharded sweep.
#
#   sudo deploy/slurm/test-local.sh          # from anywhere; exit 0 only if the bytes match
#
# Installs what is missing from Debian's packages (slurm-wlm, munge, time), builds the release
# binary, generates a munge key, writes a slurm.conf for this host (all its CPUs, loopback
# addresses, free ports, every path under a temporary directory), starts munged, slurmctld and
# slurmd directly (no systemd), submits the two jobs with the README's commands, waits, compares,
# and stops the daemons it started, on failure too (trap). Needs root (the daemons and the jobs
# run as root). Nothing outside the temporary directory is changed but the installed packages.
# Prints the sweep's throughput (points per second per core) unsharded and through Slurm, and
# each task's max RSS.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
shards=4
# Fig. 5-7 style: t_sp = 0, pulse 10 -> 210 ms, 100 masses x 100 openings = 10 000 points.
sweep_flags=(--problem "$repo/problems/figs5-7.toml" --mass 17kg..57kg:100 --opening 0.12mm..0.52mm:100)
points=10000
timeout_s=${TIMEOUT_S:-1200}

say() { printf '[test-local %s] %s\n' "$(date +%H:%M:%S)" "$*"; }
die() { say "FAIL: $*"; exit 1; }

[[ $(id -u) == 0 ]] || die "needs root (installs packages, runs slurmctld/slurmd/munged)"

# 1. Packages.
missing=()
for cmd in munged mungekey slurmctld slurmd sbatch /usr/bin/time; do
    command -v "$cmd" >/dev/null || missing+=("$cmd")
done
if ((${#missing[@]})); then
    say "installing slurm-wlm munge time (missing: ${missing[*]})"
    export DEBIAN_FRONTEND=noninteractive
    # The packages' scripts would start system daemons (munge, slurmctld, slurmd) where an init
    # system lets them; this test starts its own, so deny that for the install if nothing does.
    policy=""
    if [[ ! -e /usr/sbin/policy-rc.d ]]; then
        policy=/usr/sbin/policy-rc.d
        printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod +x "$policy"
    fi
    install() { apt-get install -y --no-install-recommends slurm-wlm munge time 2>&1 >/dev/null | grep -v '^debconf: delaying' >&2 || true; command -v slurmctld >/dev/null && command -v munged >/dev/null && [[ -x /usr/bin/time ]]; }
    (
        trap '[[ -z $policy ]] || rm -f "$policy"' EXIT
        install || { apt-get update >/dev/null && install; }
    )
fi
say "$(slurmctld -V), $(munged -V | awk '{print $1}')"

# 2. The binary.
say "building advisor (release)"
(cd "$repo" && cargo build --release --locked --quiet)
advisor="${CARGO_TARGET_DIR:-$repo/target}/release/advisor"

work=$(mktemp -d /tmp/advisor-slurm.XXXXXX)
pids=()
jobs_submitted=()
ok=0
cleanup() {
    set +e
    if ((${#jobs_submitted[@]})); then
        scancel "${jobs_submitted[@]}" 2>/dev/null
    fi
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null && wait "${pids[i]}" 2>/dev/null
    done
    if ((ok)); then
        rm -rf "$work"
        say "daemons stopped (pids ${pids[*]}), $work removed"
    else
        say "daemons stopped (pids ${pids[*]}); logs kept in $work:"
        tail -n 8 "$work"/log/*.log "$work"/run/*.log 2>/dev/null
    fi
}
trap cleanup EXIT
mkdir -p "$work"/{log,state,spool,munge,run}
chmod 0711 "$work/munge" # munged wants its socket's directory searchable by all

# 3. The unsharded sweep: the reference bytes and the one-machine throughput.
say "unsharded sweep, $points points, on $(nproc) threads"
/usr/bin/time -v "$advisor" sweep "${sweep_flags[@]}" --out "$work/unsharded.csv" 2>"$work/unsharded.time"
wall() { awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, t, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + t[i]; print s }' "$1"; }
rss() { awk -F': ' '/Maximum resident set size/ { print $2 }' "$1"; }
t1=$(wall "$work/unsharded.time")
say "unsharded: $(wc -l <"$work/unsharded.csv") lines in ${t1} s, $(awk -v p=$points -v t="$t1" -v c="$(nproc)" 'BEGIN { printf "%.0f", p / t / c }') points/s/core, max RSS $(rss "$work/unsharded.time") kB"

# 4. munge: a fresh key, our own socket.
mungekey --create --keyfile="$work/munge/munge.key" 2>/dev/null ||
    dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 0400 "$work/munge/munge.key"
socket="$work/munge/munge.socket"
munged --foreground --force --key-file="$work/munge/munge.key" --socket="$socket" \
    --pid-file="$work/munge/munged.pid" --seed-file="$work/munge/munged.seed" \
    --log-file="$work/log/munged.log" >"$work/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $socket ]] && break; sleep 0.1; done
[[ -S $socket ]] || die "munged did not create its socket"
say "munged running (pid ${pids[-1]})"

# 5. slurm.conf for this host: loopback, two free ports, paths under $work.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=16817
while ! port_free "$ctld_port" || ! port_free $((ctld_port + 1)); do ctld_port=$((ctld_port + 2)); done
host=$(hostname -s)
cpus=$(nproc)
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=advisor-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$((ctld_port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

# 6. The daemons, in the foreground of background jobs so that we hold their pids.
slurmctld -D -c -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$host" -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 120); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    sleep 0.5
done
[[ $state == idle ]] || die "node $host not idle after 60 s (state '$state')"
say "slurmctld (pid ${pids[-2]}) and slurmd (pid ${pids[-1]}) up on ports $ctld_port/$((ctld_port + 1)): $(sinfo -h -o '%P %D node(s) %c CPUs %T')"

# 7. The README's commands, from a submit directory of their own.
cd "$work/run"
export ADVISOR="$advisor"
say "\$ jid=\$(sbatch --parsable --array=0-$((shards - 1)) deploy/slurm/sweep.sbatch ${sweep_flags[*]})"
jid=$(sbatch --parsable --array=0-$((shards - 1)) "$repo/deploy/slurm/sweep.sbatch" "${sweep_flags[@]}")
jobs_submitted+=("$jid")
say "\$ sbatch --dependency=afterany:\$jid deploy/slurm/merge.sbatch merged.csv"
mjid=$(sbatch --parsable --dependency=afterany:"$jid" "$repo/deploy/slurm/merge.sbatch" merged.csv)
jobs_submitted+=("$mjid")
say "submitted array $jid (${shards} tasks) and merge $mjid"
start=$SECONDS
while squeue -h -j "$jid,$mjid" 2>/dev/null | grep -q .; do
    ((SECONDS - start < timeout_s)) || die "jobs not done after $timeout_s s: $(squeue -h -j "$jid,$mjid")"
    sleep 1
done
say "jobs done after $((SECONDS - start)) s"

# 8. Did every task and the merge succeed, and are the bytes the same?
outcome() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*\|ExitCode=[0-9:]*' | paste -sd' '; }
for j in $(seq 0 $((shards - 1))); do
    line=$(outcome "${jid}_$j")
    say "task $j: $line"
    [[ $line == "JobState=COMPLETED ExitCode=0:0" ]] || die "task $j did not complete"
done
line=$(outcome "$mjid")
say "merge: $line"
[[ $line == "JobState=COMPLETED ExitCode=0:0" ]] || die "the merge job failed: $(cat advisor-merge-*.log)"
grep -h '^#advisor-part' parts/part-*.part | sed 's/^/    /'
cmp merged.csv "$work/unsharded.csv" || die "merged.csv differs from the unsharded sweep"
say "merged.csv == unsharded sweep, byte for byte ($(wc -c <merged.csv) bytes, $(wc -l <merged.csv) lines, sha256 $(sha256sum <merged.csv | cut -c1-16))"

# 9. Recovery, as the README says: a lost part is named by the merge (exit 1, no merged file),
#    run again on its own with SHARDS=N, and the merge then gives the same bytes.
say "recovery: part-2 lost"
mv parts/part-2.part lost-part-2
rm merged.csv
code=0
mj=$(sbatch --parsable --wait "$repo/deploy/slurm/merge.sbatch" merged.csv) || code=$?
say "  merge without part-2: exit $code: $(grep -h '^error' "advisor-merge-$mj.log")"
[[ $code == 1 && ! -e merged.csv ]] || die "the merge without part-2 gave exit $code (want 1, no merged.csv)"
grep -q 'shard 2 ' "advisor-merge-$mj.log" || die "the merge did not name shard 2"
say "\$ SHARDS=$shards sbatch --array=2 deploy/slurm/sweep.sbatch ${sweep_flags[*]}"
SHARDS=$shards sbatch --parsable --wait --array=2 "$repo/deploy/slurm/sweep.sbatch" "${sweep_flags[@]}" >/dev/null ||
    die "shard 2 did not run again"
sbatch --parsable --wait "$repo/deploy/slurm/merge.sbatch" merged.csv >/dev/null || die "the second merge failed"
cmp merged.csv "$work/unsharded.csv" || die "merged.csv after the recovery differs from the unsharded sweep"
say "  shard 2 run again, merged.csv == unsharded sweep again"

# 10. Throughput through Slurm: the array's span from the first task's start to the last one's end.
span=$(awk '/^advisor-sweep: shard .* start / { s = $NF; if (min == "" || s < min) min = s }
            /^advisor-sweep: shard .* done /  { e = $(NF - 2); if (e > max) max = e }
            END { printf "%.2f", max - min }' advisor-sweep-${jid}_*.log)
say "slurm: $shards tasks x 1 CPU on $cpus CPUs, array span ${span} s: $(awk -v p=$points -v t="$span" -v c="$cpus" 'BEGIN { printf "%.0f", p / t / c }') points/s/core"
for log in advisor-sweep-${jid}_*.log; do
    say "  $(grep -o 'shard [0-9]*/[0-9]*' "$log" | head -1): wall $(awk -F': ' '/Elapsed \(wall clock\)/ { print $2 }' "$log"), max RSS $(rss "$log") kB"
done
ok=1
say "PASS"
