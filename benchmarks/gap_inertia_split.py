"""Outlet split of the reference fracture with inertia, at the inlet speeds of 003 (report only).

    python benchmarks/gap_inertia_split.py [angle_deg]

Reference fracture (main 500 x 100 x 2 mm, branch 400 x 100 x 1 mm, X layout, mated JRC 31 walls,
seed 0), mid-surface at 2 mm, water, three outlets at 0 Pa. For each inlet speed: the steady
local-cubic-law split (no inertia) and the split after stepping the transient model with inertia
to a steady state (until the outlet flows change by < 1e-6 relative over 0.1 s).
"""

import sys
import time

import numpy as np

from roughfrac.midsurface import build_midsurface
from roughfrac.solids import FractureSpec, build_fracture
from roughfrac.walls import wall_factory
from transport.gap import GapFlow, GapMesh, Pressure, Velocity

OUT = ("outlet_main", "outlet_branch_1", "outlet_branch_2")


def main(angle):
    fr = build_fracture(FractureSpec(angle_deg=angle), wall_factory("gaussian", 5e-4, seed=0, jrc=31))
    ms = build_midsurface(fr, cell_size=2e-3)
    groups = {g: ms.group_lines(g) for g in ms.group_names if np.any(ms.line_group == ms.group_names.index(g))}
    mesh = GapMesh.from_arrays(ms.points, ms.quads, ms.aperture, groups=groups)
    print(f"angle {angle:g} deg, {mesh.n_cells} cells")
    print("| inlet [m/s] | Re_b main | split, no inertia | split, with inertia | steps | time to steady | wall time |")
    print("|---|---|---|---|---|---|---|")
    for u in (0.3, 0.5, 0.7):
        bc = {"inlet": Velocity(u), **{o: Pressure(0.0) for o in OUT}}
        flow = GapFlow(mesh, mu=1e-3, rho=1000.0, bc=bc)
        flow.solve_steady()
        q = flow.flow_rates()
        s0 = [q[o] / -q["inlet"] for o in OUT]
        dt = 0.4 * 2e-3 / (1.2 * 3 * u)
        t0, n, last, check = time.perf_counter(), 0, None, int(round(0.1 / dt))
        while True:
            flow.step(dt)
            n += 1
            if n % check == 0:
                q = np.array([flow.flow_rates()[o] for o in OUT])
                if last is not None and np.abs(q - last).max() < 1e-6 * np.abs(q).sum():
                    break
                last = q
        q = flow.flow_rates()
        s1 = [q[o] / -q["inlet"] for o in OUT]
        print(f"| {u} | {1000 * u * 2e-3 / 1e-3:.0f} | {' / '.join(f'{x:.4f}' for x in s0)} | "
              f"{' / '.join(f'{x:.4f}' for x in s1)} | {n} | {n * dt:.2f} s | {time.perf_counter() - t0:.0f} s |")


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 90.0)
