#!/bin/sh
# gui_view3d_baseline.sh XVFB_RUN APP SERIES BASELINE OUTDIR: the 3-D view of the reconstructed
# sample, rendered under Xvfb (Mesa) in a 1600x1000 window, matches a small baseline image within
# a threshold (compare_images.py); without the surfaces it does not, so the comparison can fail.
set -u
XVFB=$1 APP=$2 SERIES=$3 BASELINE=$4 OUT=$5
HERE=$(dirname "$0")
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --size 1600x1000 \
  --view3d-screenshot "$OUT/view3d.png" --screenshot "$OUT/window.png" >"$OUT/a.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/a.log"; exit 1; }
/usr/bin/python3 "$HERE/compare_images.py" "$OUT/view3d.png" "$BASELINE" || exit 1
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --size 1600x1000 \
  --view3d-screenshot "$OUT/traces.png" --screenshot "$OUT/window2.png" >"$OUT/b.log" 2>&1 ||
  { echo "app failed"; cat "$OUT/b.log"; exit 1; }
if /usr/bin/python3 "$HERE/compare_images.py" "$OUT/traces.png" "$BASELINE" >"$OUT/c.log" 2>&1; then
  echo "the traces alone passed as the surfaces' baseline: the comparison cannot fail"; exit 1
fi
echo "3-D view matches its baseline"
