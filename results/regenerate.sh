#!/usr/bin/env bash
# Regenerate every file in results/ from the problem files in problems/ (paper §6, Figs. 4–14):
# this one command rewrites them all, results/control/ (its regenerate.sh) and
# results/calibrate/noise.txt (noise.sh, needs python3) included.
#
#   results/regenerate.sh            # builds with cargo (release) and runs from the repo root
#   ADVISOR=/path/to/advisor results/regenerate.sh
#   RESULTS=DIR ONLY=cheap results/regenerate.sh   # the cheap subset (Fig. 4, Figs. 5-7) into DIR
#
# `cargo test --test all -- results::` runs the cheap subset into a temporary directory with the
# test build's binary and compares it with the committed files, so that results/ cannot drift
# from the code unnoticed (tests/results.rs).
#
# Each figure gets its CSV (the sweep rows, or the time series) next to its SVG.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ -z "${ADVISOR:-}" ]]; then
  cargo build --release --quiet
  ADVISOR="${CARGO_TARGET_DIR:-target}/release/advisor"
fi
a() { "$ADVISOR" "$@"; }
R="${RESULTS:-results}"
mkdir -p "$R"
P=problems

# Fig. 4: time history at 37 kg, 0.32 mm, t_sp = 0.
a simulate --problem $P/fig4.toml --plot $R/fig4.svg --trace $R/fig4.csv --trace-step 0.2ms > /dev/null
a sweep --problem $P/fig4.toml --out $R/fig4-metrics.csv   # no [sweep] table: one row, the base problem

# Figs. 5-7: 5 masses x 5 openings.
a sweep --problem $P/figs5-7.toml --out $R/figs5-7.csv
if [[ "${ONLY:-}" == cheap ]]; then
  echo "cheap subset of results/ regenerated into $R"
  exit 0
fi
a plot-sweep --data $R/figs5-7.csv --x steady_speed_m_s --y braking_time_s,peak_pressure_pa --group mass_kg \
  --title "Fig. 5a/6 (t_sp = 0), one curve per mass" --out $R/fig5a.svg
a plot-sweep --data $R/figs5-7.csv --x mass_kg --y braking_time_s,peak_pressure_pa --group opening_m \
  --title "Fig. 5b (t_sp = 0), one curve per opening" --out $R/fig5b.svg
a plot-sweep --data $R/figs5-7.csv --x steady_speed_m_s --y mass_kg --heatmap peak_pressure_pa --contour 20.63MPa \
  --title "Fig. 6: peak pressure (MPa) against steady speed and mass" --out $R/fig6.svg
a plot-sweep --data $R/figs5-7.csv --x steady_speed_m_s --y mass_kg --heatmap braking_time_s --contour 0.183s \
  --title "Fig. 7: braking time (s) against steady speed and mass" --out $R/fig7.svg

# Fig. 8: braking time against spool response time, one curve per mass.
for f in fig8a fig8b; do
  a sweep --problem $P/$f.toml --out $R/$f.csv
done
a plot-sweep --data $R/fig8a.csv --x response_time_s --y braking_time_s,peak_pressure_pa --group mass_kg \
  --title "Fig. 8a (x_v = 0.12 mm, 0.311 m/s)" --out $R/fig8a.svg
a plot-sweep --data $R/fig8b.csv --x response_time_s --y braking_time_s,peak_pressure_pa --group mass_kg \
  --title "Fig. 8b (x_v = 0.52 mm, 1.228 m/s)" --out $R/fig8b.svg

# Figs. 9-11: time histories at t_sp = 5, 20, 50 ms (57 kg, 0.12 mm, pulse 0 -> 0.25 s).
a sweep --problem $P/figs9-11.toml --out $R/figs9-11.csv
for pair in 9:5ms 10:20ms 11:50ms; do
  n=${pair%%:*}; t=${pair#*:}
  a simulate --problem $P/figs9-11.toml --response-time "$t" --plot $R/fig$n.svg --trace $R/fig$n.csv --trace-step 0.2ms > /dev/null
done

# Figs. 12-14: braking time against response time for openings, pump pressures, area ratios.
a sweep --problem $P/fig12.toml --out $R/fig12.csv
a plot-sweep --data $R/fig12.csv --x response_time_s --y braking_time_s --group opening_m \
  --title "Fig. 12 (m = 17 kg)" --out $R/fig12.svg
a sweep --problem $P/fig13.toml --out $R/fig13.csv
a plot-sweep --data $R/fig13.csv --x response_time_s --y braking_time_s --group pump_pressure_pa \
  --title "Fig. 13 (x_v = 0.12 mm, m = 57 kg)" --out $R/fig13.svg
a sweep --problem $P/fig14.toml --out $R/fig14.csv
a plot-sweep --data $R/fig14.csv --x response_time_s --y braking_time_s --group area_b_m2 \
  --title "Fig. 14 (S1 = 1257 mm² fixed; S1/S2 = 0.5 … 2.5 is S2 = 2513 … 503 mm²)" --out $R/fig14.svg
# Beyond the ideal liquid (issue 7): Fig. 4 under each physics, and the headline optimisation.
for ph in paper realistic; do
  a simulate --problem $P/fig4.toml --physics $ph --plot $R/physics-fig4-$ph.svg --trace $R/physics-fig4-$ph.csv \
    --trace-step 0.2ms --format json > $R/physics-fig4-$ph.json
  a optimize --pmax 20.63MPa --mass 47 --physics $ph --format json > $R/physics-optimize-$ph.json
done
a simulate --problem $P/fig4.toml --set cavitation=clamp --set vapour_pressure=0MPa --format json > $R/physics-fig4-clamp0.json
a simulate --problem $P/fig4.toml --set cavitation=vapour --format json > $R/physics-fig4-vapour.json
a sweep --problem $P/fig4.toml --set physics=paper,realistic --mass 17,27,37,47,57 --opening 0.12,0.22,0.32,0.42,0.52mm \
  --out $R/physics-grid.csv
a plot-sweep --data $R/physics-grid.csv --x steady_speed_m_s --y peak_pressure_pa --group physics,mass_kg \
  --title "Peak pressure (one panel per physics, one curve per mass)" --out $R/physics-grid.svg
# Surrogate fits of Figs. 6-8 (advisor fit): quality printed, models and plots written.
a fit --data $R/figs5-7.csv --response peak_pressure_pa --inputs steady_speed_m_s,mass_kg --log \
  --monotone steady_speed_m_s,mass_kg --positive --out $R/fig6-fit.json --plot $R/fig6-fit.svg --contour 20.63MPa
a fit --data $R/figs5-7.csv --response braking_time_s --inputs steady_speed_m_s,mass_kg --log \
  --monotone steady_speed_m_s,mass_kg --positive --out $R/fig7-fit.json --plot $R/fig7-fit.svg --contour 0.183s
a fit --data $R/fig8a.csv --filter mass_kg=57 --response braking_time_s --inputs response_time_s \
  --out $R/fig8-fit.json --plot $R/fig8-fit.svg
a fit --data $R/fig8a.csv --response braking_time_s --inputs response_time_s,mass_kg \
  --out $R/fig8-fit-2d.json --plot $R/fig8-fit-2d.svg
# The control study and the calibration's noise study, with the same binary (into results/ only:
# their scripts write there).
if [[ "$R" == results ]]; then
  ADVISOR="$ADVISOR" bash results/control/regenerate.sh
  ADVISOR="$ADVISOR" bash results/calibrate/noise.sh > results/calibrate/noise.txt
fi
echo "results/ regenerated"
