"""Bed heights of two dune runs under several deposit definitions (gap model against 3-D, issue 7).

    python benchmarks/dune_bed_metrics.py RUN_A RUN_B [--speeds 0.01 0.05] [--phi-bed 0.4] [--every 0.1]

RUN_A and RUN_B are output folders of ``transport run`` (``benchmarks/dune_equilibrium.py`` writes
them) with grain snapshots. For each snapshot time that both have, prints the main segment's maximum
bed height with the deposit speed threshold at each ``--speeds`` value (the run's own metric is
0.01 m/s), and a speed-independent height: per 2 mm column, the top of the run of 0.5 mm bins from
the floor up whose solid fraction is at least ``--phi-bed``; the mean over the columns away from the
two ends. The last columns are B / A - 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import re
from pathlib import Path

import meshio
import numpy as np

from transport.metrics import deposition
from transport.runconfig import load_config


def _snapshots(run: Path):
    """(time [s], points, velocity, radius) of each non-empty grain snapshot, time from the step index."""
    cfg = load_config(run / "config.toml")
    per = cfg.run.dem_steps_per_fluid_step if cfg.fluid is not None else 1
    for f in sorted(glob.glob(str(run / "snapshots" / "grains_*.vtu"))):
        try:
            m = meshio.read(f)
        except ValueError:  # meshio cannot read an empty compressed block
            continue
        if len(m.points):
            step = int(re.findall(r"(\d+)\.vtu$", f)[0])
            yield step * per * cfg.run.dt, m.points, m.point_data["velocity"], m.point_data["radius"]


def column_bed_top(p, r, layout, *, dx=2e-3, dz=0.5e-3, phi_bed=0.4) -> np.ndarray:
    """Per column of width ``dx`` along the main segment: the height [m] of the run of ``dz`` bins from
    the floor up whose solid fraction (grain volume by centre / bin volume) is at least ``phi_bed``."""
    L, H, w = layout.segment_length("main"), layout.height, layout.segment_aperture("main")
    sel = (p[:, 0] >= 0) & (p[:, 0] < L)
    p, r = p[sel], r[sel]
    nx, nz = int(round(L / dx)), int(round(H / dz))
    ix = np.clip((p[:, 0] / dx).astype(int), 0, nx - 1)
    iz = np.clip((p[:, 2] / dz).astype(int), 0, nz - 1)
    vol = np.zeros((nx, nz))
    np.add.at(vol, (ix, iz), 4.0 / 3.0 * np.pi * r**3)
    dense = vol / (dx * dz * w) >= phi_bed
    first_loose = np.where(dense.all(axis=1), nz, np.argmin(dense, axis=1))
    return first_loose * dz


def heights(run: Path, speeds, phi_bed: float) -> dict:
    cfg = load_config(run / "config.toml")
    layout = cfg.layout()
    out = {}
    for t, p, v, r in _snapshots(run):
        mass = np.ones(len(r))  # the heights do not use the mass
        row = []
        for s in speeds:
            d = deposition(p, v, r, mass, layout, bin_width=cfg.metrics.bin_width,
                           criteria=dataclasses.replace(cfg.metrics.criteria, speed=s))
            row.append(d["main"].profile.max_height)
        tops = column_bed_top(p, r, layout, phi_bed=phi_bed)
        row.append(float(tops[2:-2].mean()))
        out[round(t, 6)] = row
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a", type=Path)
    ap.add_argument("run_b", type=Path)
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.01, 0.05])
    ap.add_argument("--phi-bed", type=float, default=0.4)
    ap.add_argument("--every", type=float, default=0.1, help="print one row per this many seconds")
    args = ap.parse_args(argv)
    a = heights(args.run_a, args.speeds, args.phi_bed)
    b = heights(args.run_b, args.speeds, args.phi_bed)
    names = [f"max h, v<{s * 1e3:g} mm/s" for s in args.speeds] + [f"mean column top, phi>={args.phi_bed:g}"]
    print(f"A = {args.run_a}, B = {args.run_b}; heights in mm")
    print("t [s] | " + " | ".join(f"{n}: A / B / B/A-1" for n in names))
    next_t = 0.0
    for t in sorted(set(a) & set(b)):
        if t + 1e-9 < next_t:
            continue
        next_t = t + args.every
        cells = [f"{x * 1e3:.2f} / {y * 1e3:.2f} / {(y / x - 1) * 100 if x > 0 else float('nan'):+.0f} %"
                 for x, y in zip(a[t], b[t])]
        print(f"{t:.2f} | " + " | ".join(cells))


if __name__ == "__main__":
    main()
