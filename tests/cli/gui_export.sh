#!/bin/sh
# gui_export.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's File > Export surfaces (run by --export)
# writes the same MCell model as `ultramesh-cli reconstruct --format mdl` on the same series:
# the same geometry and contact regions, byte for byte below the provenance comment.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --export "$OUT/app" --export-format mdl \
  --contact-distance 0.03 --screenshot "$OUT/app.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
"$CLI" -q reconstruct "$SERIES" -o "$OUT/cli" --format mdl --contact-distance 0.03 >"$OUT/cli.log" 2>&1
grep "^Exported" "$OUT/app.log" || { echo "the app did not export"; cat "$OUT/app.log"; exit 1; }
for f in Scene.geometry.mdl Scene.instantiation.mdl; do
  [ -s "$OUT/app/$f" ] || { echo "app wrote no $f"; exit 1; }
  sed '1,/\*\//d' "$OUT/app/$f" > "$OUT/app.$f"
  sed '1,/\*\//d' "$OUT/cli/$f" > "$OUT/cli.$f"
  cmp "$OUT/app.$f" "$OUT/cli.$f" || { echo "$f differs between the app and the CLI"; exit 1; }
done
cmp "$OUT/app/contacts.csv" "$OUT/cli/contacts.csv" || { echo "contacts.csv differs"; exit 1; }
echo "export matches: $(grep -c ' POLYGON_LIST$' "$OUT/app/Scene.geometry.mdl") objects, $(($(wc -l < "$OUT/app/contacts.csv") - 1)) contact regions"
