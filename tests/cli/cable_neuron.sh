#!/bin/sh
# cable_neuron.sh CLI INPUT OUTDIR [cable options]: reduces INPUT (a mesh file or a series) to
# cable models and checks every one in NEURON 8.2 (check_neuron_cable.py: section count, trees,
# NEURON's summed area within 1 % and volume within 2 % of the mesh, a passive simulation with a
# current injection that reaches every tip, and the SWC through Import3d). It also checks the
# files a user needs beside the hoc: the regions table and the labelled mesh for every object.
# Exit 77 (skipped) when INPUT is absent.
set -u
CLI=$1 INPUT=$2 OUT=$3
shift 3
[ -e "$INPUT" ] || { echo "shared data absent: skipped"; exit 77; }
PY=/usr/bin/python3
"$PY" -c "import neuron" 2>/dev/null || { echo "NEURON (python3-neuron) is not installed: run scripts/setup-debian.sh"; exit 1; }
rm -rf "$OUT"
"$CLI" -q cable "$INPUT" -o "$OUT" "$@" || { echo "cable failed"; exit 1; }
for hoc in "$OUT"/*.hoc; do
  stem=${hoc%.hoc}
  [ -s "$stem.swc" ] && [ -s "${stem}_regions.csv" ] && [ -s "${stem}_sections.ply" ] || { echo "files missing for $stem"; exit 1; }
  grep -q "^property int section$" "${stem}_sections.ply" || { echo "${stem}_sections.ply has no section labels"; exit 1; }
done
"$PY" "$(dirname "$0")/check_neuron_cable.py" "$OUT" || exit 1
echo "every cable model loads and simulates in NEURON"
