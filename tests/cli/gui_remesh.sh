#!/bin/sh
# gui_remesh.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Remesh (run by --reconstruct
# --remesh METHOD:N) gives the surfaces `ultramesh-cli remesh SERIES --method METHOD --samples N`
# gives: the exported OBJ and the CLI's output verify to the same objects with the same
# triangles, area and volume (both remesh every object; the verdicts need not be PASS: thin
# axons under-sampled have topological errors, the same ones in both), and the app's remesh
# report has the CLI's Table 3.1 columns per object.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --remesh uniform:4000 --export "$OUT/app" \
  --export-format obj1 --remesh-json "$OUT/app.remesh.json" --remesh-report-screenshot "$OUT/report.png" \
  --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep "^Remeshed .* (uniform)" "$OUT/app.log" || { echo "the app did not remesh"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q remesh "$SERIES" --method uniform --samples 4000 -o "$OUT/cli.obj" >"$OUT/cli.log" 2>&1
[ -s "$OUT/cli.obj" ] || { echo "cli wrote nothing"; cat "$OUT/cli.log"; exit 1; }
app_obj=$(ls "$OUT"/app/*.obj | head -1)
"$CLI" -q verify --json "$app_obj" > "$OUT/app.json"
"$CLI" -q verify --json "$OUT/cli.obj" > "$OUT/cli.json"
[ -s "$OUT/report.png" ] || { echo "no remesh report window"; cat "$OUT/app.log"; exit 1; }
/usr/bin/python3 - "$OUT/app.json" "$OUT/cli.json" "$OUT/app.remesh.json" "$OUT/cli.remesh.json" <<'PY' || exit 1
import json, sys
def objects(path):
    return {o["object"]: o for o in json.load(open(path)) if "object" in o}
a, c = objects(sys.argv[1]), objects(sys.argv[2])
if not a or sorted(a) != sorted(c):
    sys.exit("objects differ: %s vs %s" % (sorted(a), sorted(c)))
for name in a:
    x, y = a[name], c[name]
    if x["triangles"] != y["triangles"] or x.get("area") != y.get("area") or x.get("volume") != y.get("volume"):
        sys.exit("%s: app %d triangles, area %r, volume %r; CLI %d, %r, %r" % (name, x["triangles"], x.get("area"), x.get("volume"), y["triangles"], y.get("area"), y.get("volume")))
# The app's remesh report (Surfaces > Remesh report) holds the CLI's Table 3.1 columns.
ra = {o["object"]: o for o in json.load(open(sys.argv[3]))["objects"]}
rc = {o["object"]: o for o in json.load(open(sys.argv[4]))["objects"]}
if sorted(ra) != sorted(rc):
    sys.exit("report objects differ: %s vs %s" % (sorted(ra), sorted(rc)))
for name in ra:
    for key in ("triangles", "errors", "h_mean", "h_rms", "q_min", "q_mean", "min_angle_deg", "mean_min_angle_deg"):
        if ra[name][key] != rc[name][key]:
            sys.exit("%s: report %s %r, CLI %r" % (name, key, ra[name][key], rc[name][key]))
print("remesh matches: %d objects, report too" % len(a))
PY
