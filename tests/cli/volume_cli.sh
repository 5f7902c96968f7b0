#!/bin/sh
# volume_cli.sh CLI SERIES OUTDIR: `ultramesh-cli sdf` of two objects of the bundled phantom
# (reconstructed), the HDF5 layout as h5ls/h5dump and h5py read it, `isosurface` at 0 certified
# and within a sample of the source mesh, the same volume from the same input, `spectrum` and
# `contour-tree` files, and bad input refused with a message naming the file.
set -u
CLI=$1 SERIES=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q reconstruct "$SERIES" --objects '^(m01|a01)$' --single-file -o "$OUT/rec" > "$OUT/rec.log" 2>&1 ||
  { cat "$OUT/rec.log"; echo "reconstruct failed"; exit 1; }
M="$OUT/rec/phantom.obj"
"$CLI" -q sdf "$M" --spacing 0.03 -o "$OUT/v.h5" > "$OUT/sdf.log" 2>&1 || { cat "$OUT/sdf.log"; echo "sdf failed"; exit 1; }
grep -q "2 objects" "$OUT/sdf.log" || { cat "$OUT/sdf.log"; echo "no summary"; exit 1; }
"$CLI" -q sdf "$M" --spacing 0.03 -o "$OUT/v2.h5" > /dev/null 2>&1 || { echo "second sdf failed"; exit 1; }
if command -v h5dump > /dev/null; then
  h5ls "$OUT/v.h5" | grep -q "^distance .*Dataset" || { h5ls "$OUT/v.h5"; echo "h5ls: no /distance"; exit 1; }
  h5ls "$OUT/v.h5" | grep -q "^labels .*Dataset" || { h5ls "$OUT/v.h5"; echo "h5ls: no /labels"; exit 1; }
  h5dump -a /format "$OUT/v.h5" | grep -q '"ultramesh-volume"' || { echo "h5dump: no format attribute"; exit 1; }
  h5dump -p -H -d /distance "$OUT/v.h5" | grep -q "DEFLATE" || { echo "h5dump: /distance not compressed"; exit 1; }
  # The same input gives the same samples (the files differ only in the command attribute).
  h5dump -d /distance "$OUT/v.h5" | tail -n +3 > "$OUT/d1.txt"
  h5dump -d /distance "$OUT/v2.h5" | tail -n +3 > "$OUT/d2.txt"
  cmp -s "$OUT/d1.txt" "$OUT/d2.txt" || { echo "the same input gave another volume"; exit 1; }
else
  echo "h5dump not installed (Debian's hdf5-tools): layout checks skipped"
fi
if /usr/bin/python3 -c "import h5py" 2> /dev/null; then
  /usr/bin/python3 - "$OUT/v.h5" "$OUT/v.sdf.json" <<'PY' || exit 1
import json, sys
import h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
d, lab = f["distance"], f["labels"]
rep = json.load(open(sys.argv[2]))
nx, ny, nz = rep["grid"]["dims"]
if d.shape != (nz, ny, nx) or lab.shape != d.shape or d.dtype != np.float32:
    sys.exit("shape %s / %s, dtype %s, report %s" % (d.shape, lab.shape, d.dtype, rep["grid"]["dims"]))
if list(f.attrs["spacing"]) != [0.03] * 3 or f.attrs["units"] != "microns" or f.attrs["version"] != 1:
    sys.exit("attributes %s" % dict(f.attrs))
names = [n.decode() if isinstance(n, bytes) else n for n in lab.attrs["names"]]
if names != ["a01", "m01"] and names != ["m01", "a01"]:
    sys.exit("label names %s" % names)
a = d[...]
if not (a.min() < 0 < a.max()) or set(np.unique(lab[...])) - {0, 1}:
    sys.exit("range %g..%g, labels %s" % (a.min(), a.max(), np.unique(lab[...])))
PY
fi
"$CLI" -q isosurface "$OUT/v.h5" --value 0 -o "$OUT/iso.obj" --compare "$M" > "$OUT/iso.log" 2>&1 ||
  { cat "$OUT/iso.log"; echo "isosurface failed or did not certify"; exit 1; }
grep -q "^PASS certificate" "$OUT/iso.log" || { cat "$OUT/iso.log"; echo "no PASS"; exit 1; }
"$CLI" -q verify "$M" --json > "$OUT/verify.json" 2> /dev/null || { echo "the source mesh does not certify"; exit 1; }
/usr/bin/python3 - "$OUT/iso.isosurface.json" "$OUT/verify.json" <<'PY' || exit 1
import json, sys
r = json.load(open(sys.argv[1]))
pieces = sum(o["components"] for o in json.load(open(sys.argv[2])))  # one isosurface component per piece
if not r["certificate"]["ok"] or r["components"] != pieces or r["capped_triangles"] != 0:
    sys.exit("isosurface report: %s" % json.dumps(r)[:800])
if not r["hausdorff_to_mesh"] < 0.03:
    sys.exit("Hausdorff distance %g is more than a sample" % r["hausdorff_to_mesh"])
PY
"$CLI" -q spectrum "$OUT/v.h5" --samples 33 -o "$OUT/spectrum.csv" > "$OUT/spec.log" 2>&1 ||
  { cat "$OUT/spec.log"; echo "spectrum failed"; exit 1; }
[ "$(wc -l < "$OUT/spectrum.csv")" -eq 34 ] || { echo "spectrum.csv has $(wc -l < "$OUT/spectrum.csv") lines"; exit 1; }
head -1 "$OUT/spectrum.csv" | grep -q "^value,area,volume_below,gradient_integral$" || { echo "spectrum header"; exit 1; }
"$CLI" -q contour-tree "$OUT/v.h5" -o "$OUT/tree.json" > "$OUT/ct.log" 2>&1 || { cat "$OUT/ct.log"; echo "contour-tree failed"; exit 1; }
/usr/bin/python3 - "$OUT/tree.json" <<'PY' || exit 1
import json, sys
t = json.load(open(sys.argv[1]))
c = t["counts"]
# Two objects: two minima inside them (at least), one tree.
if c["minima"] < 2 or c["nodes"] != c["arcs"] + 1 or len(t["nodes"]) != c["nodes"]:
    sys.exit("contour tree counts %s" % c)
PY
echo "not a volume" > "$OUT/text.h5"
if "$CLI" -q isosurface "$OUT/text.h5" -o "$OUT/x.obj" > "$OUT/bad.log" 2>&1; then echo "a text file was accepted"; exit 1; fi
grep -q "text.h5: not an HDF5 file" "$OUT/bad.log" || { cat "$OUT/bad.log"; echo "no message naming the file"; exit 1; }
if "$CLI" -q sdf "$M" --spacing 0 -o "$OUT/x.h5" > "$OUT/bad2.log" 2>&1; then echo "spacing 0 accepted"; exit 1; fi
grep -q "spacing" "$OUT/bad2.log" || { cat "$OUT/bad2.log"; echo "no message for spacing 0"; exit 1; }
echo "volume cli passed"
