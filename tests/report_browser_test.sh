#!/usr/bin/env bash
# Opens the demo's report in headless Chromium: it must render with no console message at all
# (the report has no script, so any message is an error) and leave a screenshot.
#   report_browser_test.sh CRITTER_EXE ARTIFACTS_DIR
# Exits 77 (skipped) when Chromium is not installed.
set -euo pipefail
critter=$1
artifacts=$2
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $browser ]]; then
  echo "skipped: chromium is not installed (apt-get install chromium)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$critter" demo -o "$work/demo" >/dev/null
mkdir -p "$artifacts"
timeout 120 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$work/profile" --window-size=1300,6000 --enable-logging=stderr --v=0 \
  --screenshot="$artifacts/report.png" "file://$work/demo/report.html" 2>"$work/browser.log" ||
  { echo "chromium failed:"; cat "$work/browser.log"; exit 1; }
if grep -q "CONSOLE" "$work/browser.log"; then
  echo "the report logged to the console:"
  grep "CONSOLE" "$work/browser.log"
  exit 1
fi
size=$(stat -c %s "$artifacts/report.png")
if (( size < 10000 )); then
  echo "the screenshot is only $size bytes"
  exit 1
fi
echo "report rendered without console messages; screenshot $artifacts/report.png ($size bytes)"
