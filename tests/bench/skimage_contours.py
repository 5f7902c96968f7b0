# The alternative a Python user would script for label volumes: per slice and label,
# skimage.measure.find_contours on the label mask (sub-pixel iso-lines, not exact pixel
# boundaries). Reads the pinky40 cutout (256 x 256 x 64, 188 labels).
import sys, time
import numpy as np
from skimage import measure
raw = sys.argv[1]
t0 = time.time()
v = np.fromfile(raw, dtype='<u2').reshape(64, 256, 256)
n = 0
for z in range(v.shape[0]):
    s = v[z]
    for lab in np.unique(s):
        if lab == 0:
            continue
        n += len(measure.find_contours((s == lab).astype(np.uint8), 0.5))
print(f'{time.time() - t0:.2f} s, {n} contours')
