#!/bin/sh
# Render the HTML report of the paper's bench test in headless Chromium to a PNG (the one in
# the README): simulate the bench test, monitor it, write the report, screenshot it.
#   sh docs/render-report.sh [OUT.png]      (default docs/report-paper-bench.png)
# Needs fdi-expert installed and Chromium (Debian: apt-get install chromium).
set -eu
out=${1:-docs/report-paper-bench.png}
browser=$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)
if [ -z "$browser" ]; then
    echo "render-report: no chromium found (Debian: apt-get install chromium)" >&2
    exit 2
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fdi-expert simulate shipped:scenarios/paper-bench.yaml --out "$tmp/bench.csv"
fdi-expert monitor "$tmp/bench.csv" --out "$tmp/results.csv" --no-progress > /dev/null
fdi-expert report "$tmp/results.csv" --html "$tmp/report.html" \
    --title "fdi-expert report: the paper's bench test (clogged filter, then a fuel leak)"
"$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars --force-device-scale-factor=1 \
    --window-size=1200,2100 --screenshot="$tmp/report.png" "file://$tmp/report.html" \
    > /dev/null 2>&1
cp "$tmp/report.png" "$out"
echo "render-report: wrote $out" >&2
