#!/bin/sh
# gui_gvd.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Surfaces > Generalized Voronoi diagram
# (run by --forest 0.01 --gvd 12) separates every object, File > Export generalized Voronoi
# diagram (--gvd-export) writes the file `ultramesh-cli gvd` writes from the app's own exported
# surfaces, byte for byte, with its report; the Voronoi cells panel's rings (--select d01
# --gvd-rings 1), path (--gvd-path; and --gvd-pick: its ends clicked in the 3-D view) and explosion
# run and the window is saved; Contours > Voronoi diagram of this section (--section-gvd) and its
# export write the file `ultramesh-cli gvd --dim 2` writes.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --gvd 12 --gvd-export "$OUT/app/gvd.obj" \
  --export "$OUT/surfaces" --export-format obj1 --select d01 --gvd-rings 1 --gvd-path 0.4,0.4,0.5:2.6,2.6,2.2 \
  --gvd-pick 0.4,0.4,0.5:2.6,2.6,2.2 --screenshot "$OUT/rings.png" \
  >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep -q "Generalized Voronoi diagram: 10 cells.*every object separated" "$OUT/app.log" ||
  { echo "the app did not separate every object"; cat "$OUT/app.log"; exit 1; }
[ -s "$OUT/rings.png" ] || { echo "no screenshot"; exit 1; }
[ "$(grep -c "Path on the diagram: [0-9]* points, length" "$OUT/app.log")" -eq 2 ] ||
  { echo "not two paths on the diagram (typed and clicked)"; cat "$OUT/app.log"; exit 1; }
grep -q "Picked .* for the path's start" "$OUT/app.log" && grep -q "Picked .* for the path's end" "$OUT/app.log" ||
  { echo "the clicks in the 3-D view did not pick the path's ends"; cat "$OUT/app.log"; exit 1; }
[ -s "$OUT/app/report.json" ] || { echo "no report beside the exported GVD"; exit 1; }
surfaces=$(ls "$OUT"/surfaces/*.obj | head -1)
"$CLI" -q gvd "$surfaces" --max-depth 12 -o "$OUT/cli/gvd.obj" >"$OUT/cli.log" 2>&1 || { cat "$OUT/cli.log"; echo "cli gvd failed"; exit 1; }
cmp -s "$OUT/app/gvd.obj" "$OUT/cli/gvd.obj" || { echo "the app's GVD differs from the CLI's"; exit 1; }
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --forest 0.01 --gvd 12 --select a01 --gvd-explode 0.5 \
  --screenshot "$OUT/exploded.png" >"$OUT/explode.log" 2>&1 || { echo "exploded view failed"; cat "$OUT/explode.log"; exit 1; }
[ -s "$OUT/exploded.png" ] || { echo "no exploded screenshot"; exit 1; }
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --section 29 --section-gvd 16 --section-gvd-export "$OUT/app2d/section.obj" \
  --screenshot "$OUT/section_gvd.png" >"$OUT/section.log" 2>&1 || { echo "section diagram failed"; cat "$OUT/section.log"; exit 1; }
grep -q "Voronoi diagram of section 30: [0-9]* cells.*every object separated" "$OUT/section.log" ||
  { echo "the app's section diagram did not separate every object"; cat "$OUT/section.log"; exit 1; }
"$CLI" -q gvd "$SERIES" --dim 2 --section 30 --max-depth 16 -o "$OUT/cli2d/section.obj" >"$OUT/cli2d.log" 2>&1 ||
  { cat "$OUT/cli2d.log"; echo "cli 2-D gvd failed"; exit 1; }
cmp -s "$OUT/app2d/section.obj" "$OUT/cli2d/section.obj" || { echo "the app's section diagram differs from the CLI's"; exit 1; }
[ -s "$OUT/app2d/report.json" ] || { echo "no report beside the exported section diagram"; exit 1; }
echo "gvd in the app matches the CLI: $(grep -c '^o ' "$OUT/app/gvd.obj") cells"
