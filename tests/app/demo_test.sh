#!/usr/bin/env bash
# `pebbledem demo`, the README's main command: the whole chain on the shipped samples, from the
# photographs to the compression test's curve and micro-analysis.
# Usage: demo_test.sh PATH/TO/pebbledem [KEEP_DIR]   (KEEP_DIR: the demo's output, kept)
set -uo pipefail
bin=$1
source "$(dirname "$0")/lib.sh"
d=${2:-$work/demo}
rm -rf "$d"

"$bin" --quiet demo -o "$d" >"$work/out" 2>"$work/err"
check "demo exits 0" test "$?" -eq 0
cat "$work/err" >&2
check "demo wrote metadata" grep -q '"command": "demo"' "$d/metadata.json"
check "demo ran the vision stage on every sample" test "$(wc -l <"$d/contours/summary.csv")" -eq 13
check "demo built and read twelve clumps" test "$(wc -l <"$d/library_summary.csv")" -eq 13
# The library is the demo's own folder, named relative to the TOML file (it was an absolute
# path: the folder could not be moved).
check "demo config points at the built library, relative to itself" grep -qE "^library = [\"']\.[\"']" "$d/demo.toml"
check "demo config as used, every default filled in" grep -q "^kn_N_per_m = 4.8e+06" "$d/demo.toml"
check "run config as used" grep -q "kn_N_per_m = 4.8e+06" "$d/run/config.toml"
check "curve reaches 5.65 %" awk -F, 'END { exit !($1 > 5.649 && $1 < 5.651) }' "$d/run/pressure_strain.csv"
check "Table 2 at six checkpoints" test "$(wc -l <"$d/run/contact_forces.csv")" -eq 7
i=0
for s in 0.00 1.13 2.26 3.39 4.52 5.65; do
  check "contacts at $s %" test -s "$d/run/contacts_$s.csv"
  check "force chains at $s %" grep -q "</VTKFile>" "$d/run/vtk/force_chains_00$i.vtp"
  i=$((i + 1))
done
check "demo printed the peak" grep -q "peak pressure" "$work/out"
# The demo's bed is at the apparatus's scale, so its run measures the bed: the verdict valid
# (10 or more pebbles on the plate at 1 % strain, no column to the floor, overlaps under 5 %,
# quasi-static), no warning (the layer 5 diameters deep and the plate 6 wide, or more), and the
# peak within the field's estimate of a plate's bearing capacity on such gravel, Vesic's for a
# square footing on the surface of a cohesionless bed: q = 0.5 gamma B N_gamma s_gamma, B the
# plate's width, gamma the bed's unit weight (the interior porosity's), s_gamma = 0.6 (square),
# N_gamma = 2 (N_q + 1) tan(phi), N_q = e^(pi tan(phi)) tan^2(45 + phi / 2), between the friction
# angles of loose and dense rounded gravel, 30 and 40 degrees (17 and 83 kPa here; the formula
# of docs/compression-test.md). Measured: 43.3 kPa at seed 2024, the demo's; 58.5 and 35.0 at
# seeds 1 and 2. The bed made at the rain's density (11 kPa) and the one pressed against near
# walls (316 kPa) fall outside.
check "demo run: valid" grep -q '"valid": true' "$d/run/metadata.json"
check "demo run: printed valid" grep -q "^validity: valid" "$work/out"
cat >"$work/bearing_check.py" <<'PY'
import csv, json, math, sys, tomllib
run = sys.argv[1]
c = tomllib.load(open(run + "/config.toml", "rb"))
meta = json.load(open(run + "/metadata.json"))
assert meta["warnings"] == [], meta["warnings"]  # among them the layer's and the plate's scale
notes = meta["notes"]
assert notes["plate_pebbles"] >= 10, notes["plate_pebbles"]
gamma = c["material"]["density_kg_m3"] * 9.81 * (1 - notes["porosity"])
B = min(c["plate"]["length_m"], c["plate"]["width_m"])
def q(phi_deg):
    t = math.tan(math.radians(phi_deg))
    nq = math.exp(math.pi * t) * math.tan(math.radians(45 + phi_deg / 2)) ** 2
    return 0.5 * gamma * B * 2 * (nq + 1) * t * 0.6 / 1e3  # kPa
peak = max(float(r["pressure_kPa"]) for r in csv.DictReader(open(run + "/pressure_strain.csv")))
print(f"peak {peak:.1f} kPa; bearing capacity at 30 and 40 degrees {q(30):.1f} and {q(40):.1f} kPa")
assert q(30) <= peak <= q(40), (peak, q(30), q(40))
# The run's own figures (metadata.json, the console) against this second computation.
for angle in (30, 40):
    ours = notes[f"bearing_capacity_{angle}deg_kPa"]
    assert abs(ours - q(angle)) <= 1e-3 * q(angle), (angle, ours, q(angle))
phi = notes["peak_friction_angle_deg"]
assert abs(q(phi) - peak) <= 1e-3 * peak, (phi, q(phi), peak)
assert 30 <= phi <= 40, phi
PY
check "demo run: no warning, 10 pebbles at 1 %, the peak within a plate's bearing capacity on gravel" \
  /usr/bin/python3 "$work/bearing_check.py" "$d/run"
check "demo printed the bearing capacity beside the peak" grep -q "^Vesic's bearing capacity of the plate on this bed" "$work/out"
check "demo printed where the reports are" grep -q "reports: .*report.html" "$work/out"
check "run report: five figures inline" test "$(grep -c "<svg" "$d/run/report.html")" -ge 5
check "run report: the curve against the laboratory, with its RMSE" \
  grep -q "RMSE against the laboratory curve: [0-9.]* kPa" "$d/run/figures/report/pressure_strain.svg"
