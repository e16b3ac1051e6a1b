"""The parallel passes cut their blocks among the threads by work (``_kernels.balanced_parts``):
the cut covers every block once, in order, and no result depends on it."""

import numpy as np

from transport.config import Material, rayleigh_time
from transport.dem import DEM, box_walls
from transport.dem import _kernels as K

R = 3e-4


def test_balanced_parts_cover_every_block_once_in_order():
    rng = np.random.default_rng(1)
    for n_blocks in (0, 1, 5, 40):
        work = rng.integers(0, 100, n_blocks).astype(np.int64)
        for n_parts in (1, 2, 3, 64):
            parts = K.balanced_parts(work, n_parts)
            assert parts.size == n_parts + 1
            assert parts[0] == 0 and parts[-1] == n_blocks
            assert np.all(np.diff(parts) >= 0)


def test_balanced_parts_split_the_work_not_the_blocks():
    # equal work: equal halves; one heavy block first (9 of 18): it alone is half the work
    assert K.balanced_parts(np.ones(4, np.int64), 2).tolist() == [0, 2, 4]
    assert K.balanced_parts(np.array([9] + [1] * 9, np.int64), 2).tolist() == [0, 1, 10]
    # no work at all: every block still goes to some part
    assert K.balanced_parts(np.zeros(6, np.int64), 3)[-1] == 6


def bed(seed):
    """2 000 grains: a bottom layer pressed together (many contacts in the first rows) under a sparse
    falling cloud, so that the work per block of rows is far from uniform."""
    rng = np.random.default_rng(seed)
    m = Material(density=2650, young=1e7, poisson=0.2, restitution=0.5, friction=0.5, rolling_friction=0.02,
                 rolling_model="cdt")
    lo, hi = np.zeros(3), np.array([20e-3, 12e-3, 30e-3])
    s = 1.98 * R  # (slightly overlapping: the bottom layer touches from the first step)
    g = np.stack(np.meshgrid(np.arange(R, 20e-3 - R, s), np.arange(R, 12e-3 - R, s), [R], indexing="ij"),
                 -1).reshape(-1, 3)
    a = 1.3e-3  # the cloud on a jittered lattice (no overlaps)
    c = np.stack(np.meshgrid(np.arange(a, 20e-3 - a, a), np.arange(a, 12e-3 - a, a), np.arange(5e-3, 29e-3, a),
                             indexing="ij"), -1).reshape(-1, 3)
    top = c[rng.permutation(len(c))[:2000 - len(g)]] + rng.uniform(-0.05, 0.05, (2000 - len(g), 3)) * a
    pos = np.concatenate([g, top])
    return DEM(pos, rng.normal(0, 0.05, pos.shape), np.zeros(pos.shape), np.full(len(pos), R), m,
               box_walls(lo, hi), 0.05 * rayleigh_time(R, m))


def test_results_do_not_depend_on_the_cut(at_one_and_two_threads):
    def make():
        d = bed(3)
        assert d.n >= 3 * K.ROW_BLOCK  # (several blocks of rows to cut)
        d.run(300)
        return d

    a, b = at_one_and_two_threads(make)
    # the cut at 2 threads is not simply half the blocks (the bottom rows carry the contacts)
    nb = a._pair_work.size
    work = np.diff(a.start[np.minimum(np.arange(nb + 1) * K.ROW_BLOCK, a.n)]) + K.TOUCH_WORK * a._pair_work
    assert a._pair_work[0] > a._pair_work[-1]
    assert K.balanced_parts(work, 2)[1] != (nb + 1) // 2
    for name in ("pos", "vel", "omega", "hist", "whist", "force", "torque"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
