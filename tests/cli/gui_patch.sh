#!/bin/sh
# gui_patch.sh XVFB_RUN APP CLI SERIES OUTDIR: a region picked in the 3-D view as a geodesic patch
# (the Measurements panel's patch radius and a click, run by --patch NAME:X,Y,Z:R) measures what
# `ultramesh-cli patch` measures on the same surfaces: the same area, volume and triangles.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --export "$OUT/surfaces" --export-format obj1 \
  --patch d01:1.5,1.5,1.3:0.5 --select d01 --measurements-csv "$OUT/app.csv" --screenshot "$OUT/patch.png" \
  >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
row=$(grep '^"d01 patch r=0.5' "$OUT/app.csv") || { echo "no patch row in the measurements"; cat "$OUT/app.csv"; exit 1; }
surfaces=$(ls "$OUT"/surfaces/*.obj | head -1)
"$CLI" -q patch "$surfaces" --object d01 --at 1.5,1.5,1.3 --radius 0.5 >"$OUT/cli.log" 2>&1 || { cat "$OUT/cli.log"; echo "cli patch failed"; exit 1; }
/usr/bin/python3 - "$row" "$OUT/cli.log" <<'PY' || exit 1
import csv, re, sys
app = next(csv.reader([sys.argv[1]]))
cli = open(sys.argv[2]).read()
m = re.search(r"area ([0-9.e+-]+), volume ([0-9.e+-]+), (\d+) triangles", cli)
if not m: sys.exit("no figures in the CLI's output: " + cli)
area, volume, tris = float(m.group(1)), float(m.group(2)), int(m.group(3))
ok = abs(float(app[1]) - area) <= 1e-8 * area and abs(float(app[2]) - volume) <= 1e-8 * abs(volume) and int(app[4]) == tris
if not ok: sys.exit("the app's patch %s differs from the CLI's %s" % (app[1:5], (area, volume, tris)))
if not (0.5 < area < 1.5 and tris > 100): sys.exit("implausible patch: area %g, %d triangles" % (area, tris))
PY
echo "patch in the app matches the CLI: $row"
