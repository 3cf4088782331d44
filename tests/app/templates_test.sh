#!/usr/bin/env bash
# `pebbledem export --format csv|liggghts|yade|pfc` as a user of another DEM code runs it: the
# shipped library's clump templates, each format loaded by its peer where Debian packages it
# (LIGGGHTS-PUBLIC's `liggghts`, Yade's `yade`), whose masses and inertia must be the library's
# exact ones (the CSV's, which are the clump JSONs' volume and inertia over density times the
# density) within 1 %; PFC's data file (no PFC here) read by PFC's documented syntax and its
# pebbles' union integrated on a grid; --only picks clumps; bad requests are refused naming what
# to give.
# Usage: templates_test.sh PATH/TO/pebbledem
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"
lib=$(cd "$(dirname "$0")/../../samples/library-photos" && pwd)

for f in csv liggghts yade pfc; do
  "$bin" --quiet export "$lib" --format "$f" --density 2600 -o "$work/$f" 2>"$work/err_$f"
  check "export --format $f exits 0" test "$?" -eq 0
done
check "csv: one row a sphere" test "$(($(wc -l <"$work/csv/template_spheres.csv") - 1))" -eq \
  "$(python3 -c "import json,sys,glob; print(sum(len(json.load(open(f))['spheres']) for f in glob.glob(sys.argv[1] + '/*.json') if not f.endswith(('library.json','metadata.json'))))" "$lib")"
# The CSV against the clump JSONs: mass = density x volume, inertia = density x inertia/density.
cat >"$work/csv_check.py" <<'PY'
import csv, json, sys
lib, folder = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(folder + "/template_properties.csv")))
assert len(rows) == 12, len(rows)
for r in rows:
    c = json.load(open(f"{lib}/{r['clump_id']}.json"))
    assert abs(float(r["mass_kg"]) - 2600 * c["volume_m3"]) <= 1e-12 * float(r["mass_kg"]), r
    for k, axis in enumerate("xyz"):
        exact = 2600 * c["inertia_over_density_m5"][k]
        assert abs(float(r[f"i{axis}{axis}_kg_m2"]) - exact) <= 1e-12 * exact, (r, exact)
PY
check "csv: masses and inertia are the library's at the density" python3 "$work/csv_check.py" "$lib" "$work/csv"

# LIGGGHTS: the templates included in a script of one's own, 24 bodies inserted, each body's
# mass and principal inertia as LIGGGHTS reports them (compute multisphere property).
cat >"$work/liggghts/check.in" <<'EOF'
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region domain block -0.5 0.5 -0.5 0.5 -0.5 0.5 units box
create_box 1 domain
neighbor 0.001 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 5e7
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global kn peratomtypepair 1 48000
fix m4 all property/global kt peratomtypepair 1 240000
fix m5 all property/global gamman peratomtypepair 1 0
fix m6 all property/global gammat peratomtypepair 1 0
fix m7 all property/global coefficientFriction peratomtypepair 1 0.37
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep 1e-7
include templates.liggghts
fix ms all multisphere
region box block -0.4 0.4 -0.4 0.4 -0.4 0.4 units box
fix ins all insert/pack seed 10007 distributiontemplate pdd insert_every once overlapcheck yes all_in yes particles_in_region 24 region box
run 1
compute body_mass all multisphere property masstotal
compute body_type all multisphere property clumptype
compute body_inertia all multisphere property inertia
dump bodies all local 1 bodies.txt c_body_type c_body_mass c_body_inertia[1] c_body_inertia[2] c_body_inertia[3]
run 0
EOF
(cd "$work/liggghts" && timeout 300 liggghts -in check.in >liggghts.out 2>&1)
check "LIGGGHTS reads the templates" test "$?" -eq 0
cat >"$work/peer_check.py" <<'PY'
import csv, sys
folder, kind, bodies = sys.argv[1], sys.argv[2], sys.argv[3]
rows = list(csv.DictReader(open(folder + "/template_properties.csv")))
exact = {r["clump_id"]: [float(r[k]) for k in ("mass_kg", "ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2")]
         for r in rows}
seen = {}
if kind == "liggghts":
    # templates.liggghts lists the clumps in the library's order as multisphere types 1, 2, ...
    order = [line.split()[1].rstrip(":") for line in open(folder + "/../liggghts/templates.liggghts")
             if line.startswith("# ") and "spheres, volume" in line]
    lines = open(bodies).read().split("ITEM: ENTRIES")[1].splitlines()[1:]
    for line in lines:
        t, m, i1, i2, i3 = line.split()
        seen.setdefault(order[int(float(t)) - 1], [float(m), float(i1), float(i2), float(i3)])
