#!/usr/bin/python3
"""Checks `ultramesh-cli info --json` against independent counts for every shared series:
RECONSTRUCT series against ../shared/tools/count_series.py (Python's XML parser), PyReconstruct
series against Python's json module, TrakEM2 layers against a text count, and the pinky40 label
volume's labels against numpy."""
import json, os, re, subprocess, sys

cli, data, counter = sys.argv[1], sys.argv[2], sys.argv[3]
failures = 0

def info(path):
    out = subprocess.run([cli, '--quiet', 'info', '--json', path], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f'{path}: {out.stderr}')
    return json.loads(out.stdout)

def check(path, expected, got):
    global failures
    bad = {k: (v, got.get(k)) for k, v in expected.items() if got.get(k) != v}
    print(('FAIL ' if bad else 'ok   ') + path + ('  ' + str(bad) if bad else ''))
    failures += bool(bad)

for root, _, files in sorted(os.walk(os.path.join(data, 'reconstruct'))):
    for f in sorted(files):
        if f.endswith('.ser'):
            p = os.path.join(root, f)
            exp = json.loads(subprocess.run(['/usr/bin/python3', counter, p], capture_output=True, text=True).stdout)
            check(p, exp, info(p))

def jser_counts(path):
    d = json.load(open(path))
    if 'sections' in d and 'series' in d:
        secs = [s for s in d['sections'] if s]
    else:
        secs = [v for k, v in d.items() if not k.endswith('.ser') and v]
    closed = []
    for s in secs:
        for name, traces in s['contours'].items():
            name = re.sub(r'[\s,]', '_', name)
            for t in traces:
                x, c = (t['x'], t.get('closed', True)) if isinstance(t, dict) else (t[0], t[3])
                if c and len(x) >= 3:
                    closed.append((name, len(x)))
    return {'sections': len(secs), 'contours': len(closed), 'points': sum(n for _, n in closed),
            'objects': len({n for n, _ in closed})}

jdir = os.path.join(data, 'pyreconstruct_jser')
if os.path.isdir(jdir):
    for f in sorted(os.listdir(jdir)):
        if f.endswith('.jser'):
            p = os.path.join(jdir, f)
            check(p, jser_counts(p), info(p))

t2 = os.path.join(data, 'trakem2_rhizotrak', 'rhizoTrak_t23.xml')
if os.path.exists(t2):
    text = open(t2, encoding='latin-1').read()
    check(t2, {'sections': text.count('<t2_layer '), 'contours': 0}, info(t2))

nhdr = os.path.join(data, 'labels', 'pinky40_cutout', 'connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.nhdr')
if os.path.exists(nhdr):
    try:
        import numpy as np
        raw = np.fromfile(nhdr[:-5] + '.raw', dtype='<u2').reshape(64, 256, 256)
        labels = set(np.unique(raw)) - {0}
        check(nhdr, {'sections': 64, 'objects': len(labels)}, info(nhdr))
    except ImportError:
        print('skip pinky40: numpy missing')

gala = os.path.join(data, 'labels', 'gala_fibsem', 'train-gt.gzip.h5')
if os.path.exists(gala):
    try:
        import h5py, numpy as np
        with h5py.File(gala, 'r') as f:
            v = f['stack'][...]
        check(gala, {'sections': v.shape[0], 'objects': len(set(np.unique(v)) - {0})}, info(gala))
    except ImportError:
        print('skip gala: h5py missing')

print(f'{failures} failed')
sys.exit(1 if failures else 0)
