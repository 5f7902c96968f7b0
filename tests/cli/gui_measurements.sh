#!/bin/sh
# gui_measurements.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Measurements panel for d01 agrees
# with ultramesh-cli reconstruct's report.csv to 9 significant digits.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --select d01 \
  --screenshot "$OUT/app.png" --measurements-csv "$OUT/app.csv" >/dev/null 2>&1 || { echo "app failed"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/cli" --objects '^d01$' >/dev/null || { echo "cli failed"; exit 1; }
app=$(awk -F, '$1 == "d01" { printf "%.9g %.9g %s", $2, $3, $6 }' "$OUT/app.csv")
cli=$(awk -F, '$1 == "d01" { printf "%.9g %.9g %s", $5, $6, ($2 == 1 ? "certified" : "not certified") }' "$OUT/cli/report.csv")
echo "app: $app"
echo "cli: $cli"
[ -n "$app" ] && [ "$app" = "$cli" ] && echo "measurements match"
