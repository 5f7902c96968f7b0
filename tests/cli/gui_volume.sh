#!/bin/sh
# gui_volume.sh XVFB_RUN APP CLI SERIES OUTDIR: the app's Volume > Signed distance of the surfaces
# (--reconstruct --sdf 0.03) gives the samples `ultramesh-cli sdf` gives from the app's own
# exported surfaces, Volume > Save isosurface (--isovalue 0 --isosurface-export) the file and
# certificate `ultramesh-cli isosurface` writes; the saved volume reopens (--volume) and its
# volume rendering puts the objects' insides on screen, which without it are not there; a
# branch of the contour tree selects one isosurface component.
set -u
XVFB=$1 APP=$2 CLI=$3 SERIES=$4 OUT=$5
rm -rf "$OUT" && mkdir -p "$OUT/app" "$OUT/cli"
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --reconstruct --sdf 0.03 --isovalue 0 \
  --volume-save "$OUT/app/v.h5" --isosurface-export "$OUT/app/iso.obj" --export "$OUT/surfaces" --export-format obj1 \
  --screenshot "$OUT/iso.png" >"$OUT/app.log" 2>&1 || { echo "app failed"; cat "$OUT/app.log"; exit 1; }
grep -q "^Volume: signed distance of 10 objects" "$OUT/app.log" || { echo "no volume"; cat "$OUT/app.log"; exit 1; }
grep -q "Isosurface written to .*: PASS certificate" "$OUT/app.log" || { echo "isosurface not certified"; cat "$OUT/app.log"; exit 1; }
surfaces=$(ls "$OUT"/surfaces/*.obj | head -1)
"$CLI" -q sdf "$surfaces" --spacing 0.03 -o "$OUT/cli/v.h5" >"$OUT/cli.log" 2>&1 || { cat "$OUT/cli.log"; echo "cli sdf failed"; exit 1; }
"$CLI" -q isosurface "$OUT/cli/v.h5" --value 0 -o "$OUT/cli/iso.obj" >>"$OUT/cli.log" 2>&1 || { cat "$OUT/cli.log"; echo "cli isosurface failed"; exit 1; }
for d in distance labels; do
  h5dump -d /$d "$OUT/app/v.h5" | tail -n +3 > "$OUT/app_$d.txt"
  h5dump -d /$d "$OUT/cli/v.h5" | tail -n +3 > "$OUT/cli_$d.txt"
  cmp -s "$OUT/app_$d.txt" "$OUT/cli_$d.txt" || { echo "the app's /$d differs from the CLI's"; exit 1; }
done
cmp -s "$OUT/app/iso.obj" "$OUT/cli/iso.obj" || { echo "the app's isosurface differs from the CLI's"; exit 1; }
[ -s "$OUT/app/iso.isosurface.json" ] || { echo "no report beside the app's isosurface"; exit 1; }
# Reopened without surfaces: the 3-D view with and without volume rendering.
for mode in on off; do
  flag=""; [ $mode = on ] && flag="--volume-render"
  "$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --volume "$OUT/app/v.h5" $flag --no-isosurface \
    --screenshot "$OUT/render_$mode.png" >"$OUT/render_$mode.log" 2>&1 || { echo "render $mode failed"; cat "$OUT/render_$mode.log"; exit 1; }
done
/usr/bin/python3 - "$OUT/render_on.png" "$OUT/render_off.png" <<'PY' || exit 1
import sys
import vtk
from vtk.util import numpy_support as ns
def bluish(path):
    r = vtk.vtkPNGReader(); r.SetFileName(path); r.Update()
    img = r.GetOutput(); w, h, _ = img.GetDimensions()
    a = ns.vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3].astype(int)
    # The objects' insides: blue-white (the distance colour map below 0), bright.
    mask = (a[:, :, 2] > 170) & (a[:, :, 2] > a[:, :, 0] + 25) & (a[:, :, 1] > 120)
    return int(mask.sum())
on, off = bluish(sys.argv[1]), bluish(sys.argv[2])
# The window is the same but for the 3-D view (the colour strip and widgets count in both).
if not (on - off > 3000):
    sys.exit("volume rendering: %d blue-white pixels with it, %d without" % (on, off))
print("volume rendering: %d blue-white pixels with it, %d without" % (on, off))
PY
# The contour tree: a click on branch 3 (--branch 3) highlights the one component of its contour.
"$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$SERIES" --volume "$OUT/app/v.h5" --isovalue 0 --branch 3 \
  --screenshot "$OUT/branch.png" >"$OUT/branch.log" 2>&1 || { echo "branch selection failed"; cat "$OUT/branch.log"; exit 1; }
grep -q "^Contour tree: [0-9]* nodes" "$OUT/branch.log" || { echo "no contour tree"; cat "$OUT/branch.log"; exit 1; }
grep -q "branch 3: 1 component(s), area" "$OUT/branch.log" || { echo "branch 3 did not select one component"; cat "$OUT/branch.log"; exit 1; }
echo "volume in the app matches the CLI"
