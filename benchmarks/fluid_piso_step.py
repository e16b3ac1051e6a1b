"""One PISO step (momentum predictor + two pressure correctors) on a ~50k-cell hexahedral slot.

    python benchmarks/fluid_piso_step.py [--cells-across 10] [--steps 10] [--pressure-tol 1e-10]

(The solver's Krylov loops avoid BLAS; OMP_NUM_THREADS=1 still helps numpy elsewhere on a busy machine.)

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
    # AMG: build vs one solve on the step's pressure matrix (captured from the last corrector)
    A = s.amg.ml.levels[0].A
    b = A @ np.random.default_rng(0).standard_normal(A.shape[0])
    from transport.fluid.krylov import cg

    def vcycle(ml):
        def apply(b, level=0):
            lv = ml.levels
            if level == len(lv) - 1:
                return ml.coarse_solver(lv[level].A, b)
            x = np.zeros_like(b)
            lv[level].presmoother(lv[level].A, x, b)
            x += lv[level].P @ apply(lv[level].R @ (b - lv[level].A @ x), level + 1)
            lv[level].postsmoother(lv[level].A, x, b)
            return x
        return apply

    builds, solves, its = {}, {}, {}
    fb, bb = ("gauss_seidel", {"sweep": "forward"}), ("gauss_seidel", {"sweep": "backward"})
    kinds = {
        "classical (used)": lambda: pyamg.ruge_stuben_solver(A, max_coarse=500, coarse_solver="splu",
                                                             presmoother=fb, postsmoother=bb),
        "smoothed aggregation": lambda: pyamg.smoothed_aggregation_solver(
            A, symmetry="symmetric", max_coarse=500, coarse_solver="splu", presmoother=fb, postsmoother=bb),
    }
    for kind, make in kinds.items():
        for _ in range(5):
            t = time.process_time()
            ml = make()
            builds.setdefault(kind, []).append(time.process_time() - t)
            t = time.process_time()
            _, n_it = cg(A, b, np.zeros_like(b), vcycle(ml), rtol=1e-6)
            solves.setdefault(kind, []).append(time.process_time() - t)
            its[kind] = n_it
    for kind in kinds:
        print(f"AMG {kind} ({A.shape[0]} unknowns, CPU time): build {med(builds[kind]) * 1e3:.1f} ms, "
              f"CG from zero to 1e-6 {med(solves[kind]) * 1e3:.1f} ms ({its[kind]} iterations)")
    for cells_along in (200, 2000):
        t = time.perf_counter()
        big = slot_mesh(cells_along * h, w, n, n_along=cells_along, height=50 * h, n_height=50)
        print(f"FV mesh build: {big.n_cells} hexahedra in {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
