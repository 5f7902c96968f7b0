"""same_triangles.py DIR_A DIR_B: every OBJ mesh of DIR_A has, in DIR_B, a mesh of the same
name with the same triangles (as a set of corner-coordinate triples, each rotated to its smallest
corner: vertex numbering and triangle order may differ), and DIR_B has no other meshes.
Prints the number compared; exits 1 naming the first that differs."""
import glob
import os
import sys


def triangles(path):
    vertices, out = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                vertices.append(tuple(line.split()[1:4]))
            elif line.startswith("f "):
                corners = [vertices[int(t.split("/")[0]) - 1] for t in line.split()[1:4]]
                k = corners.index(min(corners))
                out.append(tuple(corners[k:] + corners[:k]))
    out.sort()
    return out


a, b = sys.argv[1], sys.argv[2]
names_a = sorted(os.path.basename(p) for p in glob.glob(os.path.join(a, "*.obj")))
names_b = sorted(os.path.basename(p) for p in glob.glob(os.path.join(b, "*.obj")))
if names_a != names_b:
    print("FAIL: different meshes: only in %s: %s; only in %s: %s" % (
        a, sorted(set(names_a) - set(names_b))[:5], b, sorted(set(names_b) - set(names_a))[:5]))
    sys.exit(1)
if not names_a:
    print("FAIL: no meshes in " + a)
    sys.exit(1)
total = 0
for n in names_a:
    ta, tb = triangles(os.path.join(a, n)), triangles(os.path.join(b, n))
    if ta != tb:
        print("FAIL: %s: %d triangles in %s, %d in %s, not the same set" % (n, len(ta), a, len(tb), b))
        sys.exit(1)
    total += len(ta)
print("same triangles: %d meshes, %d triangles" % (len(names_a), total))
