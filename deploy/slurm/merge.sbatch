#!/bin/bash
# Merge the parts of deploy/slurm/sweep.sbatch into the unsharded sweep's bytes (or, for
# COMMAND=optimize, into the Monte Carlo statistics {"reliability": ...}), after the
# array (afterany: it runs even when a task failed, and then names the missing shards):
#
#   sbatch --dependency=afterany:$jid deploy/slurm/merge.sbatch all.csv
#
# Argument: the merged file. Environment: ADVISOR, PARTS as for sweep.sbatch.
# Exit 1 (shards missing: the log names them, run them again with SHARDS=N), 2 (a damaged part:
# a record or header that does not match its checksum, a part cut short, rows out of order; the
# log names the part and the first bad row, run that shard again; parts of different sweeps or
# advisor versions, a shard twice).
#SBATCH --job-name=advisor-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=advisor-merge-%j.log
set -euo pipefail

ADVISOR=${ADVISOR:-advisor}
PARTS=${PARTS:-parts}
out=${1:?usage: sbatch --dependency=afterany:JOBID $0 MERGED_FILE}
timer=()
[[ -x /usr/bin/time ]] && timer=(/usr/bin/time -v)
"${timer[@]}" "$ADVISOR" merge "$PARTS"/part-*.part --out "$out"
echo "advisor-merge: $(ls "$PARTS"/part-*.part | wc -l) parts -> $out"
