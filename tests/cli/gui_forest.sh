#!/bin/sh
# gui_forest.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Reconstruct as a forest (run
# by --forest) certifies the same forest as `ultramesh-cli reconstruct --curate --separate
# --delta` on the same series (the same verdict, pairs and gap), and the object's state in the
# Measurements panel carries the forest verdict.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --select d01 \
  --measurements-csv "$OUT/measurements.csv" --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/cli" --curate --separate --delta 0.01 --single-file >"$OUT/cli.log" 2>&1
strip() { grep '^forest (delta' "$1" | sed 's/ ([0-9.e+-]* s).*//; s/; pairs in .*//'; }
app=$(strip "$OUT/app.log")
cli=$(strip "$OUT/cli.log")
echo "app: $app"
echo "cli: $cli"
cat "$OUT/measurements.csv"
[ -n "$app" ] && [ "$app" = "$cli" ] || { echo "the forests differ"; exit 1; }
grep -q '^d01,.*certified; \(apart\|[0-9]* neighbour(s) too close\)' "$OUT/measurements.csv" || { echo "no forest state for d01"; exit 1; }
# In blocks (Surfaces > Reconstruct as a forest in blocks, --forest-blocks): the CLI's blocked
# verdict, and the same measurements as the whole run (the same surfaces).
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --forest-blocks 4 --select d01 \
  --measurements-csv "$OUT/measurements_blocks.csv" --screenshot "$OUT/app_blocks.png" >"$OUT/app_blocks.log" 2>&1 ||
  { echo "app in blocks failed"; cat "$OUT/app_blocks.log"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/cli_blocks" --curate --separate --delta 0.01 --block-slabs 4 >"$OUT/cli_blocks.log" 2>&1
app=$(strip "$OUT/app_blocks.log")
cli=$(strip "$OUT/cli_blocks.log")
echo "app in blocks: $app"
echo "cli in blocks: $cli"
[ -n "$app" ] && [ "$app" = "$cli" ] || { echo "the blocked forests differ"; exit 1; }
grep -q "^forest reconstructed in [0-9]* blocks of 4 slab" "$OUT/app_blocks.log" || { echo "the app did not say it used blocks"; exit 1; }
cmp "$OUT/measurements.csv" "$OUT/measurements_blocks.csv" || { echo "the measurements differ in blocks"; diff "$OUT/measurements.csv" "$OUT/measurements_blocks.csv" | head; exit 1; }
ls /tmp | grep -q "^ultramesh-blocks-" && { echo "the blocks' temporary folder was left behind"; exit 1; }
echo "forest matches"
