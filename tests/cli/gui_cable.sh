#!/bin/sh
# gui_cable.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Reduce to cable models and
# File > Export cable models (run by --cable) write the same files as `ultramesh-cli cable` on
# the same series, byte for byte (report.json aside: it holds the command and the times); and a
# click on a d01 triangle (--pick) shows that triangle's cable section in the measurements with
# the area and volume the CLI's regions table gives it.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --cable "$OUT/app" --pick d01:5000 \
  --measurements-csv "$OUT/measurements.csv" --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q cable "$SERIES" -o "$OUT/cli" >"$OUT/cli.log" 2>&1 || { echo "cli failed"; cat "$OUT/cli.log"; exit 1; }
grep "^Exported" "$OUT/app.log" || { echo "the app did not export"; cat "$OUT/app.log"; exit 1; }
n=0
for f in "$OUT"/cli/*; do
  b=$(basename "$f")
  [ "$b" = report.json ] && continue
  cmp "$f" "$OUT/app/$b" || { echo "$b differs between the app and the CLI"; exit 1; }
  n=$((n + 1))
done
row=$(grep "^d01 cable section " "$OUT/measurements.csv") || { echo "no cable section in the measurements"; cat "$OUT/measurements.csv"; exit 1; }
sec=$(echo "$row" | sed 's/^d01 cable section \([0-9]*\),.*/\1/')
/usr/bin/python3 - "$row" "$OUT/cli/d01_regions.csv" "$sec" <<'PY' || exit 1
import csv, sys
row, table, sec = sys.argv[1].split(","), sys.argv[2], sys.argv[3]
for r in csv.DictReader(open(table)):
    if r.get("section") == sec:
        a, v = float(r["area_um2"]), float(r["volume_um3"])
        if abs(float(row[1]) - a) > 1e-9 * a or abs(float(row[2]) - v) > 1e-9 * v:
            sys.exit(f"panel says area {row[1]}, volume {row[2]}; the CLI's table {a}, {v}")
        sys.exit(0)
sys.exit(f"section {sec} not in {table}")
PY
echo "cable models match: $n files; picked d01 section $sec"
