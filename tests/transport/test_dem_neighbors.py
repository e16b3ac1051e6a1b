"""Cell-list neighbour pairs against an O(N²) brute force; history survives a re-sort."""

import numpy as np
import pytest

from transport.config import Material
from transport.dem import DEM, box_walls
from transport.dem import _list_kernels as L


def brute_force_pairs(pos, radius, skin):
    """All pairs with |x_i - x_j| < r_i + r_j + skin, as a set of (i, j) with i < j."""
    out = set()
    n = len(pos)
    for i in range(n):
        for j in range(i + 1, n):
            if np.linalg.norm(pos[i] - pos[j]) < radius[i] + radius[j] + skin:
                out.add((i, j))
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cell_list_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 400
    pos = rng.uniform(0, 8e-3, size=(n, 3))
    radius = rng.uniform(1e-4, 4e-4, size=n)
    skin = 2e-4
    cell = 2 * radius.max() + skin
    lo = pos.min(axis=0) - 1e-12
    dims = np.maximum(1, np.ceil((pos.max(axis=0) + 1e-12 - lo) / cell).astype(np.int64))
    order, cid = L.cell_order(pos, lo, cell, dims)
    p, r = pos[order], radius[order]
    start, nbr, rstart, rpos = L.build_half_list(p, r, skin, lo, cell, dims, cid, np.full(n, -1, np.int64), np.zeros(3))
    fast = {tuple(sorted((int(order[i]), int(order[j])))) for i in range(n) for j in nbr[start[i]:start[i + 1]]}
    assert fast == brute_force_pairs(pos, radius, skin)
    # the reverse index gives every pair its own slot, among those of its second grain, in
    # increasing first grain
    assert sorted(rpos.tolist()) == list(range(nbr.size))
    assert np.all((rstart[nbr] <= rpos) & (rpos < rstart[nbr.astype(np.int64) + 1]))
    row = np.repeat(np.arange(n), np.diff(start))
    by_slot = np.empty(nbr.size, np.int64)
    by_slot[rpos] = row
    for j in range(n):
        assert np.all(np.diff(by_slot[rstart[j]:rstart[j + 1]]) > 0)


def test_rows_longer_than_the_held_capacity_are_listed_in_full():
    # a dense pack with a wide skin: many rows hold more than ROW_CAPACITY neighbours (scanned twice)
    rng = np.random.default_rng(5)
    n = 300
    pos = rng.uniform(0, 3e-3, size=(n, 3))
    radius = rng.uniform(1e-4, 3e-4, size=n)
    skin = 8e-4
    cell = 2 * radius.max() + skin
    lo = pos.min(axis=0) - 1e-12
    dims = np.maximum(1, np.ceil((pos.max(axis=0) + 1e-12 - lo) / cell).astype(np.int64))
    order, cid = L.cell_order(pos, lo, cell, dims)
    start, nbr, _, _ = L.build_half_list(pos[order], radius[order], skin, lo, cell, dims, cid,
                                         np.full(n, -1, np.int64), np.zeros(3))
    rows = np.diff(start)
    assert (rows > L.ROW_CAPACITY).sum() > 10 and (rows <= L.ROW_CAPACITY).sum() > 10
    fast = {tuple(sorted((int(order[i]), int(order[j])))) for i in range(n) for j in nbr[start[i]:start[i + 1]]}
    assert fast == brute_force_pairs(pos, radius, skin)
    assert all(np.all(np.diff(nbr[start[i]:start[i + 1]]) > 0) for i in range(n))  # increasing j per row


def test_carry_history_flips_sign_with_the_pair():
    # old storage: grains (0, 1), pair row 0 -> 1 with history h (grain 0 relative to grain 1);
    # new storage: grains (1, 0): the same pair now sits in row 0 as (grain 1, grain 0): -h
    h = np.arange(1.0, 7.0)[None, :]
    old_index = np.array([0, 1])
    start = np.array([0, 1, 1])
    nbr = np.array([1])
    out = np.zeros((1, 6))
    touch = np.zeros(1, np.uint8)
    L.carry_history(old_index, start, nbr, h, np.array([1, 0]), start, nbr, out, touch)
    assert touch[0] == 1
    assert np.array_equal(out, -h)
    L.carry_history(old_index, start, nbr, h, np.array([0, 1]), start, nbr, out, touch)
    assert np.array_equal(out, h)


