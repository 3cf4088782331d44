#!/usr/bin/env python3
"""How much of a run's misfit to the laboratory curve is the plate's seating.

The laboratory curve (the paper's Table 1, eq. (5)) rises slowly at first (0.3 kPa at 0.5 %),
as a plate seating on an unlevelled surface does; a DEM specimen levelled by a lid carries the
plate from its first millimetre. For each run folder this prints the RMSE against the
laboratory curve on the calibration's grid (0 to 5.65 % in steps of 0.01 %, the run's pressure at
the nearest row) with the run's curve moved right by a seating strain d (pressure 0 before d),
for d from 0 to 3 %, and the d that fits best. d = 0 is the calibration's own RMSE. Where the run
has its metadata.json, it also prints the seating its own surface gives, not fitted: the plate's
zero (the highest sphere under it) less the mean surface under it, over the layer, which is the
shift of a plate whose zero is the surface's mean, and the RMSE at that d.

    bench/seating_shift.py RUN [RUN...]
"""
import csv
import json
import os
import sys

LAB = [0.02614, -0.1935, -0.02807, 3.908, -2.677, 0.6594]  # x^5 ... x^0, x in %, kPa


def lab(x):
    return sum(c * x ** (5 - i) for i, c in enumerate(LAB))


def main(runs):
    if not runs:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    for run in runs:
        with open(f"{run}/pressure_strain.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        xs = [float(r["strain_percent"]) for r in rows]
        ps = [float(r["pressure_kPa"]) for r in rows]

        def pressure(x):
            if x <= 0.0:
                return 0.0
            j = min(range(len(xs)), key=lambda k: abs(xs[k] - x))
            return ps[j]

        def rmse(d):
            se = sum((pressure(i / 100.0 - d) - lab(i / 100.0)) ** 2 for i in range(566))
            return (se / 566) ** 0.5

        fits = [(tenth / 10.0, rmse(tenth / 10.0)) for tenth in range(31)]
        best = min(fits, key=lambda f: f[1])
        shown = " ".join(f"{d:.1f}%:{r:.1f}" for d, r in fits if abs(d * 2 - round(d * 2)) < 1e-9)
        line = f"{run}: RMSE (kPa) by seating strain {shown}; best {best[1]:.1f} kPa at {best[0]:.1f} %"
        meta = os.path.join(run, "metadata.json")
        if os.path.exists(meta):
            with open(meta) as f:
                notes = json.load(f)["notes"]
            with open(os.path.join(run, "config.toml")) as f:
                layer_mm = next((1e3 * float(l.split("=")[1]) for l in f
                                 if l.strip().startswith("layer_thickness_m")), 88.5)
            d_geo = 100.0 * (notes["plate_zero_mm"] - notes["surface_mean_under_plate_mm"]) / layer_mm
            line += f"; zero at the surface's mean: d = {d_geo:.2f} %, RMSE {rmse(d_geo):.1f} kPa"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
