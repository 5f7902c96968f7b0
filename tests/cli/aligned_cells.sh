#!/bin/sh
# aligned_cells.sh CLI PYTHON SERIES OUTDIR: `ultramesh-cli aligned-cells` on four neurites of the
# bundled phantom reconstructed as a forest (curated and separated, delta 0.01): the .vtu is read
# back by VTK (polyhedra, cell data, object names) and checked from its own faces (each cell
# closed and convex, the volumes tile the box); the report says what it found and the exit code
# agrees with it; the same input gives the same file; TetGen's count for the same box is in the
# report; .obj output; bad input refused with a message.
set -u
CLI=$1 PY=$2 SERIES=$3 OUT=$4
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q reconstruct "$SERIES" --delta 0.01 --curate --separate --single-file -o "$OUT/forest" > "$OUT/forest.log" 2>&1 ||
  { cat "$OUT/forest.log"; echo "the forest did not reconstruct"; exit 1; }
F="$OUT/forest/phantom.obj"
SEL='^(d01|a01|a02|a03)$'
"$CLI" -q aligned-cells "$F" --objects "$SEL" -o "$OUT/c/cells.vtu" --compare-tetgen > "$OUT/cells.log" 2>&1
status=$?
[ $status -le 1 ] || { cat "$OUT/cells.log"; echo "aligned-cells failed (exit $status)"; exit 1; }
grep -q "aligned cells from [0-9]* Voronoi cells" "$OUT/cells.log" || { cat "$OUT/cells.log"; echo "no summary"; exit 1; }
grep -q "TetGen" "$OUT/cells.log" || { cat "$OUT/cells.log"; echo "no TetGen comparison said"; exit 1; }
"$PY" - "$OUT/c/cells.vtu" "$OUT/c/cells.cells.json" $status <<'EOF' || exit 1
import json, sys, collections
import vtk
path, report_path, status = sys.argv[1], sys.argv[2], int(sys.argv[3])
r = json.load(open(report_path))
for key in ("cells", "voronoi_cells", "sites", "gvd_cuts", "aligned", "sphericity", "volume", "tetgen", "times"):
    assert key in r, "report has no " + key
assert r["gvd"]["separated"], "the GVD of the separated forest is not separated"
assert r["cells"] > r["voronoi_cells"] > 1000, (r["cells"], r["voronoi_cells"])
assert (status == 0) == r["aligned"], "exit %d but aligned %s" % (status, r["aligned"])
assert r["cells_meeting_other_objects"] == 0, r["cells_meeting_other_objects"]
# Property 2 holds for all but a few cells (said in the report, never hidden).
assert r["cells_with_several_boundary_pieces"] < 0.002 * r["cells"], r["cells_with_several_boundary_pieces"]
assert abs(r["volume"]["relative_difference"]) < 1e-9, r["volume"]
t = r["tetgen"][0]
assert t["ran"] and t["tetrahedra"] > r["cells"], t
reader = vtk.vtkXMLUnstructuredGridReader()
reader.SetFileName(path)
reader.Update()
g = reader.GetOutput()
assert g.GetNumberOfCells() == r["cells"], (g.GetNumberOfCells(), r["cells"])
assert all(g.GetCellType(i) == vtk.VTK_POLYHEDRON for i in range(0, g.GetNumberOfCells(), 97))
names = g.GetFieldData().GetAbstractArray("object_names")
assert sorted(names.GetValue(i) for i in range(names.GetNumberOfValues())) == ["a01", "a02", "a03", "d01"]
cd = g.GetCellData()
for a in ("object", "site", "volume", "sphericity", "boundary_pieces", "other_objects"):
    assert cd.GetArray(a) is not None, "no cell array " + a
# Each cell from its faces alone: closed (every edge once each way), convex (its points on the
# inner side of every face of some area), the divergence volume positive; the sum is the box's.
def sub(a, b): return (a[0] - b[0], a[1] - b[1], a[2] - b[2])
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
box = r["box"]
side = max(box[3] - box[0], box[4] - box[1], box[5] - box[2])
total, bad = 0.0, 0
for i in range(g.GetNumberOfCells()):
    c = g.GetCell(i)
    pts = {}
    ids = c.GetPointIds()
    for k in range(ids.GetNumberOfIds()):
        pts[ids.GetId(k)] = c.GetPoints().GetPoint(k)
    faces = [[c.GetFace(k).GetPointId(j) for j in range(c.GetFace(k).GetNumberOfPoints())] for k in range(c.GetNumberOfFaces())]
    edges = collections.Counter((f[j], f[(j + 1) % len(f)]) for f in faces for j in range(len(f)))
    closed = all(n == 1 and edges[(b, a)] == 1 for (a, b), n in edges.items())
    volume, area, normals = 0.0, 0.0, []
    for f in faces:
        n = (0.0, 0.0, 0.0)
        for j in range(len(f)):
            n = tuple(x + y for x, y in zip(n, cross(pts[f[j]], pts[f[(j + 1) % len(f)]])))
        normals.append((n, f))
        area += 0.5 * dot(n, n) ** 0.5
        for j in range(1, len(f) - 1):
            volume += dot(pts[f[0]], cross(pts[f[j]], pts[f[j + 1]])) / 6.0
    convex = True
    for n, f in normals:
        length = dot(n, n) ** 0.5
        if 0.5 * length <= 1e-10 * area:
            continue
        u = tuple(x / length for x in n)
        d = dot(u, pts[f[0]])
        convex = convex and all(dot(u, p) - d <= 1e-7 * side for p in pts.values())
    bad += not (closed and convex and volume > 0)
    total += volume
assert bad == 0, "%d cells are not closed, convex and outward" % bad
box_volume = (box[3] - box[0]) * (box[4] - box[1]) * (box[5] - box[2])
assert abs(total - box_volume) < 1e-9 * box_volume, (total, box_volume)
print("vtu checked: %d cells, %d Voronoi cells, TetGen %d tetrahedra" % (r["cells"], r["voronoi_cells"], t["tetrahedra"]))
EOF
"$CLI" -q aligned-cells "$F" --objects "$SEL" -o "$OUT/c2/cells.vtu" --threads 1 > /dev/null 2>&1
cmp -s "$OUT/c/cells.vtu" "$OUT/c2/cells.vtu" || { echo "the same input gave other cells (2 threads vs 1)"; exit 1; }
"$CLI" -q aligned-cells "$F" --objects '^(d01|a01)$' -o "$OUT/c/cells.obj" > /dev/null 2>&1
grep -q "^o cell_0_" "$OUT/c/cells.obj" || { echo "the OBJ has no cell groups"; exit 1; }
if "$CLI" -q aligned-cells "$F" --objects "$SEL" -o "$OUT/bad/cells.ply" > "$OUT/bad1.log" 2>&1; then echo ".ply accepted"; exit 1; fi
grep -q "vtu or .obj" "$OUT/bad1.log" || { cat "$OUT/bad1.log"; echo "no message for a bad extension"; exit 1; }
if "$CLI" -q aligned-cells "$F" --objects "$SEL" --box 50,50,50,51,51,51 -o "$OUT/bad/far.vtu" > "$OUT/bad2.log" 2>&1; then
  echo "a box without the GVD accepted"; exit 1
fi
grep -q "no vertex of the GVD" "$OUT/bad2.log" || { cat "$OUT/bad2.log"; echo "no message for a far box"; exit 1; }
echo "aligned cells passed"
