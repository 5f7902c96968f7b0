#!/bin/sh
# blocks_memory.sh CLI OUTDIR: reconstruction in blocks keeps its peak memory as the series grows.
# Phantoms of 50 and 400 sections (the objects run through all of them, so the longest object
# is 8 times longer) are reconstructed, separated, certified and written in blocks of 16 slabs;
# the longer run's peak must stay within 30 % of the shorter's (objects merged, certified and
# written piece by piece; when they were welded whole the peak grew 2.2-fold).
set -u
CLI=$1 OUT=$2
rm -rf "$OUT" && mkdir -p "$OUT"
peak() { sed -n 's/.*"peak_memory_bytes": *\([0-9]*\).*/\1/p' "$1/report.json" | head -1; }
for n in 50 400; do
  "$CLI" -q phantom -o "$OUT/p$n" --sections $n --axons 8 --field 3 --overlap-pairs 4 > /dev/null || { echo "FAIL: phantom $n"; exit 1; }
  "$CLI" -q reconstruct "$OUT/p$n/phantom.ser" -o "$OUT/r$n" --curate --separate --delta 0.01 --block-slabs 16 \
    > "$OUT/r$n.log" 2>&1 || { tail "$OUT/r$n.log"; echo "FAIL: reconstruct $n sections in blocks"; exit 1; }
  grep -q "^forest (delta 0.01): PASS" "$OUT/r$n.log" && grep -q " 0 failed;" "$OUT/r$n.log" ||
    { tail "$OUT/r$n.log"; echo "FAIL: $n sections not certified"; exit 1; }
done
p50=$(peak "$OUT/r50") p400=$(peak "$OUT/r400")
echo "peak memory in blocks of 16: 50 sections $p50 bytes, 400 sections $p400 bytes"
[ -n "$p50" ] && [ -n "$p400" ] && [ $((p400 * 10)) -le $((p50 * 13)) ] || { echo "FAIL: peak grows with the series"; exit 1; }
# The merged surfaces certify by themselves too (the verify command, whole meshes).
"$CLI" -q verify "$OUT/r400"/*.obj > "$OUT/verify.log" 2>&1 || { tail "$OUT/verify.log"; echo "FAIL: verify"; exit 1; }
echo "memory flat in blocks"
