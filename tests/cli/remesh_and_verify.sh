#!/bin/sh
# remesh_and_verify.sh CLI SERIES OUTDIR: `ultramesh-cli remesh` on the bundled phantom's
# dendrite d01 (reconstructed first) with uniform CVT and with CGAL's isotropic remeshing: both
# exit 0 with a certified, manifold result (verify agrees), the report holds Table 3.1's columns,
# the same seed gives the same file byte for byte, another seed another file, kcvt runs and
# reports its segmentation, and an unknown method is refused with a message.
set -u
CLI=$1 SERIES=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT"
for m in uniform isotropic; do
  "$CLI" -q remesh "$SERIES" --objects '^d01$' --samples 3000 --method $m -o "$OUT/$m.obj" > "$OUT/$m.log" 2>&1 ||
    { cat "$OUT/$m.log"; echo "remesh --method $m failed"; exit 1; }
  "$CLI" -q verify "$OUT/$m.obj" > "$OUT/$m.verify" || { cat "$OUT/$m.verify"; echo "$m: the result does not verify"; exit 1; }
done
"$CLI" -q remesh "$SERIES" --objects '^d01$' --samples 3000 -o "$OUT/again.obj" > /dev/null 2>&1 || { echo "second run failed"; exit 1; }
cmp -s "$OUT/uniform.obj" "$OUT/again.obj" || { echo "the same seed gave another mesh"; exit 1; }
"$CLI" -q remesh "$SERIES" --objects '^d01$' --samples 3000 --seed 2 -o "$OUT/seed2.obj" > /dev/null 2>&1
cmp -s "$OUT/uniform.obj" "$OUT/seed2.obj" && { echo "another seed gave the same mesh"; exit 1; }
if "$CLI" -q remesh "$SERIES" --objects '^d01$' --method voronoi -o "$OUT/v.obj" > "$OUT/bad.log" 2>&1; then
  echo "--method voronoi was accepted"; exit 1
fi
grep -q "unknown remeshing method" "$OUT/bad.log" || { cat "$OUT/bad.log"; echo "no message for an unknown method"; exit 1; }
"$CLI" -q remesh "$SERIES" --objects '^d01$' --samples 3000 --method kcvt -o "$OUT/kcvt.obj" > "$OUT/kcvt.log" 2>&1
grep -q "regions" "$OUT/kcvt.log" || { cat "$OUT/kcvt.log"; echo "kcvt did not report its regions"; exit 1; }
/usr/bin/python3 - "$OUT/uniform.remesh.json" <<'PY' || exit 1
import json, sys
r = json.load(open(sys.argv[1]))
o = r["objects"][0]
for key in ("errors", "h_mean", "h_rms", "q_min", "q_mean", "min_angle_deg", "mean_min_angle_deg"):
    if key not in o:
        sys.exit("report without " + key)
if o["errors"] != 0 or o["vertices"] != 3000 or not o["certificate"]["ok"]:
    sys.exit("uniform d01: %d errors, %d vertices" % (o["errors"], o["vertices"]))
if not (o["h_mean"] < 2e-3 and o["q_mean"] > 0.85 and o["cvt"]["energy_final"] < o["cvt"]["energy_initial"]):
    sys.exit("uniform d01: H_mean %g, Q_ave %g" % (o["h_mean"], o["q_mean"]))
print("remesh passed: d01 %d triangles, H_mean %.2e, Q_ave %.3f, theta_min %.1f" % (o["triangles"], o["h_mean"], o["q_mean"], o["min_angle_deg"]))
PY
