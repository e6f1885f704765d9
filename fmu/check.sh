#!/usr/bin/env bash
# Build the FMU and check it with FMPy (validation, then simulation against `advisor simulate`).
# Installs FMPy into a virtual environment in the target directory (reused when present).
set -euo pipefail
cd "$(dirname "$0")/.."
fmu/build.sh
target=${CARGO_TARGET_DIR:-target}
venv=$target/venv-fmpy
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check fmpy numpy
mkdir -p "$target/fmu"
"$target/release/advisor" fmu --out "$target/fmu/actuator.fmu"
"$venv/bin/python" fmu/check.py "$target/release/advisor" "$target/fmu/actuator.fmu"
