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
# A trace clicked in the section view (--click-section on section 30): its row has the area of
# that trace as the section file holds it (the innermost closed trace around the point).
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --section 29 --click-section 1.5,1.5 \
  --measurements-csv "$OUT/trace.csv" --screenshot "$OUT/trace.png" >"$OUT/trace.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/trace.log"; exit 1; }
/usr/bin/python3 - "$OUT/trace.csv" "$(dirname "$SERIES")/phantom.30" <<'PY' || exit 1
import csv, re, sys
rows = [r for r in csv.reader(open(sys.argv[1])) if r and " trace " in r[0]]
if len(rows) != 1: sys.exit("no single trace row: %s" % rows)
text = open(sys.argv[2]).read()
best = None
for name, pts in re.findall(r'<Contour name="([^"]+)"[^>]*closed="true"[^>]*points="([^"]*)"', text):
    p = [tuple(map(float, s.split())) for s in pts.replace("\n", " ").split(",") if s.strip()]
    inside = False
    for i in range(len(p)):
        (x1, y1), (x2, y2) = p[i], p[i - 1]
        if (y1 > 1.5) != (y2 > 1.5) and 1.5 < (x2 - x1) * (1.5 - y1) / (y2 - y1) + x1: inside = not inside
    area = abs(sum(p[i - 1][0] * p[i][1] - p[i][0] * p[i - 1][1] for i in range(len(p)))) / 2
    if inside and (best is None or area < best[1]): best = (name, area)
if best is None: sys.exit("no trace around the point in the file")
if not rows[0][0].startswith(best[0] + " trace") or abs(float(rows[0][1]) - best[1]) > 1e-9 * best[1]:
    sys.exit("the clicked trace %s differs from the file's %s" % (rows[0][:2], best))
print("trace", best)
PY
echo "patch and trace in the app match the CLI and the file"
