"""Cost of the particle–fluid force pass (transport.coupling.sphere_fluid_forces) per particle.

Usage: ``python benchmarks/coupling_forces.py [n] [--json out.json]``. Random states (seed 0) of n spheres;
median and minimum of 30 calls after a warm-up, for 1 and 2 numba threads, with every force on and with
drag only. Compare the per-call time with one DEM step of the same n (DESIGN.md: ~8.5e6 particle-steps/s on
2 threads for the slot-settle case, i.e. ~2.4 ms for 20k grains).
"""

from __future__ import annotations

import argparse
import json
import time

import numba
import numpy as np

from transport.coupling import ForceModel, sphere_fluid_forces
from transport.io.atomic import write_atomic


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=20000, help="number of spheres")
    ap.add_argument("--json", help="write the results to this JSON file")
    args = ap.parse_args(argv)
    n = args.n
    rng = np.random.default_rng(0)
    d = rng.uniform(0.2e-3, 1e-3, n)
    alpha = rng.uniform(0.45, 1.0, n)
    fields = [rng.normal(0, 0.1, (n, 3)), rng.normal(0, 0.1, (n, 3)), rng.normal(0, 30, (n, 3)),
              rng.normal(0, 30, (n, 3)), rng.normal(0, 1e4, (n, 3))]
    models = {"all forces": ForceModel(),
              "drag only": ForceModel(saffman=False, magnus=False, pressure_gradient=False, torque=False)}
    rows = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        for name, model in models.items():
            sphere_fluid_forces(model, d, alpha, *fields, 1000.0, 1e-3)
            times = []
            for _ in range(30):
                t0 = time.perf_counter()
                sphere_fluid_forces(model, d, alpha, *fields, 1000.0, 1e-3)
                times.append(time.perf_counter() - t0)
            rows.append(dict(n=n, threads=threads, model=name, median_ms=1e3 * float(np.median(times)),
                             min_ms=1e3 * float(np.min(times)), ns_per_particle=1e9 * float(np.min(times)) / n))
            print(f"{threads} thread(s), {name:10s}: median {rows[-1]['median_ms']:.2f} ms, "
                  f"min {rows[-1]['min_ms']:.2f} ms, {rows[-1]['ns_per_particle']:.0f} ns/particle")
    if args.json:
        write_atomic(args.json, lambda f: f.write(json.dumps(rows, indent=1).encode()))


if __name__ == "__main__":
    main()
