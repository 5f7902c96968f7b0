#!/bin/sh
# gvd_cli.sh CLI SERIES OUTDIR: `ultramesh-cli gvd` on the bundled phantom reconstructed as a
# forest (curated and separated, delta 0.01): every object separated, one OBJ group per cell,
# PLY and VTK written with the two cells per facet, report.json with the octree's figures; the
# same input gives the same file; the 2-D GVD of a section; a shortest path on the GVD; an
# exploded view; bad input refused with a message.
set -u
CLI=$1 SERIES=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q reconstruct "$SERIES" --delta 0.01 --curate --separate --single-file -o "$OUT/forest" > "$OUT/forest.log" 2>&1 ||
  { cat "$OUT/forest.log"; echo "the forest did not reconstruct"; exit 1; }
F="$OUT/forest/phantom.obj"
"$CLI" -q gvd "$F" --max-depth 12 -o "$OUT/g/gvd.obj" --query 1.5,1.5,1.3 --query 50,50,50 > "$OUT/gvd.log" 2>&1 ||
  { cat "$OUT/gvd.log"; echo "gvd failed"; exit 1; }
grep -q "query 1.5,1.5,1.3: nearest object '.*', distance" "$OUT/gvd.log" || { cat "$OUT/gvd.log"; echo "no query answer"; exit 1; }
grep -q "query 50,50,50: outside" "$OUT/gvd.log" || { cat "$OUT/gvd.log"; echo "a point outside not said"; exit 1; }
grep -q "octree depth" "$OUT/gvd.log" || { cat "$OUT/gvd.log"; echo "no summary"; exit 1; }
"$CLI" -q gvd "$F" --max-depth 12 -o "$OUT/g2/gvd.obj" > /dev/null 2>&1 || { echo "second gvd failed"; exit 1; }
cmp -s "$OUT/g/gvd.obj" "$OUT/g2/gvd.obj" || { echo "the same input gave another GVD"; exit 1; }
for ext in ply vtk; do
  "$CLI" -q gvd "$F" --max-depth 12 -o "$OUT/g/gvd.$ext" > /dev/null 2>&1 || { echo "gvd -o .$ext failed"; exit 1; }
done
grep -q "property int inner" "$OUT/g/gvd.ply" || { echo "the PLY has no cell labels"; exit 1; }
grep -q "SCALARS outer int" "$OUT/g/gvd.vtk" || { echo "the VTK has no cell labels"; exit 1; }
"$CLI" -q gvd "$SERIES" --dim 2 --section 30 --max-depth 16 -o "$OUT/g2d/section30.obj" > "$OUT/g2d.log" 2>&1 ||
  { cat "$OUT/g2d.log"; echo "2-D gvd failed"; exit 1; }
if "$CLI" -q gvd "$SERIES" --dim 2 -o "$OUT/bad/x.obj" > "$OUT/bad1.log" 2>&1; then echo "--dim 2 without --section accepted"; exit 1; fi
grep -q "section" "$OUT/bad1.log" || { cat "$OUT/bad1.log"; echo "no message for --dim 2 without --section"; exit 1; }
"$CLI" -q reconstruct "$SERIES" --objects '^d01$' -o "$OUT/one" > /dev/null 2>&1
if "$CLI" -q gvd "$OUT/one/d01.obj" -o "$OUT/bad/y.obj" > "$OUT/bad2.log" 2>&1; then echo "one object accepted"; exit 1; fi
grep -q "at least two objects" "$OUT/bad2.log" || { cat "$OUT/bad2.log"; echo "no message for a single object"; exit 1; }
"$CLI" -q path "$OUT/g/gvd.obj" --from 0.4,0.4,0.5 --to 2.6,2.6,2.2 -o "$OUT/path.csv" > "$OUT/path.log" 2>&1 ||
  { cat "$OUT/path.log"; echo "path failed"; exit 1; }
"$CLI" -q explode "$F" --anchor d01 --lambda 0.5 --max-depth 10 -o "$OUT/exploded.obj" > "$OUT/explode.log" 2>&1 ||
  { cat "$OUT/explode.log"; echo "explode failed"; exit 1; }
# Rings 0.5 apart push some objects into their neighbours (meshcheck finds 931 triangle pairs):
# said; 2 apart they are clear.
grep -q "warning: after the explosion [0-9]* pair(s) of objects intersect" "$OUT/explode.log" ||
  { cat "$OUT/explode.log"; echo "intersections after the explosion not said"; exit 1; }
"$CLI" -q explode "$F" --anchor d01 --lambda 2 --max-depth 10 -o "$OUT/exploded2.obj" > "$OUT/explode2.log" 2>&1 ||
  { cat "$OUT/explode2.log"; echo "explode --lambda 2 failed"; exit 1; }
grep -q "do not intersect one another" "$OUT/explode2.log" || { cat "$OUT/explode2.log"; echo "no all-clear"; exit 1; }
/usr/bin/python3 - "$OUT" <<'PY' || exit 1
import json, math, sys
out = sys.argv[1]
r = json.load(open(out + "/g/report.json"))
o = r["octree"]
if not r["separated"] or r["unresolved_leaves"] or r["unseparated_leaves"]:
    sys.exit("not separated: %s" % json.dumps(r, indent=1)[:600])
if len(r["objects"]) != 10 or any(not x["neighbours"] for x in r["objects"]):
    sys.exit("an object without neighbours")
if not (o["depth_reached"] >= 8 and o["leaves"] * 1000 < o["uniform_grid_cells_at_finest_leaf"]):
    sys.exit("octree: %s" % o)
groups = [l.split()[1] for l in open(out + "/g/gvd.obj") if l.startswith("o ")]
if len(groups) != 10 or "d01" not in groups:
    sys.exit("OBJ groups: %s" % groups)
pts = [tuple(map(float, l.split(","))) for l in open(out + "/path.csv").readlines()[1:]]
length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
if len(pts) < 3 or length < math.dist(pts[0], pts[-1]) - 1e-9:
    sys.exit("path of %d points, length %g" % (len(pts), length))
def centroids(path):
    c, name = {}, None
    vs = []
    for l in open(path):
        if l.startswith("v "):
            vs.append(tuple(map(float, l.split()[1:4])))
        elif l.startswith("o "):
            name = l.split()[1]
        elif l.startswith("f ") and name:
            i = [int(t.split("/")[0]) - 1 for t in l.split()[1:4]]
            s = c.setdefault(name, [0, 0, 0, 0])
            for k in range(3):
                s[k] += sum(vs[j][k] for j in i) / 3
            s[3] += 1
    return {k: tuple(v[i] / v[3] for i in range(3)) for k, v in c.items()}
before, after = centroids(out + "/forest/phantom.obj"), centroids(out + "/exploded.obj")
if math.dist(before["d01"], after["d01"]) > 1e-9:
    sys.exit("the anchor moved")
moved = [k for k in before if k != "d01" and math.dist(before[k], after[k]) > 0.2]
if len(moved) < 8:
    sys.exit("only %d objects moved" % len(moved))
print("gvd passed: depth %d, %d leaves, %.1f MB, %d facets, %.2f s; path of %d points; %d objects exploded"
      % (o["depth_reached"], o["leaves"], o["memory_bytes"] / 2**20, r["gvd"]["facets"], r["wall_seconds"], len(pts), len(moved)))
PY
