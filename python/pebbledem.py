"""Read pebbledem's folders into pandas DataFrames.

    import pebbledem
    run = pebbledem.read_run("demo-out/run")
    run.curve.plot(x="strain_percent", y="pressure_kPa")
    run.metadata["validity"], run.notes["porosity"]
    run.checkpoint("3.39").contacts            # every contact at 3.39 % strain
    lib = pebbledem.read_library("demo-out")
    lib.clumps, lib.spheres                    # one row a clump, one row a sphere
    study = pebbledem.read_study("size-study")
    study.runs, study.summary, study.curves

Units are those the column names say (SI unless a suffix says otherwise: _mm, _kPa, _percent).
Needs pandas (Debian: python3-pandas); tomllib is Python's own from 3.11.
"""

import json
import os
import re
import tomllib
from types import SimpleNamespace

import pandas as pd

__all__ = ["read_run", "read_library", "read_study", "metadata_notes"]


def _csv(folder, name):
    path = os.path.join(folder, name)
    return pd.read_csv(path) if os.path.isfile(path) else None


def _json(folder, name):
    path = os.path.join(folder, name)
    if not os.path.isfile(path):
        return None
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def metadata_notes(metadata):
    """The notes of a metadata.json as numbers and booleans. Format 2 writes them so; format 1
    wrote every note as text ("0.4237", "yes"), which is converted here."""
    notes = dict(metadata.get("notes", {}))
    if metadata.get("format_version", 1) >= 2:
        return notes
    for key, value in notes.items():
        if not isinstance(value, str):
            continue
        if value in ("yes", "no") or value.startswith("yes "):
            notes[key] = value.startswith("yes")
            continue
        try:
            number = float(value)
        except ValueError:
            continue
        notes[key] = int(number) if re.fullmatch(r"-?\d+", value) else number
    return notes


_CHECKPOINT = re.compile(r"^force_pdf_(\d+\.\d+)\.csv$")


def read_run(folder):
    """A run folder of `pebbledem simulate`: config (dict), metadata (dict), notes (dict of
    numbers), validity (dict), specimen (dict), curve (pressure_strain.csv), contact_forces
    (Table 2, one row a checkpoint), porosity_profile, bed (specimen_clumps.csv), checkpoints
    (their strain labels, sorted by strain) and checkpoint(label): its contacts, force_pdf and
    directions (label the text "3.39" or the number 3.39)."""
    if not os.path.isfile(os.path.join(folder, "pressure_strain.csv")):
        raise FileNotFoundError(f"{folder}: no pressure_strain.csv: not a run folder")
    metadata = _json(folder, "metadata.json") or {}
    config_path = os.path.join(folder, "config.toml")
    config = {}
    if os.path.isfile(config_path):
        with open(config_path, "rb") as f:
            config = tomllib.load(f)
    labels = sorted(
        (m.group(1) for m in map(_CHECKPOINT.match, os.listdir(folder)) if m), key=float
    )

    def checkpoint(label):
        # A strain as a number (3.39) names the checkpoint written "3.39".
        if not isinstance(label, str):
            near = [k for k in labels if abs(float(k) - float(label)) < 5e-3]
            label = near[0] if len(near) == 1 else f"{float(label):.2f}"
        if label not in labels:
            raise KeyError(f"{folder}: no checkpoint {label!r}; it has {', '.join(labels)}")
        return SimpleNamespace(
            strain_percent=float(label),
            contacts=_csv(folder, f"contacts_{label}.csv"),
            force_pdf=_csv(folder, f"force_pdf_{label}.csv"),
            directions=_csv(folder, f"directions_{label}.csv"),
        )

    return SimpleNamespace(
        folder=folder,
        config=config,
        metadata=metadata,
        notes=metadata_notes(metadata),
        validity=metadata.get("validity"),
        specimen=_json(folder, "specimen.json"),
        curve=_csv(folder, "pressure_strain.csv"),
        contact_forces=_csv(folder, "contact_forces.csv"),
        porosity_profile=_csv(folder, "porosity_profile.csv"),
        bed=_csv(folder, "specimen_clumps.csv"),
        checkpoints=labels,
        checkpoint=checkpoint,
    )


def read_library(folder):
    """A clump library folder: clumps (one row a clump: id, builder, spheres, dimensions_mm,
    volume_m3, the principal inertia over density, validation status), spheres (one row a
    sphere: clump_id, x_m, y_m, z_m, radius_m, body frame), validation (validation.csv) and
    the library index (library.json)."""
    index = _json(folder, "library.json")
    if index is None:
        raise FileNotFoundError(f"{folder}: no library.json: not a clump library")
    rows, spheres = [], []
    for name in index.get("clumps", []):
        path = os.path.normpath(os.path.join(folder, name))
        if os.path.isabs(name) or not path.startswith(os.path.normpath(folder) + os.sep):
            raise ValueError(f"{folder}/library.json: {name!r} is not a path inside the library")
        with open(path, encoding="utf-8") as f:
            c = json.load(f)
        d = c.get("dimensions_mm", {})
        inertia = c.get("inertia_over_density_m5", [None, None, None])
        rows.append(
            {
                "id": c["id"],
                "builder": c.get("builder"),
                "spheres": len(c["spheres"]),
                "length_mm": d.get("length"),
                "width_mm": d.get("width"),
                "height_mm": d.get("height"),
                "volume_m3": c["volume_m3"],
                "ixx_over_density_m5": inertia[0],
                "iyy_over_density_m5": inertia[1],
                "izz_over_density_m5": inertia[2],
                "validation": (c.get("validation") or {}).get("status"),
            }
        )
        for k, (x, y, z, r) in enumerate(c["spheres"]):
            spheres.append({"clump_id": c["id"], "sphere": k, "x_m": x, "y_m": y, "z_m": z,
                            "radius_m": r})
    return SimpleNamespace(
        folder=folder,
        index=index,
        clumps=pd.DataFrame(rows),
        spheres=pd.DataFrame(spheres),
        validation=_csv(folder, "validation.csv"),
    )


def read_study(folder):
    """A folder of `pebbledem study` or `pebbledem calibrate`: runs (one row a run: its value,
    seed, peak, RMSE where calibrated, validity), summary (the means over seeds), curves (every
    run's curve, long form), contact_forces, force_pdf and directions (every run's, long form),
    and metadata."""
    kind = "calibration" if os.path.isfile(os.path.join(folder, "calibration.csv")) else "study"
    runs = _csv(folder, f"{kind}.csv")
    if runs is None:
        raise FileNotFoundError(f"{folder}: no study.csv or calibration.csv: not a study folder")
    return SimpleNamespace(
        folder=folder,
        kind=kind,
        runs=runs,
        summary=_csv(folder, f"{kind}_summary.csv"),
        curves=_csv(folder, "study_curves.csv"),
        contact_forces=_csv(folder, "study_contact_forces.csv"),
        force_pdf=_csv(folder, "study_force_pdf.csv"),
        directions=_csv(folder, "study_directions.csv"),
        coefficients=_csv(folder, "coefficients.csv"),
        metadata=_json(folder, "metadata.json"),
    )
