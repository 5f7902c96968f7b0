#!/bin/sh
# gui_curate.sh XVFB_RUN APP CLI OUTDIR: the app's Contours > Curate (run by --curate) does what
# ultramesh-cli curate does on the same series: the same summary, and no pair left closer than
# delta; the app then reconstructs the curated contours and saves a screenshot.
set -u
XVFB=$1 APP=$2 CLI=$3 OUT=$4
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q phantom -o "$OUT/ph" --seed 3 --overlap-pairs 2 --gap 0.005 >/dev/null || { echo "phantom failed"; exit 1; }
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$OUT/ph/phantom.ser" --curate 0.01 --reconstruct \
  --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q curate "$OUT/ph/phantom.ser" --delta 0.01 -o "$OUT/cli" >"$OUT/cli.log" 2>&1 || { echo "cli failed"; exit 1; }
strip() { grep '^curation (delta' "$1" | sed 's/ ([0-9.e+-]* s)$//'; }
app=$(strip "$OUT/app.log")
cli=$(strip "$OUT/cli.log")
echo "app: $app"
echo "cli: $cli"
[ -n "$app" ] && [ "$app" = "$cli" ] && echo "$app" | grep -q "after: 0 pairs closer than delta" && echo "curation matches"
