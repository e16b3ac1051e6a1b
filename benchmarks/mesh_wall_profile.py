"""Where the time goes with triangle-mesh walls: 2000 grains poured into a closed pyramid-walled slot.

    python benchmarks/mesh_wall_profile.py [THREADS]      # default 1

Builds an 8 x 36 x 6 mm container with roughfrac (1 mm pyramids, checkerboard), fills it at
random, runs 20 000 steps, then times (medians over repeats) the mesh-contact pass, the pair
forces, one whole force pass and one list rebuild, in microseconds.
"""

import sys
import timeit

import numba
import numpy as np

from roughfrac.solids import segment_solid
from roughfrac.walls import pyramid_walls
from transport.config import Material, rayleigh_time
from transport.dem import DEM, TriangleWalls
from transport.dem.insertion import random_fill

R = 3e-4


def median_us(fn, n):
    return 1e6 * float(np.median([timeit.timeit(fn, number=1) for _ in range(n)]))


def main(threads: int = 1):
    numba.set_num_threads(threads)
    walls = pyramid_walls(8e-3, 36e-3, 6e-3, base=1e-3, pyramid_height=1e-3, pattern="checkerboard")
    solid = segment_solid(walls, start_patch="inlet", end_patch="outlet_main", wall_patch="wall_main")
    mesh = TriangleWalls(solid.vertices, solid.faces)
    pos = random_fill([R + 1e-5, walls.front.max(), 1.2e-3], [8e-3 - R - 1e-5, walls.back.min(), 35e-3],
                      np.full(2000, R), rng=np.random.default_rng(1))
    m = Material(density=2650, young=1e7, poisson=0.2, restitution=0.7, friction=0.5, rolling_friction=0.01,
                 rolling_model="cdt")
    d = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(2000, R), m, None, 0.15 * rayleigh_time(R, m),
            mesh=mesh, skin=0.5 * R)
    s = d.run(20000)
    print(f"{mesh.n_faces} triangles, {d.n} grains, {threads} thread(s); after 20000 steps: "
          f"{s.particle_steps_per_s / 1e6:.2f} M particle-steps/s, {s.rebuilds} rebuilds, "
          f"{s.mesh_contacts} mesh and {s.pair_contacts} pair contacts")
    y, g, b, mu, mr, roll, kc = d._law
    from transport.dem import _kernels as K

    f, t = d.force.copy(), d.torque.copy()  # (the pair pass writes its sums there)
    pair = lambda: K.pair_forces(d.pos, d.vel, d.omega, d.radius, d.mass, d.start, d.nbr, d.rpos, d.hist,  # noqa: E731
                                 d.touch, d._ilist, d._icount, d._iblock, False,
                                 d.INNER_FRACTION * d.skin, d.fadd, d.tadd, f, t, d.jrow, d.jtouch, d._slot,
                                 d._scratch, d._pair_work,
                                 numba.get_num_threads(), y, g, b, mu, mr, roll, kc, d.period, d.dt)
    whole = median_us(lambda: d._forces(0.0), 200)
    pairs = median_us(pair, 200)
    print(f"| whole force pass (pairs + mesh + gather) | {whole:.0f} us |")
    print(f"| pair forces | {pairs:.0f} us |")
    print(f"| list rebuild (with the mesh near lists) | {median_us(d._rebuild, 20):.0f} us |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
