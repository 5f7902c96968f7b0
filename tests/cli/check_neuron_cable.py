#!/usr/bin/python3
"""Loads the cable models that `ultramesh-cli cable` wrote into NEURON 8.2 and checks them.

usage: check_neuron_cable.py OUTDIR [--area-tolerance 0.01] [--volume-tolerance 0.02]

For every object of OUTDIR/report.json, in a fresh NEURON process each (section names of
different objects may coincide):
  hoc: the section count and the number of trees are the report's; NEURON's own summed area()
       and volume() are the mesh's within the tolerances; a passive simulation with a current
       injection at the root (sized to hold the cell about 10 mV above rest) depolarises the root
       by at least 0.5 mV within 7 ms and every tip of the root's tree.
  swc: Import3d reads it and instantiates it; NEURON's summed area() is the area the report
       predicts for the SWC within 1 %.
Exit 0 when every object passes; prints one line per object.
"""
import json
import os
import subprocess
import sys


def check_hoc(path, obj, area_tol, volume_tol):
    from neuron import h
    h.load_file("stdrun.hoc")
    h.load_file(path)
    secs = list(h.allsec())
    problems = []
    if len(secs) != obj["sections"]:
        problems.append(f"{len(secs)} sections in NEURON, report says {obj['sections']}")
    roots = [s for s in secs if h.SectionRef(sec=s).has_parent() == 0]
    if len(roots) != obj["trees"]:
        problems.append(f"{len(roots)} root sections, report says {obj['trees']} trees")
    area = sum(seg.area() for s in secs for seg in s)
    volume = sum(seg.volume() for s in secs for seg in s)
    ma, mv = obj["mesh_area_um2"], obj["mesh_volume_um3"]
    if abs(area - ma) > area_tol * ma:
        problems.append(f"NEURON area {area:.6g} um2 vs mesh {ma:.6g} (more than {area_tol:.0%} apart)")
    if abs(volume - mv) > volume_tol * mv:
        problems.append(f"NEURON volume {volume:.6g} um3 vs mesh {mv:.6g} (more than {volume_tol:.0%} apart)")
    # Passive membrane everywhere; current into the middle of the largest tree's root for 5 ms.
    for s in secs:
        s.insert("pas")
        for seg in s:
            seg.pas.g = 1e-4
            seg.pas.e = -70
    h.v_init = -70
    # The tree of largest membrane area.
    trees = {}
    for s in secs:
        trees.setdefault(h.SectionRef(sec=s).root.name(), []).append(s)
    tree = max(trees.values(), key=lambda t: sum(seg.area() for s in t for seg in s))
    root = [s for s in tree if h.SectionRef(sec=s).has_parent() == 0][0]
    tree_area = sum(seg.area() for s in tree for seg in s)
    tips = [s for s in tree if h.SectionRef(sec=s).nchild() == 0] or [root]
    # A current that would hold the tree about 10 mV above rest (I = dV g A), whatever its size.
    stim = h.IClamp(root(0.5))
    stim.delay, stim.dur, stim.amp = 1, 5, 0.010 * 1e-4 * tree_area * 1e-8 * 1e9
    v_root = h.Vector().record(root(0.5)._ref_v)
    v_tips = [h.Vector().record(t(1)._ref_v) for t in tips]
    h.finitialize(-70)
    h.continuerun(8)
    peak_root = max(v_root)
    if not peak_root > -69.5:
        problems.append(f"root peaked at {peak_root:.3f} mV: the injection did not depolarise it")
    low_tip = min(max(v) for v in v_tips)
    if not low_tip > -70 + 1e-6:
        problems.append(f"a tip of the stimulated tree stayed at {low_tip:.6f} mV: it is not connected")
    for v in [v_root] + v_tips:
        if any(x != x for x in v):
            problems.append("the simulation produced NaN")
            break
    return problems, f"{len(secs)} sections, {len(roots)} tree(s), area {area:.6g} um2 (mesh {ma:.6g}), " \
                     f"volume {volume:.6g} um3 (mesh {mv:.6g}), root peak {peak_root:.2f} mV, " \
                     f"lowest tip peak {low_tip:.3f} mV"


def check_swc(paths, obj):
    """Each file of the object (one tree each) in turn; the areas summed over them."""
    from neuron import h
    h.load_file("import3d.hoc")
    area, secs = 0.0, []
    for path in paths.split(os.pathsep):
        before = set(s.name() for s in h.allsec())
        reader = h.Import3d_SWC_read()
        reader.quiet = 1
        reader.input(path)
        cell = h.Import3d_GUI(reader, 0)
        cell.instantiate(None)
        new = [s for s in h.allsec() if s.name() not in before]
        secs += new
        area += sum(seg.area() for s in new for seg in s)
        for s in new:
            h.delete_section(sec=s)
    expected = obj["swc"]["area_um2"]
    problems = []
    if not secs:
        problems.append("Import3d created no sections")
    elif abs(area - expected) > 0.01 * expected:
        problems.append(f"NEURON's SWC area {area:.6g} um2 vs the report's {expected:.6g}")
    return problems, f"SWC {len(paths.split(os.pathsep))} file(s), {len(secs)} sections, area {area:.6g} um2 " \
                     f"(report {expected:.6g})"


def main():
    args = sys.argv[1:]
    if len(args) >= 3 and args[0] == "--one":
        kind, path, obj = args[1], args[2], json.loads(args[3])
        area_tol, volume_tol = float(args[4]), float(args[5])
        problems, summary = check_hoc(path, obj, area_tol, volume_tol) if kind == "hoc" else check_swc(path, obj)
        print(json.dumps({"problems": problems, "summary": summary}))
        return 0
    outdir = args[0]
    area_tol = float(args[args.index("--area-tolerance") + 1]) if "--area-tolerance" in args else 0.01
    volume_tol = float(args[args.index("--volume-tolerance") + 1]) if "--volume-tolerance" in args else 0.02
    report = json.load(open(os.path.join(outdir, "report.json")))
    failures = 0
    checked = 0
    for obj in report["objects"]:
        if obj.get("failed"):
            print(f"FAIL {obj['name']}: not reduced: {obj.get('failure')}")
            failures += 1
            continue
        for kind in ("hoc", "swc"):
            if kind == "hoc":
                path = os.path.join(outdir, obj["file"] + ".hoc")
                if not os.path.exists(path):
                    continue
            else:
                if not obj.get("swc_files"):
                    continue
                path = os.pathsep.join(os.path.join(outdir, f) for f in obj["swc_files"])
            run = subprocess.run([sys.executable, __file__, "--one", kind, path, json.dumps(obj), str(area_tol),
                                  str(volume_tol)], capture_output=True, text=True)
            lines = [l for l in run.stdout.splitlines() if l.startswith("{")]
            if run.returncode != 0 or not lines:
                print(f"FAIL {obj['name']} {kind}: NEURON did not load it:\n{run.stdout}\n{run.stderr}")
                failures += 1
                continue
            res = json.loads(lines[-1])
            checked += 1
            status = "FAIL" if res["problems"] else "ok  "
            print(f"{status} {obj['name']} {kind}: {res['summary']}")
            for p in res["problems"]:
                print(f"     {p}")
            failures += bool(res["problems"])
    print(f"{checked} file(s) checked in NEURON, {failures} failure(s)")
    return 1 if failures or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
