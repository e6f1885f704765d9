#!/usr/bin/env bash
# Install the Python package into a fresh virtual environment (pip builds the extension with
# maturin, in release, in the workspace's target directory) and run its tests, which compare it
# with the CLI binary (built here first) bit for bit.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p advisor
target=${CARGO_TARGET_DIR:-target}
venv=$target/venv-python
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check ./python pytest pandas hypothesis
# From the repository root, so that python/advisor (the sources) does not shadow the installed
# package.
ADVISOR_BIN=$target/release/advisor "$venv/bin/pytest" -q python/tests
