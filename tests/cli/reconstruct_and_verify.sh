#!/bin/sh
# Reconstructs every object of a real series and re-verifies what was written, as a user would:
#   reconstruct_and_verify.sh CLI SERIES OUTDIR [extra reconstruct options]
# Passes when reconstruct certifies every object (closed, manifold, outward, no
# self-intersections, contours reproduced: exit 0) and `verify --series` on the written OBJ
# agrees. Exit 77 (skipped) when the shared data is absent.
set -u
CLI=$1 SERIES=$2 OUT=$3
shift 3
if [ ! -e "$SERIES" ]; then
  echo "skipped: shared data not found at $SERIES"
  exit 77
fi
rm -rf "$OUT"
"$CLI" -q reconstruct "$SERIES" -o "$OUT" --single-file "$@" || { echo "reconstruct: not every object certified (exit $?)"; exit 1; }
for mesh in "$OUT"/*.obj; do
  [ -e "$mesh" ] || { echo "no mesh written"; exit 1; }
  "$CLI" -q verify "$mesh" --series "$SERIES" "$@" > "$OUT/verify.txt" 2>&1
  rc=$?
  tail -1 "$OUT/verify.txt"
  if [ $rc -ne 0 ]; then grep -m5 "FAIL\|problem" "$OUT/verify.txt"; exit 1; fi
done
echo "all objects certified and re-verified"
