"""A suspension settling in a rough slot with flow, on the 3-D volume-averaged fluid model.

    python examples/settling_in_rough_slot.py [-o settling/] [--duration 0.4]

A 40 x 10 x 2 mm slot between mated JRC-31-like Gaussian walls (roughfrac), water-like 5 cP
fluid entering at 0.1 m/s; for the first 0.05 s 0.6 mm grains are injected at 6 lb/gal, then
clean fluid only, and the suspension settles while the flow drags it along
(``examples/settling_slot.toml``, ``fluid.model = "volume"``: the 3-D solver on a tetrahedral
mesh, grains spread onto it by a Gaussian kernel; 10 DEM steps a fluid step: ``run.dem_steps_per_fluid_step =
"auto"`` runs it in a fifth of the time, with the mean grain height 6–13 % higher at 0.1–0.16 s and within 4 %
from 0.22 s, docs/performance.md). Writes ``settling/`` (a ``transport run``
folder: ``snapshots/fluid_*.vtu`` cell fields U, p, alpha, wall_shear, vorticity and
``snapshots/grains_*.vtu`` — ParaView and pyvista open both —, ``deposition.csv``,
``metrics.json``, ``deposition_map.png``) and ``settling/settling.png`` (grains deposited and mean
grain height against time).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from transport.cli import main as transport

HERE = Path(__file__).parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", default="settling")
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the config's 0.4)")
    args = ap.parse_args(argv)
    cmd = ["run", str(HERE / "settling_slot.toml"), "-o", args.out, "--force"]
    if args.duration is not None:
        cmd += ["--duration", str(args.duration)]
    code = transport(cmd)
    if code:
        return code
    out = Path(args.out)
    with open(out / "deposition.csv") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time_s"]) for r in rows])
    n_dep = np.array([int(r["main_n_deposited"]) for r in rows])
    for r in rows:
        print(f"t = {float(r['time_s']):.3f} s  deposited {r['main_n_deposited']:>4}  bed top "
              f"{float(r['main_max_height_m']) * 1e3:.2f} mm")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return 0
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(t, n_dep, "o-")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("grains deposited")
    ax.set_title("suspension settling in a rough slot (3-D fluid model)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "settling.png", dpi=110)
    print(f"figure: {out / 'settling.png'}; VTK: {out / 'snapshots'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
