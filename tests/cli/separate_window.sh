#!/bin/sh
# separate_window.sh CLI SERIES OUTDIR: on a real window, curate + tile leaves intersections
# between objects; curate + tile + separate must leave far fewer (at most a tenth) and every
# object must still certify on its own (closed, manifold, outward, contours reproduced).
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
echo "intersecting object pairs: $before before separation, $after after"
grep -q " 0 failed;" "$OUT/sep.log" || { echo "an object no longer certifies"; exit 1; }
[ -n "$before" ] && [ -n "$after" ] && [ "$before" -gt 10 ] && [ $((after * 10)) -le "$before" ] && echo "separation works"
