"""Where the 3-D diffusion kernel's coupling spends its time, and the floor its smoothings set.

    python benchmarks/coupling_parts.py [--steps 20] [--state suspension|bed --bed-file BED.npz]

The state, mesh and settings of ``benchmarks/coupling_overhead.py --model volume --spread diffusion`` (20 000
grains of 0.4 mm, 7 360 cells, 10 DEM steps per fluid step). Two measurements:

1. **In the run.** The same loop as ``coupling_overhead.py`` (couple, fluid step, apply, DEM), with each pass
   of ``couple()`` and ``apply_fluid_forces()`` timed where it is called (``time.perf_counter`` around the
   wrapped call): the grains' cells, the two spreads (deposit and smoothing), the smoothing of α, Di Felice
   with its gathers, and ``kernel_forces`` (the smoothing of ``U`` and the forces). Medians per fluid step.
2. **Alone.** The smoothing of a random field of one column and of four, 10 sweeps each as the run takes
   them (``DiffusionKernel.smooth``), and one sweep alone, each timed 200 times back to back.

It then prints the floor the smoothings set: a fluid step takes two smoothings of one column (the solid
volume, α) and two of four (``K`` with ``K u_p``, and ``U``), so ``2 t_1 + 2 t_4`` against the DEM's 10
sub-steps, whatever the passes over grains cost; and those passes: the cells, Di Felice, ``kernel_forces``
less the four-column smoothing in it, and the two deposits (timed alone, at the grains' cells). Measures,
does not assert.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import coupling_overhead as co
from transport.cli import _geometry
from transport.coupling import diffusion as _diffusion
from transport import fluid_models as _fm
from transport.runner import build_simulation

PASSES = (("cells", _fm.VolumeModel, "_own_cells", "the grains' cells (tracked)"),
          ("spread", _diffusion.DiffusionKernel, "spread", "spread: deposit + smoothing (V_p; K, K u_p)"),
          ("smooth", _diffusion.DiffusionKernel, "smooth", "smoothing of a cell field (alpha; U)"),
          ("drag", _fm._kx, "kernel_drag", "Di Felice with its gathers"),
          ("forces", _fm.VolumeModel, "kernel_forces", "kernel_forces (S U and the forces)"))


def _timed(calls, owner, name, label):
    """Wrap ``owner.name`` so each call's wall time is appended to ``calls[label]``; returns the original."""
    original = getattr(owner, name)

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = original(*args, **kwargs)
        calls.setdefault(label, []).append(time.perf_counter() - t0)
        return out

    setattr(owner, name, timed)
    return original


def _median_us(f, reps=200):
    f()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--state", choices=("suspension", "bed"), default="suspension")
    ap.add_argument("--bed-file", type=Path, default=None,
                    help="with --state bed: the settled grains, read if the file exists, else settled and written")
    args = ap.parse_args(argv)
    cfg = co.config("volume", "diffusion")
    sim = build_simulation(cfg, _geometry(cfg))
    co.place_grains(sim, 20000, args.state, args.bed_file)
    sim.couple()
    sim.fluid.solver.solve_steady()

    calls, originals = {}, []
    for key, owner, name, label in PASSES:
        originals.append((owner, name, _timed(calls, owner, name, key)))
    try:
        loop = co.time_steps(sim, args.steps, on_warm=calls.clear)
    finally:
        for owner, name, original in originals:
            setattr(owner, name, original)
    med = {key: statistics.median(v) * 1e3 for key, v in loop.items()}
    per_step = {key: sum(v) / args.steps * 1e3 for key, v in calls.items()}
    kern = sim.fluid.diffusion
    print(f"{sim.dem.n_grains} grains ({args.state}), {kern.n_cells} cells, {kern.n_sweeps} sweeps a smoothing, "
          f"{sim.n_sub} DEM steps per fluid step; {args.steps} fluid steps\n")
    print("| pass (in the run) | calls per fluid step | ms per fluid step |")
    print("|---|---|---|")
    for key, _, _, label in PASSES:
        print(f"| {label} | {len(calls.get(key, [])) / args.steps:g} | {per_step.get(key, 0.0):.3f} |")
    print(f"| couple() + apply_fluid_forces(), medians | | {med['couple'] + med['apply']:.3f} |")
    print(f"| DEM, {sim.n_sub} sub-steps, median | | {med['dem']:.3f} |")

    rng = np.random.default_rng(1)
    one, four = rng.random((kern.n_cells, 1)), rng.random((kern.n_cells, 4))
    out1, out4 = np.empty_like(one), np.empty_like(four)
    s1 = _median_us(lambda: _diffusion._dk._sweep_one(one, kern.nb_start, kern.nb_cell, kern.nb_coef, out1))
    s4 = _median_us(lambda: _diffusion._dk._sweep(four, kern.nb_start, kern.nb_cell, kern.nb_coef, out4))
    t1 = _median_us(lambda: kern.smooth(one))  # as the run calls it: a new buffer each time (smoothing the same
    t4 = _median_us(lambda: kern.smooth(four))  # buffer over and over would run into subnormal differences)
    own = sim.fluid._own_cells(sim.dem.pos)[0]
    volume, kq = np.full((len(own), 1), 4.0 / 3.0 * np.pi * co.RADIUS**3), rng.random((len(own), 4))
    d1 = _median_us(lambda: _diffusion._dk.deposit_intensive(own, volume, kern.cell_volume, out1))
    d4 = _median_us(lambda: _diffusion._dk.deposit_intensive(own, kq, kern.cell_volume, out4))
    floor = (2 * t1 + 2 * t4) / 1e3
    grains = per_step["cells"] + per_step["drag"] + per_step["forces"] - t4 / 1e3 + (d1 + d4) / 1e3
    print(f"\nalone: a smoothing of one column {t1:.0f} us ({kern.n_sweeps} sweeps; one sweep {s1:.1f} us), of four "
          f"columns {t4:.0f} us (one sweep {s4:.1f} us); the deposits of the grains' V_p and of four columns "
          f"{d1:.0f} and {d4:.0f} us")
    print(f"the smoothings' floor, 2 x one column + 2 x four columns = {floor:.2f} ms = {floor / med['dem']:.1%} of the "
          f"DEM's {sim.n_sub} sub-steps (the issue's budget for all of the coupling: 30 %)")
    print(f"the passes over the grains (cells, Di Felice, kernel_forces less a four-column smoothing, the two deposits "
          f"alone) = {grains:.2f} ms = {grains / med['dem']:.1%} of the DEM")


if __name__ == "__main__":
    main()
