#!/usr/bin/env bash
# The searches' cost before and after a change, side by side in one sitting: the README's
# optimize and control runs, the guide's envelope run with --uncertain and the 10 ms / 0.2 mm
# control case, each run by two release binaries in turn (interleaved, so that both see the
# same machine load), REPEATS times; the simulations each answer reports and the median wall
# time. The 21-mass basin check is the `basins` bench (`cargo bench -p advisor-bench --bench
# basins`), which needs the library, not a binary.
#
# Usage: benches/before_after.sh BEFORE_BINARY AFTER_BINARY [REPEATS]
# e.g.   git worktree add /tmp/before <commit> && (cd /tmp/before && cargo build --release)
#        benches/before_after.sh /tmp/before/target/release/advisor target/release/advisor 3
set -euo pipefail

before=${1:?usage: before_after.sh BEFORE_BINARY AFTER_BINARY [REPEATS]}
after=${2:?usage: before_after.sh BEFORE_BINARY AFTER_BINARY [REPEATS]}
repeats=${3:-3}
here=$(cd "$(dirname "$0")/.." && pwd)
press="$here/problems/press.toml"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cases=(
  "optimize, the headline|optimize --pmax 20.63MPa --mass 47"
  "optimize, envelope with --uncertain|optimize --pmax 20.63MPa --mass 17kg..57kg --direction extend,retract --uncertain bulk_modulus=±15%,coulomb_friction=±30%"
  "control, the README's move (1 ms task)|control --from 100mm --target 600mm --pmax 20.63MPa --mass 17kg..57kg"
  "control, press, 10 ms task, 0.2 mm|control --problem $press --from 50mm --target 420mm --pmax 25MPa --mass 80kg..160kg --scan-time 10ms --io-delay 2ms --tolerance 0.2mm"
)

# One run: "<wall seconds> <the answer's simulations line>".
run() {
  local bin=$1 args=$2 out="$work/out" start end
  start=$(date +%s.%N)
  local rc=0
  # shellcheck disable=SC2086
  (cd "$work" && "$bin" $args >"$out" 2>/dev/null) || rc=$?
  end=$(date +%s.%N)
  # Exit 1 is an answer (a limit not met); 2 and above are errors.
  [ "$rc" -le 1 ] || { echo "0 failed (exit $rc)"; return; }
  local sims
  sims=$(grep -Eo '[0-9]+ simulations[^;]*' "$out" | tail -1 || true)
  echo "$(awk "BEGIN {printf \"%.2f\", $end - $start}") ${sims:-?}"
}

median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

echo "| case | before: simulations | before: wall (median of $repeats) | after: simulations | after: wall (median of $repeats) |"
echo "|---|---|---|---|---|"
for c in "${cases[@]}"; do
  name=${c%%|*}
  args=${c#*|}
  : >"$work/b"
  : >"$work/a"
  for _ in $(seq "$repeats"); do
    run "$before" "$args" >>"$work/b"
    run "$after" "$args" >>"$work/a"
  done
  bw=$(cut -d' ' -f1 "$work/b" | median)
  aw=$(cut -d' ' -f1 "$work/a" | median)
  bs=$(tail -1 "$work/b" | cut -d' ' -f2-)
  as=$(tail -1 "$work/a" | cut -d' ' -f2-)
  echo "| $name | $bs | ${bw} s | $as | ${aw} s |"
done
