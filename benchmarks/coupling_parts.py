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
sub-steps, whatever the passes over grains cost. Measures, does not assert.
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
from transport.dem.insertion import random_fill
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
    ap.add_argument("--bed-file", type=Path, default=None, help="with --state bed: the settled grains (read)")
    args = ap.parse_args(argv)
    cfg = co.config("volume", "diffusion")
    sim = build_simulation(cfg, _geometry(cfg))
    r, n = 0.2e-3, 20000
    if args.state == "bed":
        if args.bed_file is None or not args.bed_file.exists():
            raise SystemExit("--state bed needs --bed-file from coupling_overhead.py --state bed --bed-file F")
        saved = np.load(args.bed_file)
        pos, vel = saved["pos"], saved["vel"]
    else:
        lo, hi = np.array([5e-3, -0.75e-3, 1e-3]), np.array([95e-3, 0.75e-3, 19e-3])
        pos, vel = random_fill(lo, hi, np.full(n, r), rng=np.random.default_rng(0)), np.zeros((n, 3))
    sim.dem.insert_spheres(pos, vel, np.zeros_like(pos), np.full(len(pos), r))
    sim.couple()
    sim.fluid.solver.solve_steady()

    calls, originals = {}, []
    for key, owner, name, label in PASSES:
        originals.append((owner, name, _timed(calls, owner, name, key)))
    loop = {"couple": [], "apply": [], "dem": []}
    try:
        for k in range(5 + args.steps):
            if k == 5:
                calls.clear()
            t0 = time.perf_counter()
            sim.couple()
            t1 = time.perf_counter()
            sim.fluid.step(sim.dt)
            t2 = time.perf_counter()
            sim.apply_fluid_forces()
            t3 = time.perf_counter()
            sim.dem.run(sim.n_sub)
            t4 = time.perf_counter()
            sim.time += sim.dt
            if k >= 5:
                loop["couple"].append(t1 - t0)
                loop["apply"].append(t3 - t2)
                loop["dem"].append(t4 - t3)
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
    floor = (2 * t1 + 2 * t4) / 1e3
    print(f"\nalone: a smoothing of one column {t1:.0f} us ({kern.n_sweeps} sweeps; one sweep {s1:.1f} us), of four "
          f"columns {t4:.0f} us (one sweep {s4:.1f} us)")
    print(f"the smoothings' floor, 2 x one column + 2 x four columns = {floor:.2f} ms = {floor / med['dem']:.1%} of the "
          f"DEM's {sim.n_sub} sub-steps (the issue's budget for all of the coupling: 30 %)")


if __name__ == "__main__":
    main()