def test_forced_rebuilds_do_not_change_the_trajectory():
    # a dense sheared pile: rebuilding (re-sorting, new list, carried history) every 7 steps must give
    # the same motion as the natural rebuilds, to round-off: history is carried exactly
    m = Material(2650, 1e7, 0.2, 0.7, friction=0.5, rolling_friction=0.01, rolling_model="epsd2")
    rng = np.random.default_rng(3)
    lattice = np.array([[i, j, k] for i in range(5) for j in range(3) for k in range(6)], float)
    pos = 4e-4 + lattice * 5.9e-4 + rng.uniform(-2e-5, 2e-5, lattice.shape)
    vel = rng.uniform(-0.05, 0.05, pos.shape)
    args = (pos, vel, np.zeros_like(pos), np.full(len(pos), 3e-4), m, box_walls([0, 0, 0], [3.2e-3, 2e-3, 5e-3]), 5e-6)
    a = DEM(*args)
    b = DEM(*args)
    a.run(700)
    for _ in range(100):
        b.run(7)
        b._rebuild()
    sa, sb = a.state_by_id(), b.state_by_id()
    assert np.abs(a.hist).sum() > 0  # contacts with history exist
    assert np.allclose(sa["position"], sb["position"], rtol=0, atol=1e-12)
    assert np.allclose(sa["velocity"], sb["velocity"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("periodic", [False, True])
def test_cell_list_with_clumps_and_periodic_axes_equals_brute_force(periodic):
    # spheres of one clump are never neighbours; periodic axes use the minimum image
    rng = np.random.default_rng(11)
    n = 500
    box = np.array([6e-3, 5e-3, 7e-3])
    pos = rng.uniform(0, box, size=(n, 3))
    radius = rng.uniform(1e-4, 3e-4, size=n)
    body = np.where(rng.random(n) < 0.6, rng.integers(0, 60, n), -1)  # 60 "clumps" of random spheres
    period = np.array([6e-3, 0.0, 7e-3]) if periodic else np.zeros(3)
    skin = 1e-4
    cell = 2 * radius.max() + skin
    lo = np.where(period > 0, 0.0, pos.min(axis=0) - 1e-12)
    dims = np.maximum(1, np.ceil((pos.max(axis=0) + 1e-12 - lo) / cell).astype(np.int64))
    dims = np.where(period > 0, (period // cell).astype(np.int64), dims)
    order, cid = L.cell_order(pos, lo, cell, dims)
    start, nbr, _, _ = L.build_half_list(pos[order], radius[order], skin, lo, cell, dims, cid, body[order], period)
    fast = {tuple(sorted((int(order[i]), int(order[j])))) for i in range(n) for j in nbr[start[i]:start[i + 1]]}
    brute = set()
    for i in range(n):
        for j in range(i + 1, n):
            if body[i] >= 0 and body[i] == body[j]:
                continue
            d = pos[i] - pos[j]
            d -= period * np.round(d / np.where(period > 0, period, 1.0))
            if np.linalg.norm(d) < radius[i] + radius[j] + skin:
                brute.add((i, j))
    assert fast == brute
    assert len(brute) > 100


class _AllPairsDEM(DEM):
    """The pair pass tests every listed pair: an inner skin 10 times the list's (inner list = half list)."""

    INNER_FRACTION = 10.0


def _closing_pair(cls):
    """Two spheres 0.18 mm apart (within the 0.3 mm skin: listed; beyond the 0.0375 mm inner skin: not in
    the inner list) closing head-on at 1 m/s: each moves 0.09 mm to contact, under skin/2, so no rebuild
    comes between; the inner list must be refreshed (each sphere passes inner skin/2) to find them."""
    m = Material(2650, 1e7, 0.2, 0.7, friction=0.5, rolling_friction=0.01, rolling_model="epsd2")
    r = 3e-4
    pos = np.array([[1e-3, 1e-3, 1e-3], [1e-3 + 2 * r + 1.8e-4, 1e-3 + 1e-5, 1e-3]])  # (off-centre: shear)
    vel = np.array([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]])
    return cls(pos, vel, np.zeros((2, 3)), np.full(2, r), m, None, 5e-6, skin=3e-4, gravity=(0, 0, 0))


def test_inner_list_finds_a_pair_that_closes_between_rebuilds():
    a, b = _closing_pair(DEM), _closing_pair(_AllPairsDEM)
    assert a._iblock.sum() == 0 and b._iblock.sum() == 1  # apart by more than the inner skin at the start
    sa, sb = a.run(150), b.run(150)
    assert sa.rebuilds == sb.rebuilds == 0 and sa.inner_refreshes >= 2
    # they met and bounced (without the refresh they would have passed through each other)
    assert a.vel[0, 0] < 0 < a.vel[1, 0] and np.abs(a.hist).sum() == 0
    # and the same bits as the pass over all listed pairs
    for name in ("pos", "vel", "omega", "force", "torque"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_resume_across_an_inner_refresh_is_bit_identical(tmp_path):
    # checkpoint between two listings of the inner list, in contact: the resumed run lists it anew at
    # other positions than the continued one, and must give the same bits
    a = _closing_pair(DEM)
    a.run(40)  # in contact (from step ~36)
    assert a.touch.sum() == 1
    a.save_checkpoint(tmp_path / "ck.npz")
    c = DEM.load_checkpoint(tmp_path / "ck.npz", a.material)
    sa, sc = a.run(110), c.run(110)
    assert sa.inner_refreshes >= 1 and sc.inner_refreshes >= 1
    for name in ("pos", "vel", "omega", "force", "torque", "hist", "touch"):
        assert np.array_equal(getattr(a, name), getattr(c, name)), name


def test_bounds_are_those_of_numpy_min_and_max_nan_included():
    rng = np.random.default_rng(11)
    for n in (1, 2, 257):
        pos = rng.normal(size=(n, 3))
        lo, hi = L.bounds(pos)
        assert np.array_equal(lo, pos.min(axis=0)) and np.array_equal(hi, pos.max(axis=0))
    pos = rng.normal(size=(50, 3))
    for row in (0, 17, 49):  # a NaN anywhere on an axis gives NaN bounds on that axis, as numpy does
        p = pos.copy()
        p[row, 1] = np.nan
        lo, hi = L.bounds(p)
        assert np.isnan(lo[1]) and np.isnan(hi[1])
        assert np.array_equal(lo[[0, 2]], p.min(axis=0)[[0, 2]]) and np.array_equal(hi[[0, 2]], p.max(axis=0)[[0, 2]])


@pytest.mark.parametrize("cell", [4e-4, 1e-6])  # dense grid (counting sort) and sparse grid (the argsort path)
def test_cell_order_is_the_stable_sort_of_the_cell_index(cell):
    rng = np.random.default_rng(12)
    pos = rng.uniform(0, 4e-3, size=(3000, 3))
    pos[100:200] = pos[5]  # ties: many grains in one cell keep their storage order
    lo = pos.min(axis=0) - 1e-12
    dims = np.maximum(1, np.ceil((pos.max(axis=0) + 1e-12 - lo) / cell).astype(np.int64))
    order, cid = L.cell_order(pos, lo, cell, dims)
    c = np.minimum(np.maximum(((pos - lo) / cell).astype(np.int64), 0), dims - 1)
    expected = c[:, 0] + dims[0] * (c[:, 1] + dims[1] * c[:, 2])
    assert np.array_equal(order, np.argsort(expected, kind="stable"))
    assert np.array_equal(cid, expected[order])


def test_rebuilds_reuse_the_list_buffers_and_carry_the_history_between_them():
    # the history is carried from one kept buffer into the other: two rebuilds in a row (the same
    # list twice) must give back the same history, and no new list buffers after the first ones
    m = Material(2650, 1e7, 0.2, 0.7, friction=0.5, rolling_friction=0.01, rolling_model="epsd2")
    rng = np.random.default_rng(3)
    lattice = np.array([[i, j, k] for i in range(5) for j in range(3) for k in range(6)], float)
    pos = 4e-4 + lattice * 5.9e-4 + rng.uniform(-2e-5, 2e-5, lattice.shape)
    d = DEM(pos, rng.uniform(-0.05, 0.05, pos.shape), np.zeros_like(pos), np.full(len(pos), 3e-4), m,
            box_walls([0, 0, 0], [3.2e-3, 2e-3, 5e-3]), 5e-6)
    d.run(300)
    d._rebuild()
    hist, touch, jrow = d.hist.copy(), d.touch.copy(), d.jrow.copy()
    assert np.abs(hist).sum() > 0 and touch.sum() > 0
    buffers = {k: id(v) for k, v in d._bufs.items()}
    first = d.hist.base
    d._rebuild()
    assert d.hist.base is not first  # the other history buffer
    d._rebuild()
    assert d.hist.base is first
    assert np.array_equal(d.hist, hist) and np.array_equal(d.touch, touch)
    assert not d.jrow.any() and jrow.shape == d.jrow.shape  # zero until the next pair pass
    assert {k: id(v) for k, v in d._bufs.items()} == buffers
