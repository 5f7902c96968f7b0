#!/bin/sh
# gui_improve.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Improve (run by --forest D
# --improve F:D) gives the surfaces `ultramesh-cli improve SERIES --delta D --decimate F` gives:
# the exported OBJ (File > Export surfaces, one file) and the CLI's output verify to the same
# objects with the same triangles, area and volume, all certified, and the forest PASSES.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --improve 0.2:0.01 --export "$OUT/app" \
  --export-format obj1 --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep "^Improved .*forest kept" "$OUT/app.log" || { echo "the app did not improve"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q improve "$SERIES" --delta 0.01 --decimate 0.2 -o "$OUT/cli.obj" >"$OUT/cli.log" 2>&1 || { echo "cli failed"; cat "$OUT/cli.log"; exit 1; }
app_obj=$(ls "$OUT"/app/*.obj | head -1)
"$CLI" -q verify --json --delta 0.01 "$app_obj" > "$OUT/app.json" || { echo "the app's surfaces do not verify"; exit 1; }
"$CLI" -q verify --json --delta 0.01 "$OUT/cli.obj" > "$OUT/cli.json" || { echo "the CLI's surfaces do not verify"; exit 1; }
/usr/bin/python3 - "$OUT/app.json" "$OUT/cli.json" <<'PY' || exit 1
import json, sys
def objects(path):
    return {o["object"]: o for o in json.load(open(path)) if "object" in o}
a, c = objects(sys.argv[1]), objects(sys.argv[2])
if sorted(a) != sorted(c):
    sys.exit("objects differ: %s vs %s" % (sorted(a), sorted(c)))
for name in a:
    x, y = a[name], c[name]
    if x["triangles"] != y["triangles"] or abs(x["area"] - y["area"]) > 1e-12 * y["area"] or abs(x["volume"] - y["volume"]) > 1e-12 * abs(y["volume"]):
        sys.exit("%s: app %d triangles, area %r, volume %r; CLI %d, %r, %r" % (name, x["triangles"], x["area"], x["volume"], y["triangles"], y["area"], y["volume"]))
print("improvement matches: %d objects" % len(a))
PY
