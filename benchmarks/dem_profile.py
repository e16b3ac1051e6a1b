"""Where the DEM's time goes on the settled slot-settle bed (figures in docs/performance.md).

    python benchmarks/dem_profile.py /tmp/init_n20k.data     # the data file of shared/bench/liggghts/make_init.py

Runs 12 000 steps (the bed settles), then times each kernel call on that state (median of 50;
rebuild parts median of 10). Measures, does not assert.
"""

import sys
import time

import numba
import numpy as np

from transport.bench.slot_settle import slot_settle
from transport.dem import _kernels as K
from transport.dem import _list_kernels as L


def median_ms(fn, n):
    fn()
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def main(path):
    d = slot_settle(path, steps=12000).dem
    y, g, b, mu, mr, roll, kc = d._law
    cell = 2.0 * float(d.radius.max()) + d.skin
    lo = d.pos.min(axis=0) - 1e-12
    dims = np.maximum(1, np.ceil((d.pos.max(axis=0) + 1e-12 - lo) / cell).astype(np.int64))
    order, cid = L.cell_order(d.pos, lo, cell, dims)
    none = np.zeros((0, 3))
    nt = numba.get_num_threads()  # (the passes share their blocks among this many threads)
    f, t = d.force.copy(), d.torque.copy()  # (the pair pass writes its sums there, the gather adds to them)
    rows = {
        "pair forces": (lambda: K.pair_forces(d.pos, d.vel, d.omega, d.radius, d.mass, d.start, d.nbr, d.rpos, d.hist,
                                              d.touch, d._ilist, d._icount, d._iblock, False,
                                              d.INNER_FRACTION * d.skin, none, none, f, t, d.jrow,
                                              d.jtouch, d._slot, d._scratch, d._pair_work, nt, y, g, b, mu, mr, roll,
                                              kc, d.period, d.dt), 50),
        "gather + walls + kick (dt = 0: state unchanged)": (
            lambda: K.gather_and_kick(d.pos, d.vel, d.omega, d.radius, d.mass, d.inertia, d.body, d.rstart, d.jrow,
                                      d.jtouch, d.wall_p, d.wall_n, d.wall_v, d.wnear, d.wstart, d.whist, d.wtouch, f,
                                      t, d.gravity, d._scratch, d._wslot, d._gather_work, nt, y, g, b, mu, mr, roll,
                                      kc, -1, 0.0, 0.0, d.ref, d.skin, d.iref, d._inner_trigger), 50),
        "rebuild: cell sort": (lambda: L.cell_order(d.pos, lo, cell, dims), 10),
        "rebuild: half list": (lambda: L.build_half_list(d.pos, d.radius, d.skin, lo, cell, dims, cid, d.body,
                                                         d.period), 10),
        "rebuild: whole (sort, permute, list, carry, layout)": (d._rebuild, 10),
    }
    print(f"n = {d.n}, listed pairs {d.nbr.size}, touching {int(d.touch.sum())}")
    for name, (fn, n) in rows.items():
        print(f"| {name} | {median_ms(fn, n):.2f} ms |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/init_n20k.data")
