#!/bin/sh
# gui_aligned.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Aligned cells and File >
# Export aligned cells (run by --gvd 12 --aligned-cells FILE on a two-object forest opened as a
# mesh file) write the cells `ultramesh-cli aligned-cells` writes from the same file, byte for
# byte, with the report beside them; the cells are drawn (the window is saved).
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$CLI" -q reconstruct "$SERIES" --objects '^(d01|a01)$' --delta 0.01 --curate --separate --single-file -o "$OUT/forest" \
  > "$OUT/forest.log" 2>&1 || { cat "$OUT/forest.log"; echo "the forest did not reconstruct"; exit 1; }
F="$OUT/forest/phantom.obj"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$F" --gvd 12 --aligned-cells "$OUT/app/cells.vtu" --select d01 \
  --screenshot "$OUT/cells.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep -q "Aligned cells: [0-9]* cells from [0-9]* Voronoi cells" "$OUT/app.log" || { echo "no aligned cells in the app"; cat "$OUT/app.log"; exit 1; }
[ -s "$OUT/cells.png" ] || { echo "no screenshot"; exit 1; }
[ -s "$OUT/app/cells.cells.json" ] || { echo "no report beside the exported cells"; exit 1; }
"$CLI" -q aligned-cells "$F" --max-depth 12 -o "$OUT/cli/cells.vtu" >"$OUT/cli.log" 2>&1
[ $? -le 1 ] || { cat "$OUT/cli.log"; echo "cli aligned-cells failed"; exit 1; }
cmp -s "$OUT/app/cells.vtu" "$OUT/cli/cells.vtu" || { echo "the app's aligned cells differ from the CLI's"; exit 1; }
echo "aligned cells in the app match the CLI: $(grep -o '"cells": [0-9]*' "$OUT/app/cells.cells.json" | head -1)"
