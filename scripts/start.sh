#!/bin/sh
# First command of the README: installs what is missing, builds, and opens the app on the
# bundled sample. Without a display it runs the headless pipeline on the sample instead and
# writes the results and a summary to ./out/sample.
set -eu
cd "$(dirname "$0")/.."
sh scripts/setup-debian.sh
sh scripts/build.sh
SAMPLE="sample_data/phantom/phantom.ser"
if [ -n "${DISPLAY:-}" ] || [ -n "${WAYLAND_DISPLAY:-}" ]; then
  exec ./build/ui/ultramesh "$SAMPLE"
fi
echo "start: no display; running the headless pipeline on $SAMPLE" >&2
./build/src/ultramesh-cli pipeline "$SAMPLE" -o out/sample
echo "start: results in out/sample (summary.txt, info.json, surfaces.obj, report.json, report.csv, series/, cables/)" >&2
