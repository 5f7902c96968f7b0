#!/usr/bin/env python3
"""compare_images.py RENDER.png BASELINE.png [--write]: the render, shrunk 4 x 4 (block means), against
a baseline of that size: passes when the mean absolute difference is under 4 grey levels and under 2 %
of the shrunk pixels differ by more than 48 in some channel (room for another Mesa's rasteriser, none
for a missing object, a moved camera or another colour). --write makes the baseline from the render."""
import sys
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy, numpy_to_vtk


def read(path):
    r = vtk.vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    im = r.GetOutput()
    w, h, _ = im.GetDimensions()
    if w == 0:
        sys.exit("cannot read " + path)
    a = vtk_to_numpy(im.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3].astype(float)
    return a


def shrink(a, k=4):
    h, w = a.shape[0] // k * k, a.shape[1] // k * k
    return a[:h, :w].reshape(h // k, k, w // k, k, 3).mean(axis=(1, 3))


def write(a, path):
    h, w, _ = a.shape
    im = vtk.vtkImageData()
    im.SetDimensions(w, h, 1)
    arr = numpy_to_vtk(np.clip(np.rint(a), 0, 255).astype(np.uint8).reshape(-1, 3), deep=1)
    im.GetPointData().SetScalars(arr)
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(path)
    wr.SetInputData(im)
    wr.Write()


render, baseline = sys.argv[1], sys.argv[2]
small = shrink(read(render))
if "--write" in sys.argv:
    write(small, baseline)
    print("wrote", baseline, small.shape)
    sys.exit(0)
base = read(baseline)
if base.shape != small.shape:
    sys.exit("size %s differs from the baseline's %s" % (small.shape[:2], base.shape[:2]))
diff = np.abs(small - base)
mean = diff.mean()
far = (diff.max(axis=2) > 48).mean()
print("mean difference %.2f grey levels, %.2f %% of pixels far off" % (mean, 100 * far))
if mean >= 4 or far >= 0.02:
    sys.exit("the 3-D view differs from its baseline")
print("the 3-D view matches its baseline")
