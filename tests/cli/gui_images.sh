#!/bin/sh
# gui_images.sh XVFB_RUN APP SERIES OUTDIR: a real series with section images (RECONSTRUCT's
# Cube_Ideal, JPEG images placed by dim-6 transforms): the app draws the section's image under
# its traces, and with --no-images does not. Skipped when the shared data is absent.
set -u
XVFB=$1 APP=$2 SERIES=$3 OUT=$4
if [ ! -e "$SERIES" ]; then echo "SKIP: shared data not found at $SERIES"; exit 0; fi
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --section 2 --screenshot "$OUT/images.png" >"$OUT/a.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/a.log"; exit 1; }
grep -q "^Section images drawn: 1" "$OUT/a.log" || { echo "the section's image was not drawn"; cat "$OUT/a.log"; exit 1; }
if grep -q "Cannot show the section image" "$OUT/a.log"; then echo "an image could not be read"; cat "$OUT/a.log"; exit 1; fi
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --section 2 --no-images --screenshot "$OUT/none.png" >"$OUT/b.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/b.log"; exit 1; }
if grep -q "^Section images drawn" "$OUT/b.log"; then echo "--no-images drew images"; exit 1; fi
cmp -s "$OUT/images.png" "$OUT/none.png" && { echo "the screenshots with and without images are the same"; exit 1; }
echo "section images drawn"
