#!/usr/bin/env bash
# The browser test and the load test of `advisor serve` (run by .ci/run after the release
# build; by hand: bash tests/browser/run.sh). The load test needs node; the browser test needs
# Debian's chromium (installed with apt-get when missing and possible) and playwright-core from
# npm (npm ci, pinned by package-lock.json). Without them each is skipped with a message saying
# why. ADVISOR=path runs another build of the binary; UPDATE_README_SCREENSHOT=1 rewrites
# docs/serve.png.
set -euo pipefail
cd "$(dirname "$0")"
export ADVISOR="${ADVISOR:-$(cd ../.. && pwd)/target/release/advisor}"
CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
export CHROMIUM
if ! command -v node >/dev/null 2>&1; then
    echo "SKIPPED: the load and browser tests of advisor serve need node (apt-get install nodejs npm)"
    exit 0
fi
node load.mjs 1000 8
if [ ! -x "$CHROMIUM" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "installing chromium (apt-get)"
    # Headless, without a GPU or a desktop: none of chromium's recommends (Mesa's drivers with
    # LLVM, udev, upower, printing) but the fonts the page's text is measured in.
    pkgs=(chromium fonts-liberation)
    install() { apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1; }
    install || { apt-get update -qq >/dev/null 2>&1 && install; } || true
fi
if [ ! -x "$CHROMIUM" ]; then
    echo "SKIPPED: the browser test of advisor serve: Chromium is not installed at $CHROMIUM and could not be installed (apt-get install chromium)"
    exit 0
fi
if ! npm ci --no-audit --no-fund --silent >/dev/null 2>&1; then
    echo "SKIPPED: the browser test of advisor serve: npm ci could not install playwright-core (no npm registry?)"
    exit 0
fi
node page.test.mjs
