#!/bin/bash
# One shard of an `advisor sweep` per task of a Slurm job array (or, with COMMAND=optimize, one
# shard of the Monte Carlo samples of `advisor optimize --samples N`).
#
#   jid=$(sbatch --parsable deploy/slurm/sweep.sbatch --problem problems/figs5-7.toml)
#   sbatch --dependency=afterany:$jid deploy/slurm/merge.sbatch all.csv
#
#   jid=$(COMMAND=optimize sbatch --parsable deploy/slurm/sweep.sbatch --pmax 20.63MPa \
#         --mass 17kg..57kg --uncertain bulk_modulus=±15% --samples 1000000)
#   sbatch --dependency=afterany:$jid deploy/slurm/merge.sbatch reliability.json
#
# Everything after the script name is passed to `advisor sweep` (the grid, the problem,
# --format). Task I of an array of N writes shard I/N (0-based: --array=0-(N-1), so that
# $SLURM_ARRAY_TASK_ID runs 0..N-1 and $SLURM_ARRAY_TASK_COUNT is N) to $PARTS/part-I.part.
# Change N on the command line: `sbatch --array=0-15 ...` (it overrides the line below).
#
# Environment (exported from the submitting shell, Slurm's default --export=ALL):
#   ADVISOR  the advisor binary, on a filesystem every node sees (default: advisor on PATH)
#   PARTS    directory for the part files (default: parts, relative to the submit directory)
#   SHARDS   the sweep's shard count N, needed only to run some shards again:
#            SHARDS=4 sbatch --array=1,3 deploy/slurm/sweep.sbatch <same flags>
#   COMMAND  sweep (default) or optimize (each task runs the same search, then its samples)
#
# Threads per task: --cpus-per-task (rayon uses exactly that many). The part is written under
# a temporary name and renamed when complete, so a killed task leaves no part and the merge
# names its shard as missing.
#SBATCH --job-name=advisor-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=advisor-sweep-%A_%a.log
set -euo pipefail

ADVISOR=${ADVISOR:-advisor}
PARTS=${PARTS:-parts}
COMMAND=${COMMAND:-sweep}
case $COMMAND in
    sweep) out_flag=--out ;;
    optimize) out_flag=--part ;;
    *) echo "advisor-sweep: COMMAND must be sweep or optimize, not $COMMAND" >&2; exit 2 ;;
esac
: "${SLURM_ARRAY_TASK_ID:?run this script as a job array: sbatch --array=0-3 $0 ...}"
task=$SLURM_ARRAY_TASK_ID
if [[ -n ${SHARDS:-} ]]; then
    count=$SHARDS
else
    count=$SLURM_ARRAY_TASK_COUNT
    # Without SHARDS the array itself must be 0..N-1, or task ids and count do not match.
    if [[ $SLURM_ARRAY_TASK_MIN != 0 || $SLURM_ARRAY_TASK_MAX != $((count - 1)) ]]; then
        echo "advisor-sweep: --array must be 0-$((count - 1)) (0-based shards, no gaps or steps);" \
            "to run some shards again set SHARDS=N" >&2
        exit 2
    fi
fi
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

mkdir -p "$PARTS"
part="$PARTS/part-$task.part"
tmp="$part.tmp.${SLURM_JOB_ID:-$$}"
echo "advisor-sweep: shard $task/$count on $(hostname), $RAYON_NUM_THREADS thread(s), start $(date +%s.%N)"
# GNU time, where there is one, logs the task's wall time and max RSS.
timer=()
[[ -x /usr/bin/time ]] && timer=(/usr/bin/time -v)
"${timer[@]}" "$ADVISOR" "$COMMAND" "$@" --shard "$task/$count" "$out_flag" "$tmp"
mv -f "$tmp" "$part"
echo "advisor-sweep: shard $task/$count done $(date +%s.%N) -> $part"
