"""Gap model timings on the reference fracture (main 500 x 100 x 2 mm, branch 400 x 100 x 1 mm, 90 deg, JRC 31).

    python benchmarks/gap_timing.py            # mid-surface cell sizes 2 mm and 1 mm

Builds the fracture (mated Gaussian walls, seed 0), its mid-surface network, and times: the mesh
topology (GapMesh), the steady local-cubic-law solve (factorisation included), one transient step
(median of 20, the factorisation reused), one step with a fresh factorisation forced (what a new
void fraction costs on the direct path), and steps whose void fraction changes every step (a 2 %
dip of alpha drifting 0.3 mm a step along the main fracture: conjugate gradients preconditioned
by the earlier factorisation; median of 20, mean CG iterations).
Inlet 0.3 m/s (003's middle rate), three pressure outlets at 0 Pa, water. Measures, does not assert.
"""

import sys
import time

import numpy as np

from roughfrac.midsurface import build_midsurface
from roughfrac.solids import FractureSpec, build_fracture
from roughfrac.walls import wall_factory
from transport.gap import GapFlow, GapMesh, Pressure, Velocity


def main(sizes):
    t0 = time.perf_counter()
    fr = build_fracture(FractureSpec(), wall_factory("gaussian", 5e-4, seed=0, jrc=31))
    print(f"fracture built in {time.perf_counter() - t0:.1f} s")
    print("| cell size | cells | topology | steady solve | step (same α) | step (refactorised) | "
          "step (α changes every step; CG its) | outlet split main / b1 / b2 |")
    print("|---|---|---|---|---|---|---|---|")
    for size in sizes:
        ms = build_midsurface(fr, cell_size=size)
        groups = {g: ms.group_lines(g) for g in ms.group_names if np.any(ms.line_group == ms.group_names.index(g))}
        t0 = time.perf_counter()
        mesh = GapMesh.from_arrays(ms.points, ms.quads, ms.aperture, groups=groups, mid_offset=ms.mid_offset)
        t_mesh = time.perf_counter() - t0
        bc = {"inlet": Velocity(0.3), "outlet_main": Pressure(0.0), "outlet_branch_1": Pressure(0.0),
              "outlet_branch_2": Pressure(0.0)}
        flow = GapFlow(mesh, mu=1e-3, rho=1000.0, bc=bc)
        x = mesh.centre[:, 0]

        def dip(n):  # a 2 % dip of the fluid fraction, 20 mm wide, drifting 0.3 mm a step along x
            return 1.0 - 0.02 * np.exp(-(((x - 0.05 - 3e-4 * n) / 0.02) ** 2))

        flow.set_void_fraction(dip(0))
        t0 = time.perf_counter()
        flow.solve_steady()
        t_steady = time.perf_counter() - t0
        q = flow.flow_rates()
        dt = 0.5 * size / (1.2 * 0.3 * 3)  # well inside the Courant limit (local speeds up to ~3x the inlet)
        flow.step(dt)
        times = []
        for _ in range(20):
            t0 = time.perf_counter()
            flow.step(dt)
            times.append(time.perf_counter() - t0)
        flow._factor_key = None  # force the direct path: a fresh factorisation
        t0 = time.perf_counter()
        flow.step(dt)
        t_new = time.perf_counter() - t0
        cg_times, its = [], []
        for n in range(1, 21):
            flow.set_void_fraction(dip(n))
            t0 = time.perf_counter()
            flow.step(dt)
            cg_times.append(time.perf_counter() - t0)
            its.append(flow.pcg_iterations)
        q_in = -q["inlet"]
        split = " / ".join(f"{q[k] / q_in:.3f}" for k in ("outlet_main", "outlet_branch_1", "outlet_branch_2"))
        print(f"| {size * 1e3:g} mm | {mesh.n_cells} | {t_mesh * 1e3:.0f} ms | {t_steady * 1e3:.0f} ms | "
              f"{1e3 * np.median(times):.1f} ms | {t_new * 1e3:.0f} ms | {1e3 * np.median(cg_times):.1f} ms; "
              f"{np.mean(its):.1f} | {split} |")


if __name__ == "__main__":
    main([float(s) for s in sys.argv[1:]] or [2e-3, 1e-3])
