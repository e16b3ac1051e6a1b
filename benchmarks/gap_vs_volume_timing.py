"""Fluid cost of the two models on the reference fracture (90°, JRC 31): gap model against the 3-D solver.

    python benchmarks/gap_vs_volume_timing.py [--cell-size 2e-3] [--layers 8] [--steps 5]

The reference fracture (main 500 x 100 x 2 mm, branch 400 x 100 x 1 mm, X layout, mated Gaussian
walls of JRC 31, seed 0) is meshed twice at the same in-plane size: its mid-surface network for
the gap model (``transport.gap``) and the layered mesh (``roughfrac.junction``: prisms across
both gaps, hexahedra in the junction) for the 3-D solver (``transport.fluid``), with the settings
``transport run`` uses (first-order upwind, 4 PISO correctors). Both carry the run's clean fluid
(5 cP, 0.3 m/s at the inlet, three outlets at 0 Pa) and step at the coupled run's fluid step,
10 DEM steps of 3.2e-6 s (the quick example's automatic DEM step). A coupled run changes the void
fraction at every fluid step, so each timed step first sets a new void fraction: a 2 % dip of
alpha drifting along the main fracture. Prints cells, median time per fluid step, the fluid time
per simulated second (at 31 250 fluid steps per second), the ratio, and the 3-D solver's CG
iterations per pressure solve. Measures, does not assert.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from roughfrac.junction import layered_fracture_mesh
from roughfrac.layered import write_layered_msh
from roughfrac.midsurface import build_midsurface
from roughfrac.solids import FractureSpec, build_fracture
from roughfrac.walls import wall_factory
from transport.fluid.mesh import read_fv_mesh
from transport.fluid.solver import FluidSolver
from transport.gap import GapFlow, GapMesh, Pressure, Velocity

MU, RHO, U_IN = 5e-3, 998.2, 0.3
DT = 10 * 3.2e-6
OUTLETS = ("outlet_main", "outlet_branch_1", "outlet_branch_2")


def _dip(x, step):
    """Void fraction with a 2 % dip 10 mm wide whose centre moves 0.3 mm per step along x."""
    centre = 0.05 + 3e-4 * step
    return 1.0 - 0.02 * np.exp(-(((x - centre) / 0.01) ** 2))


def _median_step(stepper, n):
    times = []
    for k in range(n + 1):
        t = time.perf_counter()
        stepper(k)
        if k:  # the first step builds what later steps reuse
            times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), max(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell-size", type=float, default=2e-3, help="in-plane size of both meshes [m]")
    ap.add_argument("--layers", type=int, default=8, help="cells across the gaps of the layered mesh")
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args(argv)
    spec = FractureSpec()
    make = wall_factory("gaussian", 5e-4, seed=0, jrc=31)
    built = {}

    def remember(length, height, aperture, x0, which):
        built[which] = make(length, height, aperture, x0, which)
        return built[which]

    fr = build_fracture(spec, remember)
    step = int(round(args.cell_size / 5e-4))

    mid = build_midsurface(fr, cell_size=args.cell_size)
    groups = {n: mid.lines[mid.line_group == k] for k, n in enumerate(mid.group_names)}
    gm = GapMesh.from_arrays(mid.points, mid.quads, mid.aperture, groups=groups, mid_offset=mid.mid_offset)
    inlet_area = spec.height * spec.main_aperture
    unit = GapFlow(gm, mu=MU, rho=RHO, bc={"inlet": Velocity(1.0), **{o: Pressure(0.0) for o in OUTLETS}})
    unit.solve_steady()
    u_edge = U_IN * inlet_area / -unit.flow_rates()["inlet"]
    gap = GapFlow(gm, mu=MU, rho=RHO, bc={"inlet": Velocity(u_edge), **{o: Pressure(0.0) for o in OUTLETS}})
    gap.solve_steady()
    gx = gm.centre[:, 0]

    def gap_step(k):
        gap.set_void_fraction(_dip(gx, k))
        gap.step(DT)

    g_med, g_min, g_max = _median_step(gap_step, args.steps)

    t = time.perf_counter()
    mesh = layered_fracture_mesh(spec, built["main"].subsampled(step), built["branch"].subsampled(step), args.layers)
    with tempfile.TemporaryDirectory() as tmp:
        write_layered_msh(mesh, Path(tmp) / "fracture.msh")
        fv = read_fv_mesh(Path(tmp) / "fracture.msh")
    t_mesh = time.perf_counter() - t
    solver = FluidSolver(fv, RHO, MU, inlet_flow_rate=U_IN * inlet_area, outlet_pressure=0.0, n_correctors=4,
                         convection="upwind")
    vx = fv.cell_centre[:, 0]

    iterations = []

    def volume_step(k):
        solver.set_void_fraction(_dip(vx, k))
        iterations.append(solver.step(DT).pressure_iterations)

    v_med, v_min, v_max = _median_step(volume_step, args.steps)
    per_second = 1.0 / DT
    print(f"reference fracture, 90 deg, JRC 31; in-plane {args.cell_size * 1e3:g} mm; fluid step {DT:.3g} s "
          f"({per_second:.0f} per simulated second)\n")
    print("| model | cells | time per fluid step [s] (median; min-max) | fluid time per simulated second [h] |")
    print("|---|---|---|---|")
    print(f"| gap (mid-surface) | {gm.n_cells} | {g_med:.4f} ({g_min:.4f}-{g_max:.4f}) | {g_med * per_second / 3600:.2f} |")
    print(f"| 3-D ({args.layers} layers; mesh built in {t_mesh:.0f} s) | {fv.n_cells} | {v_med:.3f} "
          f"({v_min:.3f}-{v_max:.3f}) | {v_med * per_second / 3600:.1f} |")
    print(f"\n3-D / gap time per fluid step: {v_med / g_med:.0f}x")
    print("3-D CG iterations per pressure solve, step by step: " + "; ".join(map(str, iterations)))


if __name__ == "__main__":
    main()
