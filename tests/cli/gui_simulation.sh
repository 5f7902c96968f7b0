#!/bin/sh
# gui_simulation.sh XVFB_RUN APP CLI SERIES OUTDIR BOX: the app's simulation chain (--forest D,
# --improve, Surfaces > Extracellular space, File > Export extracellular space, Surfaces >
# Tetrahedral mesh, Surfaces > Mesh quality's CSV) gives what the CLI's chain gives on the same
# surfaces: the app's exported forest is fed to `ultramesh-cli quality/ecs/tetmesh`, and the
# quality table, the ECS (triangles, volume, certified) and the tetrahedra per region agree.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5 BOX=$6
command -v tetgen > /dev/null 2>&1 || { echo "tetgen not installed: skipped"; exit 77; }
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --improve 0.2:0.01 --ecs "$BOX" \
  --ecs-export "$OUT/app_ecs.obj" --tetmesh "$OUT/app_tet" --radius-edge 0 --export "$OUT/app" --export-format obj1 \
  --quality-csv "$OUT/app_quality.csv" --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep "^Extracellular space: .* certified" "$OUT/app.log" || { echo "the app built no certified ECS"; cat "$OUT/app.log"; exit 1; }
grep "^Tetrahedral mesh: " "$OUT/app.log" || { echo "the app made no tetrahedral mesh"; cat "$OUT/app.log"; exit 1; }
forest=$(ls "$OUT"/app/*.obj | head -1)
"$CLI" -q quality --json "$forest" > "$OUT/cli_quality.json" || { echo "cli quality failed"; exit 1; }
"$CLI" -q ecs "$forest" --box "$BOX" -o "$OUT/cli_ecs.obj" > "$OUT/cli_ecs.log" || { cat "$OUT/cli_ecs.log"; echo "cli ecs failed"; exit 1; }
"$CLI" -q verify "$OUT/app_ecs.obj" > "$OUT/verify.log" || { cat "$OUT/verify.log"; echo "the app's ECS file does not verify"; exit 1; }
"$CLI" -q tetmesh "$forest" --ecs --box "$BOX" --radius-edge 0 -o "$OUT/cli_tet" > "$OUT/cli_tet.log" || { cat "$OUT/cli_tet.log"; echo "cli tetmesh failed"; exit 1; }
/usr/bin/python3 - "$OUT" <<'PY' || exit 1
import csv, json, os, sys
d = sys.argv[1]
app = {r["object"]: r for r in csv.DictReader(open(os.path.join(d, "app_quality.csv")))}
cli = {r["object"]: r for r in json.load(open(os.path.join(d, "cli_quality.json")))}
if sorted(app) != sorted(cli):
    sys.exit("quality objects differ: %s vs %s" % (sorted(app), sorted(cli)))
for name, c in cli.items():
    a = app[name]
    if int(a["triangles"]) != c["triangles"]:
        sys.exit("%s: %s triangles in the app, %d in the CLI" % (name, a["triangles"], c["triangles"]))
    for key in ("min_angle_deg", "mean_min_angle_deg", "max_angle_deg", "q_min", "q_mean", "ratio_median", "ratio_max"):
        if abs(float(a[key]) - c[key]) > 1e-9 * max(1.0, abs(c[key])):
            sys.exit("%s: %s %s in the app, %r in the CLI" % (name, key, a[key], c[key]))
ea = json.load(open(os.path.join(d, "app_ecs.ecs.json")))
ec = json.load(open(os.path.join(d, "cli_ecs.ecs.json")))
if not ea["ok"] or not ea["ecs"]["ok"]:
    sys.exit("the app's ECS is not certified")
for key in ("ecs_volume", "box_volume", "objects_volume"):
    if ea[key] != ec[key]:
        sys.exit("ECS %s: app %r, CLI %r" % (key, ea[key], ec[key]))
for key in ("triangles", "area", "components"):
    if ea["ecs"][key] != ec["ecs"][key]:
        sys.exit("ECS %s: app %r, CLI %r" % (key, ea["ecs"][key], ec["ecs"][key]))
if len(ea["regions"]) != len(ec["regions"]) or len(ea["clipped_objects"]) != len(ec["clipped_objects"]):
    sys.exit("ECS regions or clipped objects differ")
ta = json.load(open(os.path.join(d, "app_tet", "report.json")))
tc = json.load(open(os.path.join(d, "cli_tet", "report.json")))
ra = {r["name"]: r["tetrahedra"] for r in ta["regions"]}
rc = {r["name"]: r["tetrahedra"] for r in tc["regions"]}
if ra != rc:
    sys.exit("tetrahedra per region: app %s, CLI %s" % (ra, rc))
print("app = CLI: quality of %d surfaces, the ECS, %d tetrahedra in %d regions" % (len(cli), ta["tetrahedra"], len(ra)))
PY