else:
    for line in open(bodies):
        if line.startswith("body "):
            _, tid, m, i1, i2, i3 = line.split()
            seen[tid] = [float(m), float(i1), float(i2), float(i3)]
assert seen, "no body read"
worst = max(abs(s / e - 1) for tid, v in seen.items() for s, e in zip(v, exact[tid]))
print(f"{kind}: {len(seen)} templates, worst mass or inertia error {worst:.2e}")
assert worst < 0.01, worst
PY
check "LIGGGHTS: every body's mass and inertia the library's within 1 %" \
  python3 "$work/peer_check.py" "$work/csv" liggghts "$work/liggghts/bodies.txt"

# Yade: templates.py's add_clump for each template, the clump's centre, its mass and its inertia
# in the template's frame (Yade's principal frame turned back) as Yade holds them.
cat >"$work/yade/check.py" <<'PY'
import sys
exec(open("templates.py").read())
with open("bodies.txt", "w") as out:
    for k, tid in enumerate(TEMPLATES):
        st = O.bodies[add_clump(tid, (0.1 * k, 0, 0), density=2600)].state
        rot = st.ori.toRotationMatrix()
        i = rot * Matrix3(st.inertia[0], 0, 0, 0, st.inertia[1], 0, 0, 0, st.inertia[2]) * rot.transpose()
        # The clump's centre of mass where it was asked to be (its template's centroid), within
        # 0.1 mm: Yade's own estimate from its members, not the library's.
        assert (st.pos - Vector3(0.1 * k, 0, 0)).norm() < 1e-4, (tid, st.pos)
        out.write(f"body {tid} {st.mass} {i[0, 0]} {i[1, 1]} {i[2, 2]}\n")
PY
(cd "$work/yade" && timeout 300 yade -n -x check.py >yade.out 2>&1)
check "Yade runs templates.py" test "$?" -eq 0
check "Yade: every clump's mass and inertia the library's within 1 %" \
  python3 "$work/peer_check.py" "$work/csv" yade "$work/yade/bodies.txt"

# PFC3D: no PFC here (it is not open), so templates.p3dat is read as PFC reads a data file (`;`
# starts a comment, `...` continues a command on the next line) and each `clump template create`
# is taken apart by its documented keywords: name, pebbles N then N of (radius x y z), volume,
# inertia I11 I22 I33 I12 I13 I23 at unit density. Its volume and inertia must be the library's
# (the CSV's over the density), and, as a second method, the union of its pebbles integrated on a
# grid must give the same volume, a centroid at the origin and the same inertia: a file whose
# pebbles were written centre first, in millimetres or off the body frame fails here.
cat >"$work/pfc_check.py" <<'PY'
import csv, sys
folder, csv_folder = sys.argv[1], sys.argv[2]
commands, line_so_far = [], ""
for raw in open(folder + "/templates.p3dat"):
    text = raw.split(";")[0].rstrip()
    if text.endswith("..."):
        line_so_far += text[:-3] + " "
        continue
    line_so_far += text
    if line_so_far.strip():
        commands.append(line_so_far.split())
    line_so_far = ""
