"""Grain placement: random fill (RSA) and streaming through a face, with the DEM ledger."""

import numpy as np
import pytest

from transport.config import Material, rayleigh_time
from transport.dem import DEM, box_walls
from transport.dem.insertion import RSA_LIMIT, FaceInserter, random_fill

R = 3e-4


def no_overlap(p, r):
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return np.all(d >= r[:, None] + r[None] - 1e-15)


def test_random_fill_is_inside_and_non_overlapping():
    rng = np.random.default_rng(0)
    r = rng.uniform(0.8, 1.2, 300) * R
    lo, hi = np.zeros(3), np.array([6e-3, 4e-3, 8e-3])  # fraction ~0.18
    p = random_fill(lo, hi, r, rng=rng)
    assert np.all(p - r[:, None] >= lo) and np.all(p + r[:, None] <= hi)
    assert no_overlap(p, r)
    # the same seed places the same grains
    a = random_fill(lo, hi, r, rng=np.random.default_rng(9))
    b = random_fill(lo, hi, r, rng=np.random.default_rng(9))
    assert np.array_equal(a, b) and not np.array_equal(a, p)


def test_random_fill_refuses_a_fraction_it_cannot_reach():
    n = int(0.45 * 1e-9 / (4 / 3 * np.pi * R**3))  # 0.45 of a 1 mm³... box of 1e-9 m³
    with pytest.raises(ValueError, match=f"above {RSA_LIMIT}"):
        random_fill([0, 0, 0], [1e-3, 1e-3, 1e-3], np.full(max(n, 5), R), rng=np.random.default_rng(1))


def test_face_inserter_places_a_prefix_clear_of_existing_grains():
    rng = np.random.default_rng(3)
    face = FaceInserter(origin=[0, 0, 0], edge_u=[0, 2e-3, 0], edge_v=[0, 0, 4e-3], normal=[1, 0, 0], depth=1.2e-3)
    existing = np.array([[0.6e-3, 1e-3, 2e-3]])
    r = np.full(60, R)  # more than the slab holds
    out = face.place(r, existing, [R], rng=rng)
    assert 0 < out.index.size < 60
    assert np.array_equal(out.index, np.arange(out.index.size))  # a prefix: the rest waits, in order
    allp = np.vstack([existing, out.position])
    assert no_overlap(allp, np.full(len(allp), R))
    h = out.position[:, 0]
    assert np.all((h >= R) & (h <= 1.2e-3 - R))
    with pytest.raises(ValueError, match="does not fit"):
        face.place([2e-3], existing, [R], rng=rng)


def test_streamed_grains_keep_the_ledger_exact():
    # grains enter through the top face, fall, and leave through the bottom third: at every step of the
    # loop inserted = present + removed
    m = Material(density=2650, young=1e7, poisson=0.2, restitution=0.5, friction=0.3)
    rng = np.random.default_rng(7)
    lo, hi = np.zeros(3), np.array([3e-3, 3e-3, 8e-3])
    face = FaceInserter(origin=[0, 0, 7e-3], edge_u=[3e-3, 0, 0], edge_v=[0, 3e-3, 0], normal=[0, 0, -1],
                        depth=1e-3)
    # the face's slab is z in [6, 7] mm (normal points down)
    d = DEM([[1.5e-3, 1.5e-3, 4e-3]], [[0, 0, 0]], [[0, 0, 0]], [R], m, box_walls(lo, hi),
            0.05 * rayleigh_time(R, m))
    pending = 0
    for _ in range(30):
        pending += 2
        out = face.place(np.full(pending, R), d.pos, d.radius, rng=rng)
        k = out.index.size
        d.insert_spheres(out.position, np.tile([0, 0, -0.5], (k, 1)), np.zeros((k, 3)), np.full(k, R))
        pending -= k
        d.run(400)
        d.remove_in_box([0, 0, 0], [3e-3, 3e-3, 2e-3], name="outlet")
        assert d.ledger.inserted == d.n_grains + d.ledger.n_removed
    assert d.ledger.inserted == 1 + 60 - pending
    assert d.ledger.removed["outlet"] > 0
