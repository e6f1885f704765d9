#!/usr/bin/env bash
# Design from the measured machine: the estimate-then-optimise loop on this folder's
# measured trace. measured.csv is the 20 / 10 ml dead-volume machine's trace
# (`advisor simulate --set dead_volume_a=20ml --set dead_volume_b=10ml --trace`) with white
# noise of σ = 2 % of each signal's RMS on position, velocity, p1 and p2 (Python's random.gauss,
# seed 1, as noise.sh), every 5th sample (0.5 ms). The script regenerates it, calibrates the two
# dead volumes (calib.json), and optimises at 47 kg under 20.63 MPa with the nominal problem
# (no dead volumes) and with the calibration (its values ±2 standard errors in the envelope);
# loop.txt is its output.
#
#   results/calibrate/loop.sh                 # builds with cargo (release)
#   ADVISOR=/path/to/advisor results/calibrate/loop.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ -z "${ADVISOR:-}" ]]; then
  cargo build --release --quiet
  ADVISOR="${CARGO_TARGET_DIR:-target}/release/advisor"
fi
out=results/calibrate
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$ADVISOR" simulate --set dead_volume_a=20ml --set dead_volume_b=10ml --trace "$dir/dv.csv" > /dev/null
python3 - "$dir/dv.csv" "$out/measured.csv" <<'PY'
import csv, math, random, sys
src, dst = sys.argv[1], sys.argv[2]
random.seed(1)
rows = list(csv.DictReader(open(src)))
cols = ["position_m", "velocity_m_s", "p1_pa", "p2_pa"]
rms = {c: math.sqrt(sum(float(r[c]) ** 2 for r in rows) / len(rows)) for c in cols}
with open(dst, "w", newline="") as f:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(["time_s"] + cols)
    for i, r in enumerate(rows):
        noisy = [repr(float(r[c]) + random.gauss(0, 0.02 * rms[c])) for c in cols]
        if i % 5 == 0:
            w.writerow([r["time_s"]] + noisy)
PY
cd "$out"
{
  echo '$ advisor calibrate --measured measured.csv --free dead_volume_a,dead_volume_b --out calib.json'
  "$ADVISOR" calibrate --measured measured.csv --free dead_volume_a,dead_volume_b --out calib.json
  echo
  echo '$ advisor optimize --pmax 20.63MPa --mass 47'
  "$ADVISOR" optimize --pmax 20.63MPa --mass 47
  echo
  echo '$ advisor optimize --pmax 20.63MPa --mass 47 --calibrated calib.json'
  "$ADVISOR" optimize --pmax 20.63MPa --mass 47 --calibrated calib.json
} > loop.txt