check "run report: Table 2" grep -q "the paper's Table 2" "$d/run/report.html"
check "library report: the count-versus-error figure" test -s "$d/figures/report/count_error.svg"
check "library report: the validation table" grep -q "validation.csv" "$d/report.html"
check "QA thumbnails are small copies (under 100 kB)" \
  test "$(stat -c %s "$d/contours/pebble-01/front_qa_small.jpg")" -lt 100000
check "library report: every clump beside its three photographs" \
  test "$(grep -o 'photograph with its contour' "$d/report.html" | wc -l)" -eq 36
check "library report: the 3D viewer with twelve meshes" \
  test "$(grep -o '": "Z2xURg' "$d/report.html" | wc -l)" -eq 12  # "glTF", the files' magic
# The page's meshes are the decimated ones (meshes/preview/), each at most 4,000 triangles, with
# the full mesh's volume (Lindstrom and Turk's placement keeps it: each file's triangles summed
# by the divergence theorem agree to 1e-9 on the samples, the files' float32 coordinates;
# checked to 1e-5).
cat >"$work/preview_check.py" <<'PY'
import base64, json, re, struct, sys
folder = sys.argv[1]
def triangles(data):
    scene = json.loads(data[20:20 + struct.unpack("<I", data[12:16])[0]])
    n = struct.unpack("<I", data[12:16])[0]
    binary = data[20 + n + 8:]
    prim = scene["meshes"][0]["primitives"][0]
    def view(accessor, fmt, width):
        a = scene["accessors"][accessor]
        v = scene["bufferViews"][a["bufferView"]]
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        size = struct.calcsize(fmt)
        return [struct.unpack_from(fmt, binary, start + i * size) for i in range(a["count"])]
    pos = view(prim["attributes"]["POSITION"], "<3f", 3)
    idx = [i[0] for i in view(prim["indices"], "<I", 1)]
    return pos, [idx[k:k + 3] for k in range(0, len(idx), 3)]
def volume(pos, tris):
    v = 0.0
    for a, b, c in tris:
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = pos[a], pos[b], pos[c]
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return v / 6.0
page = open(folder + "/report.html").read()
meshes = json.loads(re.search(r'id="viewer-meshes">(.*?)</script>', page, re.S).group(1))
for clump, b64 in meshes.items():
    data = base64.b64decode(b64)
    assert data == open(f"{folder}/meshes/preview/{clump}.glb", "rb").read(), clump
    pos, tris = triangles(data)
    assert len(tris) <= 4000, (clump, len(tris))
    want = volume(*triangles(open(f"{folder}/meshes/{clump}.glb", "rb").read()))
    got = volume(pos, tris)
    assert abs(got - want) <= 1e-5 * want, (clump, got, want)
print(len(meshes), "page meshes checked")
PY
check "library report: the page's meshes decimated, their volume kept" \
  /usr/bin/python3 "$work/preview_check.py" "$d"
check "run report: force chains and velocities at six checkpoints" \
  test "$(ls "$d"/run/figures/report/{force_chains,velocity}_*.svg | wc -l)" -eq 12
check "demo left no temporary file" test -z "$(find "$d" -name '.*tmp*')"

# The bed in its apparatus: `export --bed RUN` adds the container (floor and four walls, open
# top) and the plate, its underside at the plate's zero, to the placed clumps; checked against
# the run's config.toml and specimen.json (float storage: 1e-6 m).
"$bin" --quiet export "$d" --format glb --subdivisions 0 -o "$work/bed" --bed "$d/run" >/dev/null 2>"$work/err_bed"
check "export --bed RUN exits 0" test "$?" -eq 0
cat >"$work/bed_check.py" <<'PY'
import json, struct, sys, tomllib
glb, config, specimen = sys.argv[1:4]
data = open(glb, "rb").read()
scene = json.loads(data[20:20 + struct.unpack("<I", data[12:16])[0]])
box = {m["name"]: scene["accessors"][m["primitives"][0]["attributes"]["POSITION"]]
       for m in scene["meshes"]}
c = tomllib.load(open(config, "rb"))
zero = json.load(open(specimen))["plate_zero_m"]
L, W, H = c["container"]["length_m"], c["container"]["width_m"], c["container"]["height_m"]
pl, pw, pt = c["plate"]["length_m"], c["plate"]["width_m"], c["plate"]["thickness_m"]
want = {"container": ([0, 0, 0], [L, W, H]),
        "plate": ([(L - pl) / 2, (W - pw) / 2, zero], [(L + pl) / 2, (W + pw) / 2, zero + pt])}
for name, (lo, hi) in want.items():
    got = box[name]
    assert all(abs(a - b) < 1e-6 for a, b in zip(got["min"] + got["max"], lo + hi)), (name, got, lo, hi)
# The container has no lid: 5 faces, 10 triangles; the plate is closed: 12.
tris = {m["name"]: scene["accessors"][m["primitives"][0]["indices"]]["count"] // 3 for m in scene["meshes"]}
assert tris["container"] == 10 and tris["plate"] == 12, tris
PY
check "bed.glb: the container and the plate where the run had them" \
  /usr/bin/python3 "$work/bed_check.py" "$work/bed/bed.glb" "$d/run/config.toml" "$d/run/specimen.json"

finish
