#!/usr/bin/env bash
# Build the FMU's shared library (advisor-fmu, a cdylib) and the advisor binary in release, in
# the workspace's target directory ($CARGO_TARGET_DIR, else target/), so that `advisor fmu` finds
# libadvisor_fmu.so beside the advisor binary. Plain `cargo build --release` does the same (the
# FMU is a default member of the workspace); this script also installs both. The FMI C API is written by hand: nothing beyond the Rust
# toolchain is needed (no libclang, no bindgen).
#
#   fmu/build.sh                      # build both
#   fmu/build.sh --install DIR        # also copy both into DIR (e.g. ~/.cargo/bin)
#
# Other platforms: run the same on that platform (Windows: advisor_fmu.dll, macOS:
# libadvisor_fmu.dylib); `advisor fmu` names the binaries/<platform>/ folder after the machine
# it runs on (x86_64-windows, aarch64-darwin, ...). See README, "FMU".
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p advisor -p advisor-fmu
out=${CARGO_TARGET_DIR:-target}/release
lib=$out/libadvisor_fmu.so
[ -f "$lib" ] || lib=$(ls "$out"/*advisor_fmu.{so,dylib,dll} 2>/dev/null | head -1)
echo "built $lib and $out/advisor"
if [ "${1:-}" = "--install" ]; then
    dest=${2:?"--install needs a directory"}
    install -m 755 "$out/advisor" "$dest/"
    install -m 644 "$lib" "$dest/"
    echo "installed advisor and $(basename "$lib") into $dest"
fi
