#!/bin/sh
# repair_and_verify.sh CLI OUTDIR MESH...: each broken mesh must fail verify before repair and
# pass after (exit 0 from both repair and verify), its repair report must list actions, and a
# second repair of the result must find nothing to do (repair is idempotent on what it makes).
# Exit 77 (skipped) when the shared meshes are absent.
set -u
CLI=$1 OUT=$2
shift 2
[ -e "$1" ] || { echo "shared data absent: skipped"; exit 77; }
rm -rf "$OUT"
mkdir -p "$OUT"
for mesh in "$@"; do
  name=$(basename "$mesh" .mesh)
  if "$CLI" -q verify "$mesh" > /dev/null 2>&1; then echo "$mesh passes verify before repair: not a repair test"; exit 1; fi
  "$CLI" -q repair "$mesh" -o "$OUT/$name.obj" || { echo "repair of $mesh failed"; exit 1; }
  [ -s "$OUT/$name.repair.json" ] || { echo "no report for $mesh"; exit 1; }
  grep -q '"actions": \[$' "$OUT/$name.repair.json" || { echo "report of $mesh lists no action"; exit 1; }
  "$CLI" -q verify "$OUT/$name.obj" || { echo "repaired $mesh does not verify"; exit 1; }
  "$CLI" -q repair "$OUT/$name.obj" -o "$OUT/$name.again.obj" > "$OUT/$name.again.log" || { echo "second repair failed"; exit 1; }
  grep -q "nothing to do" "$OUT/$name.again.log" || { echo "second repair of $mesh changed something:"; cat "$OUT/$name.again.log"; exit 1; }
done
echo "all repaired meshes verify"
