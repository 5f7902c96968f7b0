#!/bin/sh
# improve_and_verify.sh CLI SERIES OUTDIR DELTA: reconstructs SERIES as a forest, decimates it to
# 20 % and improves it with the gap DELTA kept (exit 0: every object and the forest certified),
# then certifies the written OBJ again with `verify --delta` (every object PASS, forest PASS)
# and checks that the report says the quality rose and gives the contour deviation.
set -u
CLI=$1 SERIES=$2 OUT=$3 DELTA=$4
[ -e "$SERIES" ] || { echo "series absent: skipped"; exit 77; }
rm -rf "$OUT"
mkdir -p "$OUT"
"$CLI" -q improve "$SERIES" -o "$OUT/forest.obj" --delta "$DELTA" --decimate 0.2 > "$OUT/improve.log" 2>&1
status=$?
cat "$OUT/improve.log"
[ $status -eq 0 ] || { echo "improve exited $status"; exit 1; }
grep -q "^forest (delta $DELTA): PASS" "$OUT/improve.log" || { echo "improve's forest certificate did not pass"; exit 1; }
"$CLI" -q verify --delta "$DELTA" "$OUT/forest.obj" > "$OUT/verify.log" 2>&1 || { cat "$OUT/verify.log"; echo "verify of the improved forest failed"; exit 1; }
grep -q "^FAIL" "$OUT/verify.log" && { cat "$OUT/verify.log"; exit 1; }
grep -q '"contour_deviation"' "$OUT/forest.improve.json" || { echo "no contour deviation in the report"; exit 1; }
/usr/bin/python3 - "$OUT/forest.improve.json" <<'PY' || exit 1
import json, sys
r = json.load(open(sys.argv[1]))
for o in r["objects"]:
    b, a = o["quality_before"]["mean_min_angle_deg"], o["quality_after"]["mean_min_angle_deg"]
    if not (o["ok"] and a > b + 5 and o["triangles_after"] < 0.25 * o["triangles_before"]):
        sys.exit("%s: ok %s, mean min angle %.2f -> %.2f, triangles %d -> %d" % (o["object"], o["ok"], b, a, o["triangles_before"], o["triangles_after"]))
print("quality rose on all %d objects" % len(r["objects"]))
PY
echo "improved forest certified twice"
