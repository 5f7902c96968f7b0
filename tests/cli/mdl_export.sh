#!/bin/sh
# mdl_export.sh CLI SERIES OUTDIR [reconstruct options]: reconstructs with --format mdl and
# checks the MCell model as a user of MCell would need it:
#  - every POLYGON_LIST is instantiated, and there is one per reconstructed object;
#  - every contact region listed in contacts.csv is defined on both of its objects;
#  - `verify --delta` on the written Scene.main.mdl gives the same forest verdict, pairs and gap
#    as the certificate reconstruct computed on the meshes in memory (the model is the forest);
#  - every object read back from the MDL still certifies (and reproduces its contours, unless the
#    contours were curated or cut to some sections: then the series is not what was tiled).
# Exit 77 (skipped) when the series is absent.
set -u
CLI=$1 SERIES=$2 OUT=$3
shift 3
[ -e "$SERIES" ] || { echo "shared data absent: skipped"; exit 77; }
rm -rf "$OUT"
"$CLI" -q reconstruct "$SERIES" -o "$OUT" --format mdl --delta 0.01 "$@" > "$OUT.log" 2>&1
cat "$OUT.log"
G="$OUT/Scene.geometry.mdl"
[ -s "$G" ] && [ -s "$OUT/Scene.main.mdl" ] && [ -s "$OUT/Scene.instantiation.mdl" ] || { echo "model files missing"; exit 1; }
lists=$(grep -c " POLYGON_LIST$" "$G")
objects=$(sed -n 's/^\([0-9]*\) objects: .*/\1/p' "$OUT.log")
failed=$(sed -n 's/^[0-9]* objects: [0-9]* ok, \([0-9]*\) failed.*/\1/p' "$OUT.log")
[ "$lists" -eq $((objects)) ] || { echo "$lists polygon lists for $objects objects"; exit 1; }
for name in $(sed -n 's/^\([A-Za-z][A-Za-z0-9_]*\) POLYGON_LIST$/\1/p' "$G"); do
  grep -q "^  $name OBJECT $name {}$" "$OUT/Scene.instantiation.mdl" || { echo "$name is not instantiated"; exit 1; }
done
contacts=0
for region in $(sed -n '2,$s/.*,\(contact_[A-Za-z0-9_]*\),[0-9]*,[0-9]*,[^,]*,[^,]*$/\1/p' "$OUT/contacts.csv"); do
  n=$(grep -c "^    $region$" "$G")
  [ "$n" -eq 2 ] || { echo "region $region defined $n times"; exit 1; }
  contacts=$((contacts + 1))
done
[ "$contacts" -gt 0 ] || { echo "no contact regions"; exit 1; }
case " $* " in
  *" --curate "*|*" --sections "*) against="" ;;
  *) against="--series $SERIES" ;;
esac
"$CLI" -q verify --delta 0.01 $against "$OUT/Scene.main.mdl" > "$OUT.verify" 2>&1
grep "^forest" "$OUT.verify"
a=$(grep "^forest" "$OUT.log" | sed 's/ (.*//; s/; pairs in.*//')
b=$(grep "^forest" "$OUT.verify" | sed 's/ (.*//')
[ -n "$a" ] && [ "$a" = "$b" ] || { echo "the model's forest differs from the one reconstructed:"; echo "  $a"; echo "  $b"; exit 1; }
passed=$(grep -c "^PASS " "$OUT.verify")
[ "$passed" -eq $((objects - failed)) ] || { echo "$passed of $objects objects pass when read back"; grep -m3 "^FAIL" "$OUT.verify"; exit 1; }
echo "MCell model checked: $lists objects, $contacts contact regions"
