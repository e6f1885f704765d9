#!/usr/bin/env bash
# Are calibrate's standard errors honest? A trace at dead volumes 20 / 10 ml, white noise of
# σ = 2 % of each signal's RMS added to position, velocity, p1 and p2 (Python's random.gauss,
# seeds 1..10), then `advisor calibrate --free dead_volume_a,dead_volume_b` on each noisy file.
# Prints per seed the iterations, simulations, the fitted volumes and their errors in standard
# errors; results/calibrate/noise.txt is this script's output.
#
#   results/calibrate/noise.sh                 # builds with cargo (release)
#   ADVISOR=/path/to/advisor results/calibrate/noise.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ -z "${ADVISOR:-}" ]]; then
  cargo build --release --quiet
  ADVISOR="${CARGO_TARGET_DIR:-target}/release/advisor"
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$ADVISOR" simulate --set dead_volume_a=20ml --set dead_volume_b=10ml --trace "$dir/dv.csv" > /dev/null
for seed in 1 2 3 4 5 6 7 8 9 10; do
  python3 - "$dir/dv.csv" "$dir/noisy.csv" "$seed" <<'PY'
import csv, math, random, sys
src, dst, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
random.seed(seed)
rows = list(csv.DictReader(open(src)))
cols = ["position_m", "velocity_m_s", "p1_pa", "p2_pa"]
rms = {c: math.sqrt(sum(float(r[c]) ** 2 for r in rows) / len(rows)) for c in cols}
with open(dst, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["time_s"] + cols)
    for r in rows:
        w.writerow([r["time_s"]] + [repr(float(r[c]) + random.gauss(0, 0.02 * rms[c])) for c in cols])
PY
  "$ADVISOR" calibrate --measured "$dir/noisy.csv" --free dead_volume_a,dead_volume_b --format json > "$dir/c.json"
  python3 - "$dir/c.json" "$seed" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
true = {"dead_volume_a": 20e-6, "dead_volume_b": 10e-6}
z = {k: (v - true[k]) / d["uncertainty"][k] for k, v in d["parameters"].items()}
print(f"seed {sys.argv[2]:>2}: {d['iterations']:2} iterations, {d['evaluations']:2} simulations, "
      + ", ".join(f"{k} {v * 1e6:.3f} ml ({z[k]:+.2f} SE)" for k, v in d["parameters"].items()))
PY
done
