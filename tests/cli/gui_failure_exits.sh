#!/bin/sh
# gui_failure_exits.sh XVFB_RUN APP OUTDIR: a start-up chain that cannot be carried out ends the
# app with exit code 1 and the reason on stderr, instead of a message box nobody closes (a
# series that does not exist; the ECS asked for without surfaces).
set -u
XVFB=$1 APP=$2 OUT=$3
rm -rf "$OUT" && mkdir -p "$OUT"
# The app's own exit code, recorded inside the X session: xvfb-run's exit code can be its own
# (it exits 5 when cleaning up its temporary directory fails).
timeout 120 "$XVFB" -a -s "-screen 0 1280x800x24" sh -c '"$0" "$@"; echo $? > "'"$OUT"'/a.rc"' \
  "$APP" "$OUT/no-such.ser" --screenshot "$OUT/a.png" > "$OUT/a.log" 2>&1
rc=$(cat "$OUT/a.rc" 2>/dev/null || echo "none")
[ "$rc" = 1 ] || { cat "$OUT/a.log"; echo "a missing series: exit $rc, not 1"; exit 1; }
grep -q "no-such.ser" "$OUT/a.log" || { cat "$OUT/a.log"; echo "the file is not named"; exit 1; }
echo "failures exit"
