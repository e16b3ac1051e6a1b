"""Where the steps of a DEM run go, step by step (figures in docs/performance.md, session 8).

    python benchmarks/dem_steps.py CHECKPOINT.npz [STEPS] [REPEATS]

``CHECKPOINT`` is a slot-settle state written by ``DEM.save_checkpoint`` (cdt rolling; e.g. after
12 000 steps of ``transport.bench.slot_settle``). Runs the loop body of ``DEM._run`` (rebuild or
inner refresh, then ``_forces``) with a clock around each part, and prints per step: the total,
the median, mean and p90 of the steps with neither, the rebuilds and the pair pass after them, the
relisting steps, and the time outside the timed parts. Measures, does not assert.
"""

import sys
import time

import numpy as np

from transport.bench.slot_settle import MATERIAL_ARGS
from transport.config import Material
from transport.dem import DEM
from transport.dem import _kernels as K


def main(path, n_steps=2000, repeats=3):
    material = Material(density=2500.0, rolling_model="cdt", **MATERIAL_ARGS)
    for _ in range(repeats):
        d = DEM.load_checkpoint(path, material)
        d.run(5)
        K.kick(d.vel, d.omega, d.force, d.torque, d.mass, d.inertia, d.body, d.dt, 0.5)
        far, near = K.drift(d.pos, d.vel, d.body, d.dt, d.ref, d.skin, d.iref, d._inner_trigger)
        t_list, t_forces, kind = np.zeros(n_steps), np.zeros(n_steps), np.zeros(n_steps, np.int64)
        t_start = time.perf_counter()
        for step in range(n_steps):
            t0 = time.perf_counter()
            if far:
                d._rebuild()
                kind[step] = 2
            elif near:
                d._refresh_inner()
                kind[step] = 1
            t1 = time.perf_counter()
            _, _, _, far, near = d._forces(1.0)
            t_list[step], t_forces[step] = t1 - t0, time.perf_counter() - t1
        total = time.perf_counter() - t_start
        ms = 1e3
        plain, relist, rebuilt = t_forces[kind == 0], t_forces[kind == 1], t_forces[kind == 2]
        med = np.median(plain)
        print(f"{ms * total / n_steps:.3f} ms a step | plain {plain.size}: median {ms * med:.3f} mean "
              f"{ms * plain.mean():.3f} p90 {ms * np.percentile(plain, 90):.3f} | relisting {relist.size}: "
              f"{ms * relist.mean() if relist.size else 0:.3f} | rebuilds {rebuilt.size}: "
              f"{ms * t_list[kind == 2].mean() if rebuilt.size else 0:.2f} + pass {ms * rebuilt.mean() if rebuilt.size else 0:.3f}"
              f" | a step: rebuilds {ms * t_list.sum() / n_steps:.3f}, relisting extra "
              f"{ms * (relist - med).sum() / n_steps:.3f}, untimed {ms * (total - t_list.sum() - t_forces.sum()) / n_steps:.4f}")


if __name__ == "__main__":
    main(sys.argv[1], *(int(a) for a in sys.argv[2:4]))
