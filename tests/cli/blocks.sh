#!/bin/sh
# blocks.sh CLI SERIES OUTDIR: reconstruction in blocks of slabs (issue 11) gives one result
# however it is run: in one go, killed (kill -9) and resumed, in two batches (--blocks A:B), on
# one thread, and as several MPI ranks (when mpirun is there). Meshes and certificate.json are
# compared byte for byte; the blocked forest must certify like the whole-series one.
set -u
CLI=$1 SERIES=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT"
F="--curate --separate --delta 0.01 --block-slabs 3"
same() {  # same DIR_A DIR_B: every mesh and the certificate identical
  for f in "$1"/*.obj "$1"/certificate.json; do
    cmp -s "$f" "$2/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs between $1 and $2"; exit 1; }
  done
  n=$(ls "$1"/*.obj | wc -l)
  [ "$n" -gt 5 ] || { echo "FAIL: only $n meshes in $1"; exit 1; }
}

"$CLI" -q reconstruct "$SERIES" -o "$OUT/once" $F > "$OUT/once.log" 2>&1 || { cat "$OUT/once.log"; echo "FAIL: one-shot run"; exit 1; }
cat "$OUT/once.log"
grep -q "^forest (delta 0.01): PASS" "$OUT/once.log" || { echo "FAIL: blocked forest not certified"; exit 1; }
grep -q " 0 failed;" "$OUT/once.log" || { echo "FAIL: an object is not certified"; exit 1; }
grep -q '"boundary_mismatches": \[\]' "$OUT/once/report.json" || { echo "FAIL: blocks disagree at a boundary"; exit 1; }

# The whole series at once: the same verdict and the same triangles per object (report.csv).
"$CLI" -q reconstruct "$SERIES" -o "$OUT/whole" --curate --separate --delta 0.01 > "$OUT/whole.log" 2>&1
grep -q "^forest (delta 0.01): PASS" "$OUT/whole.log" || { echo "FAIL: whole-series forest"; exit 1; }
cut -d, -f1,4 "$OUT/whole/report.csv" > "$OUT/whole.tri"
cut -d, -f1,4 "$OUT/once/report.csv" > "$OUT/once.tri"
cmp -s "$OUT/whole.tri" "$OUT/once.tri" || { diff "$OUT/whole.tri" "$OUT/once.tri" | head; echo "FAIL: triangle counts differ from the whole-series run"; exit 1; }

# Killed after its first blocks, then resumed.
"$CLI" -q reconstruct "$SERIES" -o "$OUT/killed" $F > "$OUT/killed1.log" 2>&1 &
pid=$!
i=0
while [ "$(ls "$OUT/killed/blocks/"*.bin 2>/dev/null | wc -l)" -lt 2 ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i + 1)); done
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
kept=$(ls "$OUT/killed/blocks/"*.bin 2>/dev/null | wc -l)
"$CLI" -q reconstruct "$SERIES" -o "$OUT/killed" $F > "$OUT/killed2.log" 2>&1 || { cat "$OUT/killed2.log"; echo "FAIL: resumed run"; exit 1; }
echo "killed with $kept block(s) on disk; resumed: $(grep '^blocks:' "$OUT/killed2.log")"
same "$OUT/once" "$OUT/killed"
ls "$OUT/killed/blocks/" | grep -q '\.part$' && { echo "FAIL: a partial block file was left"; exit 1; }

# Two batches, as an array job would run them.
"$CLI" -q reconstruct "$SERIES" -o "$OUT/batches" $F --blocks 0:4 > "$OUT/b1.log" 2>&1
grep -q "still to compute" "$OUT/b1.log" || { cat "$OUT/b1.log"; echo "FAIL: first batch did not stop"; exit 1; }
ls "$OUT/batches"/*.obj > /dev/null 2>&1 && { echo "FAIL: meshes written before every block was done"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/batches" $F --blocks 5:1000 > "$OUT/b2.log" 2>&1 || { cat "$OUT/b2.log"; exit 1; }
same "$OUT/once" "$OUT/batches"

# An array job's tasks (--blocks I/N), then the merge.
"$CLI" -q reconstruct "$SERIES" -o "$OUT/tasks" $F --blocks 1/2 > "$OUT/t1.log" 2>&1
grep -q "^task 1 of 2" "$OUT/t1.log" || { cat "$OUT/t1.log"; echo "FAIL: task 1/2"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/tasks" $F --blocks 0/2 > /dev/null 2>&1
"$CLI" -q reconstruct "$SERIES" -o "$OUT/tasks" $F > "$OUT/t3.log" 2>&1 || { cat "$OUT/t3.log"; exit 1; }
grep -q " 0 computed," "$OUT/t3.log" || { cat "$OUT/t3.log"; echo "FAIL: the merge recomputed blocks"; exit 1; }
same "$OUT/once" "$OUT/tasks"
"$CLI" -q reconstruct "$SERIES" -o "$OUT/tasks" $F --blocks 2/2 > "$OUT/t4.log" 2>&1 && { echo "FAIL: task 2/2 accepted"; exit 1; }
grep -q "neither A:B nor TASK/TASKS" "$OUT/t4.log" || { cat "$OUT/t4.log"; echo "FAIL: no message for a bad task"; exit 1; }

# One thread.
"$CLI" -q reconstruct "$SERIES" -o "$OUT/one_thread" $F --threads 1 > /dev/null 2>&1
same "$OUT/once" "$OUT/one_thread"

# MPI ranks.
if command -v mpirun > /dev/null 2>&1; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
  mpirun -n 3 "$CLI" -q reconstruct "$SERIES" -o "$OUT/mpi" $F --mpi --threads 1 > "$OUT/mpi.log" 2>&1 || { cat "$OUT/mpi.log"; echo "FAIL: mpirun"; exit 1; }
  cat "$OUT/mpi.log" | grep -v "^warning"
  [ "$(grep -c '^rank [12] of 3' "$OUT/mpi.log")" = 2 ] || { echo "FAIL: not 3 ranks"; exit 1; }
  same "$OUT/once" "$OUT/mpi"
  # The ranks curated a share of the sections each and read each other's spools: the same
  # curation report, and no spool left behind.
  cmp "$OUT/once/curation.csv" "$OUT/mpi/curation.csv" || { echo "FAIL: curation.csv differs under MPI"; exit 1; }
  # ... and merged a share of the objects each, their reports gathered by rank 0.
  cmp "$OUT/once/report.csv" "$OUT/mpi/report.csv" || { echo "FAIL: report.csv differs under MPI"; exit 1; }
  [ "$(grep -c ' [1-9][0-9]* object(s) merged' "$OUT/mpi.log")" = 2 ] || { echo "FAIL: ranks 1 and 2 merged nothing"; exit 1; }
  if ls "$OUT/mpi/blocks" "$OUT/once/blocks" | grep -q spool; then echo "FAIL: spool files left"; exit 1; fi
  echo "mpi: 3 ranks give the single-process files"
else
  echo "mpirun absent: MPI part skipped"
fi
echo "blocks agree"
