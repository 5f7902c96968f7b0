#!/bin/sh
# gui_mesh_open.sh XVFB_RUN APP CLI SERIES OUTDIR: surface meshes made elsewhere open in the app
# as objects without contours (File > Open, .obj/.off/.ply/.stl), and Surfaces > Remesh on them
# (--remesh kcvt:N) reports what `ultramesh-cli remesh MESH --method kcvt --samples N` reports:
# the same objects, triangles and Table 3.1 columns. A mesh file that cannot be read ends the
# app with exit code 1 and the file named on stderr.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q reconstruct "$SERIES" -o "$OUT/rec" --single-file >"$OUT/rec.log" 2>&1
mesh=$(ls "$OUT"/rec/*.obj | head -1)
[ -s "$mesh" ] || { echo "no reconstruction to open"; cat "$OUT/rec.log"; exit 1; }
timeout 300 "$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$mesh" --remesh kcvt:3000 --remesh-json "$OUT/app.remesh.json" \
  --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep "^Remeshed .* (kcvt)" "$OUT/app.log" || { echo "the app did not remesh"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q remesh "$mesh" --method kcvt --samples 3000 -o "$OUT/cli.obj" >"$OUT/cli.log" 2>&1
[ -s "$OUT/cli.remesh.json" ] || { echo "cli wrote no report"; cat "$OUT/cli.log"; exit 1; }
/usr/bin/python3 - "$OUT/app.remesh.json" "$OUT/cli.remesh.json" <<'PY' || exit 1
import json, sys
ra = {o["object"]: o for o in json.load(open(sys.argv[1]))["objects"]}
rc = {o["object"]: o for o in json.load(open(sys.argv[2]))["objects"]}
if not ra or sorted(ra) != sorted(rc):
    sys.exit("objects differ: %s vs %s" % (sorted(ra), sorted(rc)))
for name in ra:
    for key in ("samples", "triangles", "errors", "h_mean", "h_rms", "q_min", "q_mean", "min_angle_deg", "mean_min_angle_deg"):
        if ra[name][key] != rc[name][key]:
            sys.exit("%s: app %s %r, CLI %r" % (name, key, ra[name][key], rc[name][key]))
    if ra[name]["segmentation"]["regions"] != rc[name]["segmentation"]["regions"]:
        sys.exit("%s: regions differ" % name)
print("%d objects remeshed alike" % len(ra))
PY
printf 'v 0 0 0\nv 1 0 0\nf 1 2 7\n' > "$OUT/broken.obj"
# The app's own exit code, recorded inside the X session: xvfb-run's exit code can be its own
# (it exits 5 when cleaning up its temporary directory fails).
timeout 120 "$XVFB" -a -s "-screen 0 1280x800x24" sh -c '"$0" "$@"; echo $? > "'"$OUT"'/b.rc"' \
  "$APP" "$OUT/broken.obj" --screenshot "$OUT/b.png" > "$OUT/b.log" 2>&1
rc=$(cat "$OUT/b.rc" 2>/dev/null || echo "none")
[ "$rc" = 1 ] || { cat "$OUT/b.log"; echo "a broken mesh file: exit $rc, not 1"; exit 1; }
grep -q "broken.obj" "$OUT/b.log" || { cat "$OUT/b.log"; echo "the file is not named"; exit 1; }
echo "mesh files open"
