#!/bin/sh
# separate_window.sh CLI SERIES OUTDIR: on a real window, curate + tile leaves intersections
# between objects; curate + tile + separate must leave none and no pair closer than delta: the
# forest certifies (43 of 358 pairs were below delta before held triangles were refined to the
# full gap, and 1 before pairs across section planes were), and every object must still certify
# on its own (closed, manifold, outward, contours reproduced).
set -u
CLI=$1 SERIES=$2 OUT=$3
[ -e "$SERIES" ] || { echo "shared data absent: skipped"; exit 77; }
rm -rf "$OUT" && mkdir -p "$OUT"
W="--window 8,4,10,6 --sections 50:80 --curate --delta 0.01 --single-file"
"$CLI" -q reconstruct "$SERIES" -o "$OUT/plain" $W > "$OUT/plain.log" 2>&1
"$CLI" -q reconstruct "$SERIES" -o "$OUT/sep" $W --separate > "$OUT/sep.log" 2>&1
cat "$OUT/plain.log" "$OUT/sep.log"
before=$(sed -n 's/.* neighbouring pairs, \([0-9]*\) intersecting.*/\1/p' "$OUT/plain.log")
after=$(sed -n 's/.* neighbouring pairs, \([0-9]*\) intersecting.*/\1/p' "$OUT/sep.log")
pairs=$(sed -n 's/.* objects, \([0-9]*\) neighbouring pairs.*/\1/p' "$OUT/sep.log")
close=$(sed -n 's/.* intersecting ([0-9]* triangle pairs), \([0-9]*\) closer than delta.*/\1/p' "$OUT/sep.log")
echo "intersecting object pairs: $before before separation, $after after; $close of $pairs pairs closer than delta"
[ "$close" = 0 ] && grep -q "^forest (delta 0.01): PASS" "$OUT/sep.log" || { echo "pairs closer than delta remain"; exit 1; }
grep -q " 0 failed;" "$OUT/sep.log" || { echo "an object no longer certifies"; exit 1; }
[ -n "$before" ] && [ -n "$after" ] && [ "$before" -gt 10 ] && [ "$after" -eq 0 ] && echo "separation works"
