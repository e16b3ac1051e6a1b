"""One PISO step (momentum predictor + two pressure correctors) on a ~50k-cell hexahedral slot.

    python benchmarks/fluid_piso_step.py [--cells-across 10] [--steps 10] [--pressure-tol 1e-10]

(The solver's Krylov loops are compiled and avoid BLAS; OMP_NUM_THREADS=1 still helps numpy elsewhere on a
busy machine.)

Prints the median wall time of a step and of its parts (momentum assembly, momentum solve,
pressure corrections, AMG hierarchy build), the CG iterations, and the FV-mesh build time for
1e5 and 1e6 cells. Water at 0.3 m/s through a 2 mm slot, dt at a Courant number of about 0.5.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pyamg
import scipy.sparse as sp

from transport.fluid import FluidSolver, slot_mesh


def _timed(obj, name, store):
    f = getattr(obj, name)

    def wrapper(*a, **k):
        t = time.perf_counter()
        out = f(*a, **k)
        store.setdefault(name, []).append(time.perf_counter() - t)
        return out

    setattr(obj, name, wrapper)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells-across", type=int, default=10)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--pressure-tol", type=float, default=1e-10)
    args = ap.parse_args(argv)
    w = 2e-3
    n = args.cells_across
    h = w / n
    t = time.perf_counter()
    mesh = slot_mesh(100 * h, w, n, n_along=100, height=50 * h, n_height=50, side="wall")
    t_mesh = time.perf_counter() - t
    print(f"mesh: {mesh.n_cells} hexahedra, built in {t_mesh:.3f} s")
    s = FluidSolver(mesh, 1000.0, 1e-3, inlet_velocity=0.3, pressure_tol=args.pressure_tol,
                    amg_rebuild_every=10**9)
    dt = 0.5 * h / 0.3
    s.step(dt)  # warm-up: the AMG hierarchy is built here
    times = {}
    for name in ("_assemble_momentum", "_solve_momentum", "_correct"):  # wall times
        _timed(s, name, times)
    steps, cpu, iters = [], [], []
    for _ in range(args.steps):
        t, c = time.perf_counter(), time.process_time()
        info = s.step(dt)
        steps.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
        iters.append(info.pressure_iterations)
    med = statistics.median
    print(f"PISO step: median wall {med(steps) * 1e3:.1f} ms (min {min(steps) * 1e3:.1f}, max {max(steps) * 1e3:.1f}), "
          f"median CPU {med(cpu) * 1e3:.1f} ms (min {min(cpu) * 1e3:.1f}) over {args.steps} steps; "
          f"Courant {info.courant:.2f}; continuity {info.continuity:.2e}")
    print(f"  momentum assembly {med(times['_assemble_momentum']) * 1e3:.1f} ms, momentum solve (3 components) "
          f"{med(times['_solve_momentum']) * 1e3:.1f} ms, pressure corrector {med(times['_correct']) * 1e3:.1f} ms "
          f"each (x{s.n_correctors}); CG iterations per solve {iters[-1]}")
    # AMG: build vs one solve on the pressure matrix the solver's hierarchy was built from, both
    # hierarchies through the solver's compiled V-cycle and CG
    from transport.fluid import amg as amg_mod

    A = sp.csr_matrix(s.amg.matrix, shape=(mesh.n_cells,) * 2)
    b = A @ np.random.default_rng(0).standard_normal(A.shape[0])
    def smoothed_aggregation(A):  # tried in session 5 (docs/performance.md); its weight estimate is random
        state = np.random.get_state()
        np.random.seed(0)
        try:
            return pyamg.smoothed_aggregation_solver(A, max_coarse=500)
        finally:
            np.random.set_state(state)

    kinds = {"classical (Ruge-Stuben, used)": amg_mod._hierarchy, "smoothed aggregation": smoothed_aggregation}
    for kind, make in kinds.items():
        builds, solves = [], []
        for _ in range(5):
            t = time.perf_counter()
            ml = make(A)
            builds.append(time.perf_counter() - t)
            pre = amg_mod.ScheduledAMG(10**9)
            pre._set(ml)
            t = time.perf_counter()
            _, n_it = pre.solve(A, b, np.zeros_like(b), rtol=1e-6)
            solves.append(time.perf_counter() - t)
        cx = sum(lv.A.nnz for lv in ml.levels) / A.nnz
        print(f"AMG {kind} ({A.shape[0]} unknowns, wall): build {med(builds) * 1e3:.1f} ms, operator complexity "
              f"{cx:.2f}, CG from zero to 1e-6 {med(solves) * 1e3:.1f} ms ({n_it} iterations)")
    for cells_along in (200, 2000):
        t = time.perf_counter()
        big = slot_mesh(cells_along * h, w, n, n_along=cells_along, height=50 * h, n_height=50)
        print(f"FV mesh build: {big.n_cells} hexahedra in {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
