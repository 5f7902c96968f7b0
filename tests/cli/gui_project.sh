#!/bin/sh
# gui_project.sh XVFB_RUN APP SERIES OUTDIR: the issue-5 round trip in the app. Open the sample
# series, reconstruct, read d01's area and volume; improve, undo (--undo 1), save a project
# (--save-project) and reopen it: the same figures. A damaged project is refused, naming the
# file. Work autosaved by a session killed with SIGKILL is recovered at the next start
# (--recover) with the same figures, and a clean exit leaves no autosave behind.
set -u
XVFB=$1 APP=$2 SERIES=$3 OUT=$4
rm -rf "$OUT" && mkdir -p "$OUT"
export XDG_DATA_HOME="$OUT/xdg"  # this test's own autosave folder
AUTOSAVE="$XDG_DATA_HOME/Ultramesh/Ultramesh/autosave"
run() { "$XVFB" -a -s "-screen 0 1600x1000x24" "$APP" "$@"; }
fail() { echo "$1"; [ -n "${2:-}" ] && cat "$2"; exit 1; }

run "$SERIES" --reconstruct --select d01 --measurements-csv "$OUT/reconstructed.csv" --screenshot "$OUT/a.png" \
  >"$OUT/a.log" 2>&1 || fail "reconstruction failed" "$OUT/a.log"
grep -q "^d01,.*,certified" "$OUT/reconstructed.csv" || fail "no figures for d01" "$OUT/reconstructed.csv"

run "$SERIES" --reconstruct --improve 0.5:0.01 --undo 1 --save-project "$OUT/p.umproj" --select d01 \
  --measurements-csv "$OUT/undone.csv" --log-file "$OUT/b.panel.log" --screenshot "$OUT/b.png" >"$OUT/b.log" 2>&1 ||
  fail "improve, undo, save failed" "$OUT/b.log"
for said in "Reconstructed 10 objects" "Improved 10 surfaces" "Undid improve surfaces" "Saved the project to"; do
  grep -q "^[0-9:]*  $said" "$OUT/b.panel.log" || fail "the Log panel misses \"$said\"" "$OUT/b.panel.log"
done
grep -q "^Improved 10 surfaces" "$OUT/b.log" && grep -q "^Undid improve surfaces" "$OUT/b.log" ||
  fail "the improvement was not made and undone" "$OUT/b.log"
cmp -s "$OUT/reconstructed.csv" "$OUT/undone.csv" || fail "undo did not restore the reconstructed figures" "$OUT/undone.csv"
[ -s "$OUT/p.umproj" ] && [ ! -e "$OUT/p.umproj.saving" ] || fail "no project saved, or a partial file left"

run "$OUT/p.umproj" --select d01 --measurements-csv "$OUT/reopened.csv" --screenshot "$OUT/c.png" \
  >"$OUT/c.log" 2>&1 || fail "reopening the project failed" "$OUT/c.log"
grep -q "Opened .*p.umproj: 60 sections, 10 objects, 10 with surfaces" "$OUT/c.log" || fail "the project lost objects" "$OUT/c.log"
cmp -s "$OUT/reconstructed.csv" "$OUT/reopened.csv" || fail "the reopened project's figures differ" "$OUT/reopened.csv"

head -c 200000 "$OUT/p.umproj" >"$OUT/damaged.umproj"
if run "$OUT/damaged.umproj" --screenshot "$OUT/d.png" >"$OUT/d.log" 2>&1; then fail "a damaged project was opened" "$OUT/d.log"; fi
grep -q "damaged.umproj" "$OUT/d.log" || fail "the refusal does not name the file" "$OUT/d.log"

# A session that autosaves every second, killed once it has.
run "$SERIES" --reconstruct --autosave-seconds 1 >"$OUT/e.log" 2>&1 &
session=$!
n=0
while [ -z "$(ls "$AUTOSAVE"/*.json 2>/dev/null)" ] && [ $n -lt 120 ]; do sleep 1; n=$((n + 1)); done
about=$(ls "$AUTOSAVE"/*.json 2>/dev/null | head -1)
[ -n "$about" ] || { kill "$session" 2>/dev/null; fail "nothing was autosaved" "$OUT/e.log"; }
sleep 1  # the autosave after the surfaces (the first may hold the series alone)
kill -9 "$(basename "$about" .json)"
wait "$session"
run --recover --select d01 --measurements-csv "$OUT/recovered.csv" --screenshot "$OUT/f.png" >"$OUT/f.log" 2>&1 ||
  fail "recovery failed" "$OUT/f.log"
grep -q "^Recovered the work on phantom" "$OUT/f.log" || fail "nothing recovered" "$OUT/f.log"
cmp -s "$OUT/reconstructed.csv" "$OUT/recovered.csv" || fail "the recovered figures differ" "$OUT/recovered.csv"
[ -z "$(ls "$AUTOSAVE" 2>/dev/null)" ] || fail "autosaves left after a clean exit: $(ls "$AUTOSAVE")"
if run --recover --screenshot "$OUT/g.png" >"$OUT/g.log" 2>&1; then fail "recovered twice" "$OUT/g.log"; fi
echo "project saved, reopened and recovered with the same figures"
