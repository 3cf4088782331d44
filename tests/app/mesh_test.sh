#!/usr/bin/env bash
# `pebbledem export` and `pebbledem import` as a user runs them: the shipped library to meshes in
# every format, the library on a grid, a placed bed, and a scan (an exported clump, in mm) back
# to a clump of the same volume.
# Usage: mesh_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"
samples=$(cd "$(dirname "$0")/../../samples" && pwd)
lib=$samples/library-photos

stl_triangles() { od -An -t u4 -j 80 -N 4 "$1" | tr -d ' '; }
json_number() { grep -o "\"$2\": [-0-9.e+]*" "$1" | head -1 | awk '{ print $2 }'; }

# Every format, each clump alone and the library on one grid.
for f in stl obj ply glb; do
  "$bin" --quiet export "$lib" --format "$f" --subdivisions 1 -o "$work/$f" 2>"$work/err_$f"
  check "export $f exits 0" test "$?" -eq 0
  check "export $f: twelve clumps and the library" test "$(ls "$work/$f"/*."$f" | wc -l)" -eq 13
  check "export $f: the library file is not empty" test -s "$work/$f/library.$f"
done
check "obj: its material library beside it" test -s "$work/obj/library.mtl"
check "obj: points at the material library written" grep -q "^mtllib library.mtl" "$work/obj/library.obj"
check "glb: glTF 2 binary magic" test "$(head -c 4 "$work/glb/library.glb")" = "glTF"
# The grid holds every clump's triangles.
sum=0
for m in "$work"/stl/*.stl; do
  [ "$(basename "$m")" = library.stl ] && continue
  sum=$((sum + $(stl_triangles "$m")))
done
check "library.stl holds all twelve clumps' triangles" test "$(stl_triangles "$work/stl/library.stl")" -eq "$sum"

# A placed bed: two pebble-01 and one ellipsoid-01 (templates 5 and 0 in library order).
cat >"$work/specimen_clumps.csv" <<CSV
clump,template,scale,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s
0,5,1,0.02,0.02,0.01,1,0,0,0,0,0,0,0,0,0
1,5,1,0.06,0.02,0.01,0.7071068,0,0,0.7071068,0,0,0,0,0,0
2,0,1.5,0.04,0.06,0.015,1,0,0,0,0,0,0,0,0,0
CSV
"$bin" --quiet export "$lib" --format stl --subdivisions 1 -o "$work/bed" --bed "$work/specimen_clumps.csv" 2>"$work/err_bed"
check "export --bed exits 0" test "$?" -eq 0
expected=$(($(stl_triangles "$work/bed/pebble-01.stl") * 2 + $(stl_triangles "$work/bed/ellipsoid-01.stl")))
check "bed.stl holds the three placed clumps" test "$(stl_triangles "$work/bed/bed.stl")" -eq "$expected"
sed 's/^2,0,/2,40,/' "$work/specimen_clumps.csv" >"$work/bad_bed.csv"
"$bin" --quiet export "$lib" --format stl -o "$work/bad" --bed "$work/bad_bed.csv" 2>"$work/err_bad"
check "a bed naming no template fails" test "$?" -ne 0
check "and says which file and line" grep -q "bad_bed.csv.*template (line 4)" "$work/err_bad"
# A bed that names its templates by id (as runs write it) is placed by id, whatever the index
# says (a library listed in another order); an id the library lacks is refused naming the line.
cat >"$work/by_id.csv" <<CSV
clump,template,scale,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,template_id
0,0,1,0.02,0.02,0.01,1,0,0,0,0,0,0,0,0,0,pebble-01
1,0,1,0.06,0.02,0.01,0.7071068,0,0,0.7071068,0,0,0,0,0,0,pebble-01
2,3,1.5,0.04,0.06,0.015,1,0,0,0,0,0,0,0,0,0,ellipsoid-01
CSV
"$bin" --quiet export "$lib" --format stl --subdivisions 1 -o "$work/by_id" --bed "$work/by_id.csv" 2>"$work/err_id"
check "export --bed by id exits 0" test "$?" -eq 0
check "placed by id, not by index" test "$(stl_triangles "$work/by_id/bed.stl")" -eq "$expected"
sed 's/,ellipsoid-01$/,no-such-pebble/' "$work/by_id.csv" >"$work/bad_id.csv"
"$bin" --quiet export "$lib" --format stl -o "$work/bad_id" --bed "$work/bad_id.csv" 2>"$work/err_bad_id"
check "an unknown id fails" test "$?" -ne 0
check "and says which line" grep -q 'bad_id.csv: template_id (line 4) = "no-such-pebble"' "$work/err_bad_id"

# A scan: pebble-01's mesh in mm, imported; its clump holds the same volume.
"$bin" --quiet export "$lib" --format stl --unit mm -o "$work/scan" 2>/dev/null
"$bin" --quiet import "$work/scan/pebble-01.stl" -o "$work/imported" 2>"$work/err_import"
check "import exits 0" test "$?" -eq 0
cat "$work/err_import" >&2
imported=$work/imported/pebble-01.json
check "import wrote the clump" test -s "$imported"
check "import wrote the library index" grep -q "pebble-01.json" "$work/imported/library.json"
check "its builder is mesh-import" grep -q '"builder": "mesh-import"' "$imported"
v0=$(json_number "$lib/pebble-01.json" volume_m3)
v1=$(json_number "$imported" volume_m3)
check "imported volume within 3 % of the clump's ($v1 vs $v0)" \
  awk -v a="$v1" -v b="$v0" 'BEGIN { exit !(a / b > 0.97 && a / b < 1.03) }'
check "validation.csv has the clump" grep -q "^pebble-01,mesh-import," "$work/imported/validation.csv"
check "validation against the scan itself" grep -q '"truth":' "$imported"
check "import wrote its glb" test -s "$work/imported/meshes/pebble-01.glb"

# Units: one default (mm) for export and import; each mesh file of ours states its unit, so a
# mesh exported in metres is imported at its size without --unit (it used to come back as a
# clump 0.04 mm long whose validation said pass); a foreign metre file that states nothing is
# refused as a 0.04 mm pebble with the unit to try, and --unit against a file's own is refused.
"$bin" --quiet export "$lib" --format stl -o "$work/default_unit" 2>/dev/null
check "export's default unit is mm, stated in the file" grep -q "pebbledem length unit: mm" "$work/default_unit/pebble-01.stl"
"$bin" --quiet export "$lib" --format obj --unit m -o "$work/obj_m" 2>/dev/null
check "export --unit m: stated in an OBJ" grep -q "^# pebbledem length unit: m$" "$work/obj_m/pebble-01.obj"
"$bin" --quiet export "$lib" --format stl --unit m -o "$work/in_m" 2>/dev/null
"$bin" --quiet import "$work/in_m/pebble-01.stl" -o "$work/from_m" 2>"$work/err_from_m"
check "a metre mesh imported without --unit exits 0" test "$?" -eq 0
v2=$(json_number "$work/from_m/pebble-01.json" volume_m3)
check "its clump has the clump's volume within 3 % ($v2 vs $v0)" \
  awk -v a="$v2" -v b="$v0" 'BEGIN { exit !(a / b > 0.97 && a / b < 1.03) }'
check "the metadata says the unit it read" grep -q "Mesh coordinates in m: pebble-01.stl" "$work/from_m/metadata.json"
# Another program's binary STL in metres: the same triangles under a header of its own.
{ printf 'exported by a scanner%59s' ''; tail -c +81 "$work/in_m/pebble-01.stl"; } >"$work/foreign.stl"
"$bin" --quiet import "$work/foreign.stl" -o "$work/foreign" 2>"$work/err_foreign"
check "a foreign metre mesh read as mm is refused" test "$?" -eq 1
check "and the unit to try is named" grep -q "foreign.stl: size = 0.0.* mm long, reading its lengths in mm: expected a pebble 1 to 1000 mm long: is its unit m (--unit m)?" "$work/err_foreign"
"$bin" --quiet import "$work/in_m/pebble-01.stl" --unit mm -o "$work/contradicted" 2>"$work/err_contradicted"
check "--unit against the file's own is refused" grep -q "length unit = --unit mm: expected m, as the file states" "$work/err_contradicted"
"$bin" --quiet export "$lib" --format glb --unit mm -o "$work/glb_mm" 2>"$work/err_glb_mm"
check "glb in mm is refused (glTF is metres)" grep -q "glTF's lengths are metres" "$work/err_glb_mm"

# Bad meshes: an open one and junk; the batch goes on with the good one.
head -c 2000 "$work/scan/pebble-01.stl" >"$work/open.stl"
printf 'solid junk\nnot a facet\n' >"$work/junk.stl"
"$bin" --quiet import "$work/open.stl" "$work/junk.stl" "$work/scan/ellipsoid-01.stl" \
  -o "$work/mixed" 2>"$work/err_mixed"
check "a batch with bad meshes exits 1" test "$?" -eq 1
check "the open or short mesh is named" grep -q "open.stl" "$work/err_mixed"
check "the junk is named" grep -q "junk.stl" "$work/err_mixed"
check "the good mesh still became a clump" test -s "$work/mixed/ellipsoid-01.json"

finish
