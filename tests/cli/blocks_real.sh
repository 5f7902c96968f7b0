#!/bin/sh
# blocks_real.sh CLI SERIES OUTDIR: issue 11's "done when" on a real series. The whole series in
# blocks of 16 slabs (read one section at a time) is certified, has every object's triangles of
# the whole-series run, peaks at well under half its memory, and two MPI ranks (when mpirun is
# there) write the same files byte for byte.
set -u
CLI=$1 SERIES=$2 OUT=$3
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
HERE=$(dirname "$0")
rm -rf "$OUT" && mkdir -p "$OUT"
F="--curate --separate --delta 0.01"
peak() { sed -n 's/.*"peak_memory_bytes": *\([0-9]*\).*/\1/p' "$1/report.json" | head -1; }

"$CLI" -q reconstruct "$SERIES" -o "$OUT/whole" $F > "$OUT/whole.log" 2>&1 || { tail "$OUT/whole.log"; echo "FAIL: whole-series run"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/blocks" $F --block-slabs 16 > "$OUT/blocks.log" 2>&1 || { tail "$OUT/blocks.log"; echo "FAIL: run in blocks"; exit 1; }
grep -v "^note: renamed" "$OUT/blocks.log" | grep -v "^warning: separation" | tail -3
grep -q "^forest (delta 0.01): PASS" "$OUT/blocks.log" || { echo "FAIL: blocked forest not certified"; exit 1; }
grep -q " 0 failed;" "$OUT/blocks.log" || { echo "FAIL: an object is not certified"; exit 1; }
grep -q '"boundary_mismatches": \[\]' "$OUT/blocks/report.json" || { echo "FAIL: blocks disagree at a boundary"; exit 1; }
"$PY" "$HERE/same_triangles.py" "$OUT/whole" "$OUT/blocks" || exit 1
pw=$(peak "$OUT/whole") pb=$(peak "$OUT/blocks")
echo "peak memory: whole $pw bytes, blocks $pb bytes"
[ -n "$pw" ] && [ -n "$pb" ] && [ $((pb * 2)) -lt "$pw" ] || { echo "FAIL: blocks do not need less than half the memory"; exit 1; }

if command -v mpirun > /dev/null 2>&1; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  mpirun -n 2 "$CLI" -q reconstruct "$SERIES" -o "$OUT/mpi" $F --block-slabs 16 --mpi --threads 1 > "$OUT/mpi.log" 2>&1 || { tail "$OUT/mpi.log"; echo "FAIL: mpirun"; exit 1; }
  for f in "$OUT/blocks"/*.obj "$OUT/blocks/certificate.json" "$OUT/blocks/curation.csv" "$OUT/blocks/report.csv"; do
    cmp -s "$f" "$OUT/mpi/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs under MPI"; exit 1; }
  done
  echo "mpi: 2 ranks give the single-process files"
else
  echo "mpirun absent: MPI part skipped"
fi
echo "real series in blocks agrees"