assert not line_so_far.strip(), "a command continued past the end of the file"
exact = {r["clump_id"]: r for r in csv.DictReader(open(csv_folder + "/template_properties.csv"))}
seen, worst_csv, worst_grid = set(), 0.0, 0.0
for words in commands:
    assert words[:3] == ["clump", "template", "create"], words[:6]
    k, name, pebbles, volume, inertia = 3, None, [], None, None
    while k < len(words):
        key = words[k]
        if key == "name":
            name = words[k + 1].strip("'"); k += 2
        elif key == "pebbles":
            n = int(words[k + 1])
            values = [float(v) for v in words[k + 2:k + 2 + 4 * n]]
            pebbles = [values[4 * i:4 * i + 4] for i in range(n)]; k += 2 + 4 * n
        elif key == "volume":
            volume = float(words[k + 1]); k += 2
        elif key == "inertia":
            inertia = [float(v) for v in words[k + 1:k + 7]]; k += 7
        else:
            raise AssertionError(f"unknown keyword {key!r} in {name}")
    assert name in exact and name not in seen, name
    seen.add(name)
    row, density = exact[name], float(exact[name]["density_kg_m3"])
    assert len(pebbles) == int(row["spheres"]), (name, len(pebbles))
    assert inertia[3:] == [0, 0, 0], (name, inertia)
    want = [float(row["volume_m3"])] + [float(row[f"i{a}{a}_over_density_m5"]) for a in "xyz"]
    worst_csv = max([worst_csv] + [abs(g / w - 1) for g, w in zip([volume] + inertia[:3], want)])
    # The union on a grid of cells 1/48 of the clump's largest extent, each cell in or out by its
    # centre.
    lo = [min(p[1 + a] - p[0] for p in pebbles) for a in range(3)]
    hi = [max(p[1 + a] + p[0] for p in pebbles) for a in range(3)]
    h = max(b - a for a, b in zip(lo, hi)) / 48
    n = [int((b - a) / h) + 1 for a, b in zip(lo, hi)]
    vol, first, second = 0.0, [0.0] * 3, [0.0] * 3
    for i in range(n[0]):
        x = lo[0] + (i + 0.5) * h
        near_x = [p for p in pebbles if abs(x - p[1]) < p[0]]
        for j in range(n[1]):
            y = lo[1] + (j + 0.5) * h
            near = [(p[0] * p[0] - (x - p[1]) ** 2 - (y - p[2]) ** 2, p[3]) for p in near_x]
            near = [(r2, z0) for r2, z0 in near if r2 > 0]
            if not near:
                continue
            for kz in range(n[2]):
                z = lo[2] + (kz + 0.5) * h
                if any((z - z0) ** 2 < r2 for r2, z0 in near):
                    vol += 1
                    for a, c in enumerate((x, y, z)):
                        first[a] += c
                        second[a] += c * c
    cell = h ** 3
    grid_volume = vol * cell
    centroid = [f / vol for f in first]
    assert max(abs(c) for c in centroid) < 0.01 * 48 * h, (name, centroid)
    s = [q * cell for q in second]
    grid_inertia = [s[1] + s[2], s[0] + s[2], s[0] + s[1]]
    worst_grid = max([worst_grid, abs(grid_volume / volume - 1)] +
                     [abs(g / w - 1) for g, w in zip(grid_inertia, inertia[:3])])
assert seen == set(exact), set(exact) - seen
print(f"pfc: {len(seen)} templates; against the CSV {worst_csv:.1e}, against the grid {worst_grid:.2e}")
assert worst_csv < 1e-12, worst_csv
assert worst_grid < 0.02, worst_grid
PY
check "PFC: templates.p3dat by PFC's syntax, the library's volume and inertia, the union's on a grid" \
  python3 "$work/pfc_check.py" "$work/pfc" "$work/csv"

# --only, and what is refused.
"$bin" --quiet export "$lib" --format csv --only pebble-01,ellipsoid-02 -o "$work/only" 2>/dev/null
check "--only: the clumps named" test "$(cut -d, -f1 "$work/only/template_properties.csv" | tail -n +2 | tr '\n' ' ')" = "ellipsoid-02 pebble-01 "
"$bin" --quiet export "$lib" --format stl --only pebble-01 --subdivisions 0 -o "$work/only_stl" 2>/dev/null
check "--only with meshes: one clump and the library" test "$(ls "$work/only_stl" | tr '\n' ' ')" = "library.stl pebble-01.stl "
"$bin" --quiet export "$lib" --format csv --only "pebble-01, ellipsoid-02" -o "$work/only_spaced" 2>/dev/null
check "--only: spaces after the commas are not part of the ids" cmp -s "$work/only/template_properties.csv" "$work/only_spaced/template_properties.csv"
"$bin" --quiet export "$lib" --format stl --only pebble-01 --bed "$work" -o "$work/only_bed" 2>"$work/err_only_bed"
check "--only with --bed is refused, saying why" grep -q "a bed is written with every clump its run placed" "$work/err_only_bed"
"$bin" --quiet export "$lib" --format yade --only no-such -o "$work/bad_only" 2>"$work/err_only"
check "--only with an unknown id fails" test "$?" -ne 0
check "and names the ids there are" grep -q '"no-such": expected one of the library.s: ellipsoid-01' "$work/err_only"
check "and writes nothing" test ! -e "$work/bad_only"
"$bin" --quiet export "$lib" --format liggghts --unit mm -o "$work/bad_unit" 2>"$work/err_unit"
check "templates in mm are refused" grep -q "clump templates are in SI units" "$work/err_unit"

finish
