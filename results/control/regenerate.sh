#!/usr/bin/env bash
# The control study of issue 14 (README "Control programs"): `advisor control` for the move
# 100 mm -> 600 mm under 20.63 MPa over 17..57 kg, its rule file, Structured Text and per-point
# CSV, its report (both directions) and the constant-lead answer of optimize --objective
# cycle-time, then the rule simulated (`simulate --rule`) across 10..70 kg: the positioning error and the
# cycle time across loads, inside and outside the envelope.
#
#   results/control/regenerate.sh            # builds with cargo (release)
#   ADVISOR=/path/to/advisor results/control/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ -z "${ADVISOR:-}" ]]; then
  cargo build --release --quiet
  ADVISOR="${CARGO_TARGET_DIR:-target}/release/advisor"
fi
a() { "$ADVISOR" "$@"; }
R=results/control
CASE=(--from 100mm --target 600mm --pmax 20.63MPa --mass 17kg..57kg)
a control "${CASE[@]}" --out $R/rule.json --out-st $R/rule.st > $R/control.txt
a control "${CASE[@]}" --out $R/points.csv > /dev/null
# The control-program report (item 5) of the move and its return move.
a control "${CASE[@]}" --direction extend,retract --report $R/report > $R/control-both.txt
# The same problem with one constant lead (item 4).
a optimize --objective cycle-time "${CASE[@]}" > $R/cycle-time.txt
# The rule across loads (the envelope is 17..57 kg).
echo "mass_kg,switch_off_speed_m_s,lead_m,landing_lead_m,final_position_m,error_m,cycle_time_s,peak_pressure_pa,inside_envelope" > $R/loads.csv
for m in 10 12.5 15 17 20 22.5 25 27.5 30 32.5 35 37.5 40 42.5 45 47.5 50 52.5 55 57 60 62.5 65 70; do
  a simulate --rule $R/rule.json --mass ${m}kg --format json | python3 -c '
import json, sys
v = json.load(sys.stdin); m = v["metrics"]; r = v["rule"]
# The lead that would have landed exactly: the rule lead plus the overshoot (extend).
print(",".join(str(x) for x in [v["inputs"]["mass_kg"], r["switch_off_speed_m_s"], r["lead_m"],
  r["lead_m"] + r["error_m"], m["final_position_m"], r["error_m"], m["cycle_time_s"],
  m["peak_pressure_pa"], int(r["inside_envelope"])]))' >> $R/loads.csv
done
a plot-sweep --data $R/loads.csv --x mass_kg --y error_m,landing_lead_m,cycle_time_s,peak_pressure_pa \
  --title "Rule of control (17-57 kg envelope) simulated across loads" --out $R/loads.svg
a plot-sweep --data $R/loads.csv --x switch_off_speed_m_s --y landing_lead_m,lead_m --group inside_envelope,mass_kg \
  --title "Switch-off lead against speed: the rule and the lead each load needs" --out $R/rule.svg
