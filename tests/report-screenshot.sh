#!/usr/bin/env bash
# Render the design report in headless Chromium and save a screenshot, to look at by eye:
# plots readable, axes labelled with units. Not run in CI (it installs Debian's chromium).
#
#   tests/report-screenshot.sh [OUT_DIR]     (default: target/report-screenshot)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/report-screenshot}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

if ! command -v chromium >/dev/null 2>&1; then
    apt-get update && apt-get install -y chromium
fi

cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/advisor"
"$bin" report --pmax 20.63MPa --mass 47 --out "$out/report" --control "$out/report/control.csv" >"$out/optimize.txt"

profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
    --screenshot="$out/report.png" --window-size=1280,4000 "file://$out/report/index.html"
# A second, taller shot for the lower half of the page.
chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
    --screenshot="$out/report-full.png" --window-size=1280,12000 "file://$out/report/index.html"
echo "screenshots: $out/report.png $out/report-full.png"
