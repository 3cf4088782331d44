"""python/pebbledem.py on a real run folder and a clump library, each figure against a second
source in the folder: the curve's peak against the metadata's, the bed's rows against the
specimen's clump count, Table 2's rows against the checkpoints' files, the library's spheres
against its clump JSONs, and a format-1 metadata.json (every note as text) read as the format 2
one. Usage: check_reader.py RUN LIBRARY (exits non-zero on the first mismatch)."""

import json
import os
import sys
import shutil
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "python"))
import pebbledem  # noqa: E402

run_folder, library_folder = sys.argv[1], sys.argv[2]

run = pebbledem.read_run(run_folder)
assert list(run.curve.columns[:3]) == ["strain_percent", "penetration_mm", "pressure_kPa"], run.curve.columns
# pressure_strain.csv holds the pressure to 6 decimals (kPa), the metadata the double.
assert abs(run.curve.pressure_kPa.max() - run.notes["peak_pressure_kPa"]) <= 5e-7 + 1e-12 * run.notes["peak_pressure_kPa"], (
    run.curve.pressure_kPa.max(), run.notes["peak_pressure_kPa"])
assert len(run.bed) == run.specimen["clumps"] == run.notes["clumps"], (len(run.bed), run.specimen["clumps"])
assert run.checkpoints == ["0.00", "1.13", "2.26", "3.39", "4.52", "5.65"], run.checkpoints
assert list(run.contact_forces.strain_percent) == [float(s) for s in run.checkpoints], run.contact_forces
last = run.checkpoint("5.65")
between_clumps = last.contacts[last.contacts.kind == "clump"]
assert len(between_clumps) == int(run.contact_forces.contacts.iloc[-1]), (
    len(between_clumps), run.contact_forces.contacts.iloc[-1])
assert abs(last.force_pdf.probability.sum() - 1.0) < 1e-6, last.force_pdf.probability.sum()
# The strain as a number names the same checkpoint.
assert run.checkpoint(5.65).contacts.equals(last.contacts)
assert isinstance(run.validity["valid"], bool)
try:
    run.checkpoint("9.99")
    raise AssertionError("a checkpoint the run does not have was read")
except KeyError as e:
    assert "no checkpoint '9.99'" in str(e), e
try:
    run.checkpoint(9.99)
    raise AssertionError("a checkpoint the run does not have was read")
except KeyError as e:
    assert "no checkpoint '9.99'" in str(e), e

# A format-1 metadata.json: the same notes as text, read back as numbers and booleans.
with tempfile.TemporaryDirectory() as old:
    old_run = os.path.join(old, "run")
    shutil.copytree(run_folder, old_run, ignore=shutil.ignore_patterns("vtk", "checkpoint", "specimen"))
    m = dict(run.metadata)
    m["format_version"] = 1
    m["notes"] = {k: ("yes" if v is True else "no" if v is False else str(v)) if v is not None else "inf"
                  for k, v in run.notes.items()}
    with open(os.path.join(old_run, "metadata.json"), "w") as f:
        json.dump(m, f)
    again = pebbledem.read_run(old_run)
    for k, v in run.notes.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            assert again.notes[k] == v, (k, again.notes[k], v)
        elif isinstance(v, bool):
            assert again.notes[k] is v, (k, again.notes[k], v)

lib = pebbledem.read_library(library_folder)
index = json.load(open(os.path.join(library_folder, "library.json")))
assert len(lib.clumps) == len(index["clumps"]), (len(lib.clumps), len(index["clumps"]))
total = sum(len(json.load(open(os.path.join(library_folder, name)))["spheres"]) for name in index["clumps"])
assert len(lib.spheres) == total == lib.clumps.spheres.sum(), (len(lib.spheres), total)
assert (lib.spheres.radius_m > 0).all()
print(f"reader: run of {len(run.bed)} clumps, {len(run.curve)} curve rows, "
      f"{len(run.checkpoints)} checkpoints; library of {len(lib.clumps)} clumps, {total} spheres")
