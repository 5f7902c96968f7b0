#!/bin/sh
# simulation_chain.sh CLI SERIES OUTDIR BOX: issue 7's chain on a series: reconstruct as a
# forest, improve with the gap kept, wrap in its extracellular space inside BOX, tetrahedralize
# with tetgen. Checks: every step exits 0; the ECS file verifies; tetgen's regions hold the
# volumes their surfaces enclose and every boundary marker has faces; the .vtu reads back in VTK
# with its region and boundary_marker arrays (when Debian's python3-vtk is there).
set -u
CLI=$1 SERIES=$2 OUT=$3 BOX=$4
[ -e "$SERIES" ] || { echo "series absent: skipped"; exit 77; }
command -v tetgen > /dev/null 2>&1 || { echo "tetgen not installed: skipped"; exit 77; }
rm -rf "$OUT"
mkdir -p "$OUT"
"$CLI" -q improve "$SERIES" -o "$OUT/forest.obj" --delta 0.01 --decimate 0.2 > "$OUT/improve.log" 2>&1 || { cat "$OUT/improve.log"; echo "improve failed"; exit 1; }
"$CLI" -q ecs "$OUT/forest.obj" --box "$BOX" -o "$OUT/ecs.obj" || { echo "ecs failed"; exit 1; }
"$CLI" -q verify "$OUT/ecs.obj" > "$OUT/verify.log" || { cat "$OUT/verify.log"; echo "the ECS file does not verify"; exit 1; }
"$CLI" -q tetmesh "$OUT/forest.obj" --ecs --box "$BOX" -o "$OUT/tet" || { echo "tetmesh failed"; exit 1; }
for f in mesh.node mesh.ele mesh.face mesh.vtu mesh.smesh report.json; do
  [ -s "$OUT/tet/$f" ] || { echo "$f missing"; exit 1; }
done
/usr/bin/python3 - "$OUT/tet" <<'PY' || exit 1
import json, sys, os
d = sys.argv[1]
r = json.load(open(os.path.join(d, "report.json")))
for g in r["regions"]:
    if g["tetrahedra"] == 0 or abs(g["volume"] - g["surface_volume"]) > 1e-6 * max(1e-9, abs(g["surface_volume"])):
        sys.exit("region %s: %d tetrahedra, volume %g, surface %g" % (g["name"], g["tetrahedra"], g["volume"], g["surface_volume"]))
empty = [m["name"] for m in r["boundary_markers"] if m["faces"] == 0 and not m["name"].startswith("cut_")]
if empty:
    sys.exit("markers without faces: %s" % empty)
try:
    import vtk
except ImportError:
    print("no VTK in /usr/bin/python3: .vtu not read back")
    sys.exit(0)
rd = vtk.vtkXMLUnstructuredGridReader()
rd.SetFileName(os.path.join(d, "mesh.vtu"))
rd.Update()
g = rd.GetOutput()
cd = g.GetCellData()
if g.GetNumberOfCells() != r["tetrahedra"] + r["boundary_faces"] or not cd.GetArray("region") or not cd.GetArray("boundary_marker"):
    sys.exit("mesh.vtu: %d cells, arrays %s" % (g.GetNumberOfCells(), [cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())]))
print("%d regions, %d tetrahedra, %d boundary faces; mesh.vtu reads back" % (len(r["regions"]), r["tetrahedra"], r["boundary_faces"]))
PY
echo "chain passed"
