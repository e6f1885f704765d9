#!/usr/bin/env bash
# The control study (README "Control programs"): `advisor control` for the move 100 mm -> 600 mm
# under 20.63 MPa over 17..57 kg with a 1 ms PLC task (the default), its rule file, Structured
# Text and per-point CSV, the same move with a 0.1 ms task and with compare switching, its
# report (both directions) and the constant-lead answer of optimize --objective cycle-time;
# then the rule file run by `simulate --rule` at 5 masses x 8 scan offsets under both physics
# (offsets.csv/svg) and across 10..70 kg (loads.csv/svg).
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
# `simulate --rule` exits 1 for a run outside what the rule proves (a load beyond the envelope):
# the loads study measures exactly those runs.
unproven() { "$ADVISOR" "$@" || [[ $? == 1 ]]; }
R=results/control
CASE=(--from 100mm --target 600mm --pmax 20.63MPa --mass 17kg..57kg)
a control "${CASE[@]}" --scan-time 1ms --out $R/rule.json --out-st $R/rule.st > $R/control.txt
a control "${CASE[@]}" --scan-time 1ms --out $R/points.csv > /dev/null
# A ten times faster task, and compare switching (a high-speed counter's compare output).
a control "${CASE[@]}" --scan-time 0.1ms > $R/control-0.1ms.txt
a control "${CASE[@]}" --scan-time 0 > $R/control-ideal.txt
a control "${CASE[@]}" --scan-time 1ms --switch-by compare --out $R/rule-compare.json \
  --out-st $R/rule-compare.st > $R/control-compare.txt
# The control-program report of the move and its return move.
a control "${CASE[@]}" --direction extend,retract --report $R/report > $R/control-both.txt
# The same problem with one constant lead.
a optimize --objective cycle-time "${CASE[@]}" > $R/cycle-time.txt
# The rule file run by hand: 5 masses x 8 offsets of the 1 ms scan, paper and realistic physics.
echo "physics,mass_kg,scan_offset_s,error_m,peak_pressure_pa,cycle_time_s,within_tolerance" > $R/offsets.csv
for physics in paper realistic; do
  for m in 17 27 37 47 57; do
    for k in 0 1 2 3 4 5 6 7; do
      o=$(python3 -c "print($k / 8)")
      a simulate --rule $R/rule.json --mass ${m}kg --scan-offset ${o}ms --physics $physics --format json \
        | python3 -c '
import json, sys
v = json.load(sys.stdin); m = v["metrics"]; r = v["rule"]
print(",".join(str(x) for x in [sys.argv[1], v["inputs"]["mass_kg"], float(sys.argv[2]) / 1e3, r["error_m"],
  m["peak_pressure_pa"], m["cycle_time_s"], int(r["within_tolerance"])]))' $physics $o >> $R/offsets.csv
    done
  done
done
a plot-sweep --data $R/offsets.csv --x scan_offset_s --y error_m --group physics,mass_kg \
  --title "simulate --rule rule.json: final position - target against the offset of the 1 ms scan" \
  --out $R/offsets.svg
# The rule across loads (the envelope is 17..57 kg), at scan offset 0.
echo "mass_kg,switch_off_speed_m_s,lead_m,landing_lead_m,final_position_m,error_m,cycle_time_s,peak_pressure_pa,inside_envelope" > $R/loads.csv
for m in 10 12.5 15 17 20 22.5 25 27.5 30 32.5 35 37.5 40 42.5 45 47.5 50 52.5 55 57 60 62.5 65 70; do
  unproven simulate --rule $R/rule.json --mass ${m}kg --format json | python3 -c '
import json, sys
v = json.load(sys.stdin); m = v["metrics"]; r = v["rule"]
# The lead that would have landed exactly: the rule lead plus the overshoot (extend).
print(",".join(str(x) for x in [v["inputs"]["mass_kg"], r["switch_off_speed_m_s"], r["lead_m"],
  r["lead_m"] + r["error_m"], m["final_position_m"], r["error_m"], m["cycle_time_s"],
  m["peak_pressure_pa"], int(r["inside_envelope"])]))' >> $R/loads.csv
done
a plot-sweep --data $R/loads.csv --x mass_kg --y error_m,landing_lead_m,cycle_time_s,peak_pressure_pa \
  --vline 17kg,57kg --hline error_m=0.5mm,-0.5mm \
  --title "Rule of control (17-57 kg envelope) simulated across loads, scan offset 0" --out $R/loads.svg
