"""DEM state: checkpoint/resume, threads, insertion/removal ledger, periodic axes, servo wall, energy."""

import numpy as np
import pytest

from transport.config import Material, rayleigh_time
from transport.dem import DEM, Clumps, PeriodicBox, PlaneWalls, ServoWall, box_walls, builtin_template
from transport.dem.contact import sjkr_cohesion

R = 3e-4


def material(**kw):
    args = dict(density=2650, young=1e7, poisson=0.2, restitution=0.5, friction=0.5, rolling_friction=0.02,
                rolling_model="epsd2")
    args.update(kw)
    return Material(**args)


def lattice(n, lo, hi, spacing, rng):
    """n points on a jittered cubic lattice inside [lo, hi] (no overlaps for spacing > 2 R + jitter)."""
    axes = [np.arange(lo[a] + spacing / 2, hi[a] - spacing / 2, spacing) for a in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    if len(g) < n:
        raise ValueError("box too small")
    return g[rng.permutation(len(g))[:n]] + rng.uniform(-0.02, 0.02, (n, 3)) * spacing


def mixed_system(seed=0):
    """Spheres and S1/S2 clumps settling in a box: every code path with history."""
    rng = np.random.default_rng(seed)
    m = material()
    lo, hi = np.zeros(3), np.array([6e-3, 4e-3, 10e-3])
    pts = lattice(60, lo, hi, 1.3e-3, rng)
    t1, t2 = builtin_template("S1", 2 * R, resolution=60), builtin_template("S2", 2 * R, resolution=60)
    cl = Clumps([t1, t2], rng.integers(0, 2, 20), pts[40:], velocity=rng.normal(0, 0.05, (20, 3)))
    return DEM(pts[:40], rng.normal(0, 0.05, (40, 3)), np.zeros((40, 3)), np.full(40, R), m, box_walls(lo, hi),
               0.05 * rayleigh_time(0.5 * R, m), clumps=cl)


def test_resume_from_checkpoint_is_bit_identical(tmp_path):
    a = mixed_system()
    b = mixed_system()
    a.run(1500)
    b.run(1500)
    b.save_checkpoint(tmp_path / "ck.npz")
    c = DEM.load_checkpoint(tmp_path / "ck.npz", material())
    a.run(1500)
    c.run(1500)
    for name in ("pos", "vel", "omega", "bpos", "bq", "bL", "hist", "whist"):
        assert np.array_equal(getattr(a, name), getattr(c, name)), name
    assert c.time == a.time


def test_checkpoint_refuses_a_material_with_another_history_width(tmp_path):
    a = mixed_system()  # epsd2: rolling springs, 6 history doubles per contact
    a.save_checkpoint(tmp_path / "ck.npz")
    with pytest.raises(ValueError, match="rolling model 'cdt' needs 3"):
        DEM.load_checkpoint(tmp_path / "ck.npz", material(rolling_model="cdt"))


def test_memory_is_spent_only_on_what_is_used():
    # cdt keeps no rolling history (3 doubles per contact), planar-wall history exists only for
    # walls within reach, and the external force arrays only once asked for
    m = material(rolling_model="cdt")
    rng = np.random.default_rng(4)
    lo, hi = np.zeros(3), np.array([6e-3, 4e-3, 10e-3])
    pos = lattice(60, lo, hi, 1.3e-3, rng)
    d = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(60, R), m, box_walls(lo, hi), 5e-6)
    d.run(200)
    assert d.hist.shape[1] == 3 and d.whist.shape[1] == 3
    near_walls = sum(bin(int(x)).count("1") for x in d.wnear)
    assert len(d.whist) == near_walls < 60 * 6
    assert d._fext is None and d._text is None
    d.fext[:, 2] = 1e-6  # [N], upwards
    assert d.fext.shape == (60, 3) and d.text.shape == (60, 3)
    vz = d.vel[:, 2].copy()
    d.run(1)
    # no contacts yet (the lattice is 1.3 mm apart, 0.65 mm from the walls): dv = dt (F/m - g)
    assert np.allclose(d.vel[:, 2] - vz, 5e-6 * (1e-6 / d.mass - 9.81), rtol=1e-9, atol=0)


def test_one_and_two_threads_give_identical_results(at_one_and_two_threads):
    def make():
        d = mixed_system(3)
        d.run(2000)
        return d.pos.copy(), d.bq.copy()

    out = at_one_and_two_threads(make)
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])


def test_ledger_balances_through_insertion_and_removal():
    d = mixed_system(1)
    rng = np.random.default_rng(5)
    t = builtin_template("S1", 2 * R, resolution=60)
    for k in range(4):
        d.run(300)
        d.insert_spheres(rng.uniform([0.5e-3, 0.5e-3, 9.0e-3], [5.5e-3, 3.5e-3, 9.3e-3], (1, 3)), [[0, 0, -0.1]],
                         [[0, 0, 0]], [R])
        d.insert_clumps(Clumps([t], [0], [[1.5e-3 + 1e-3 * k, 2e-3, 8.0e-3]]))  # clear of each other
        removed = d.remove_in_box([0, 0, 0], [6e-3, 4e-3, 1.0e-3], name="bottom")
        assert d.ledger.inserted == d.n_grains + d.ledger.n_removed
        assert d.ledger.removed.get("bottom", 0) >= removed  # the ledger counts what went out
    assert d.ledger.inserted == 40 + 20 + 8  # spheres and clumps at the start, 4 + 4 inserted
    assert d.ledger.removed.get("bottom", 0) > 0  # the settled bottom layer went out
    g = d.grains()
    assert len(g["mass"]) == d.n_grains
    d.run(500)  # the renumbered state still runs cleanly
    assert d.health() is None


def test_periodic_axis_wraps_grains_and_contacts():
    # two spheres touching across the periodic x faces repel like any pair; a grain leaving at +x
    # re-enters at -x
    m = material(restitution=0.9)
    box = PeriodicBox([0, 0, 0], [3e-3, 3e-3, 3e-3], axes=(True, False, False))
    pos = [[0.2e-3, 1.5e-3, 1.5e-3], [3e-3 - 0.39e-3, 1.5e-3, 1.5e-3]]  # 0.59 mm apart through x = 0
    d = DEM(pos, np.zeros((2, 3)), np.zeros((2, 3)), [R, R], m, box_walls([0, 0, 0], [3e-3] * 3, skip=(0,)),
            0.02 * rayleigh_time(R, m), periodic=box, gravity=(0, 0, 0))
    assert d.run(1).pair_contacts == 1
    f = d.force[np.argsort(d.pid)]
    assert f[0, 0] > 0 and f[1, 0] < 0  # pushed apart across the boundary
    d2 = DEM([[2.9e-3, 1.5e-3, 1.5e-3]], [[1.0, 0, 0]], [[0, 0, 0]], [R], m,
             box_walls([0, 0, 0], [3e-3] * 3, skip=(0,)), 0.02 * rayleigh_time(R, m), periodic=box, gravity=(0, 0, 0))
    d2.run(2000)
    assert 0 <= d2.pos[0, 0] < 3e-3


def test_servo_wall_reaches_and_holds_its_target_load():
    # grains under a top wall pushed down to a load of 200 weights of the bed; the spec: within 2 %
    rng = np.random.default_rng(2)
    m = material(restitution=0.3)
    lo, hi = np.zeros(3), np.array([4e-3, 4e-3, 4.6e-3])
    pts = lattice(120, lo, np.array([4e-3, 4e-3, 4.5e-3]), 0.75e-3, rng)
    walls = box_walls(lo, hi)
    weight = 120 * m.density * 4 / 3 * np.pi * R**3 * 9.81
    target = 200 * weight
    servo = ServoWall(wall=5, target_force=target, max_speed=0.1, gain=1.0)
    d = DEM(pts, np.zeros_like(pts), np.zeros_like(pts), np.full(120, R), m, walls, 0.05 * rayleigh_time(R, m),
            servo=servo)
    d.run(30000)
    loads = []
    for _ in range(50):
        d.run(40)
        loads.append(d.servo_load)
    loads = np.array(loads)
    assert np.median(loads) == pytest.approx(target, rel=0.02)
    assert np.max(np.abs(loads / target - 1)) < 0.05


def test_sjkr_cohesion_law():
    # two unit spheres at distance 1.9 overlap on a circle of radius sqrt(1 - 0.95²)
    a = np.pi * (1 - 0.95**2)
    assert sjkr_cohesion(1.9, 1.0, 1.0, 2.0) == pytest.approx(2 * a, rel=1e-12)
    assert sjkr_cohesion(0.9, 1.0, 0.0, 1.0) == pytest.approx(np.pi * (1 - 0.81), rel=1e-12)  # sphere on a plane


def test_cohesive_sphere_rests_at_the_overlap_where_cohesion_balances_hertz():
    # no gravity; a sphere just touching a wall. Without cohesion it stays put (no force at zero
    # overlap); with SJKR it is pulled in until 4/3 Y* sqrt(R) delta^1.5 = k pi (2 R delta - delta²)
    from scipy.optimize import brentq

    k = 5e4
    m = material(cohesion_energy_density=k, rolling_model="off")
    d = DEM([[1e-3, 1e-3, R - 1e-9]], [[0, 0, 0]], [[0, 0, 0]], [R], m, PlaneWalls([[0, 0, 0]], [[0, 0, 1]]),
            0.02 * rayleigh_time(R, m), gravity=(0, 0, 0))
    d.run(40000)
    y = m.y_star
    expected = brentq(lambda x: 4 / 3 * y * np.sqrt(R) * x**1.5 - k * np.pi * (2 * R * x - x * x), 1e-12, 1e-4)
    assert R - d.pos[0, 2] == pytest.approx(expected, rel=0.01)
    assert abs(d.vel[0, 2]) < 1e-5


def energy(d):
    """Kinetic energy plus Hertz elastic energy 8/15 Y* sqrt(R*) delta^(5/2) of every overlapping pair."""
    ke = sum(d.kinetic_energy())
    i, j = np.triu_indices(d.n, 1)
    sep = d.pos[i] - d.pos[j]
    sep -= d.period * np.round(sep / np.where(d.period > 0, d.period, 1.0))  # minimum image
    gap = np.linalg.norm(sep, axis=1)
    delta = np.clip(d.radius[i] + d.radius[j] - gap, 0, None)
    r_eff = d.radius[i] * d.radius[j] / (d.radius[i] + d.radius[j])
    pe = np.sum(8 / 15 * d.material.y_star * np.sqrt(r_eff) * delta**2.5)
    return ke + pe


def test_elastic_frictionless_gas_conserves_energy():
    # e = 1, mu = 0, no gravity, periodic box, dt = 5 % of the Rayleigh time: the spec asks for
    # a drift below 1e-4 over 1e5 steps
    rng = np.random.default_rng(4)
    m = Material(density=2650, young=1e7, poisson=0.2, restitution=1.0, friction=0.0)
    box = PeriodicBox([0, 0, 0], [3e-3, 3e-3, 3e-3])
    pts = lattice(60, box.lo, box.hi, 0.75e-3, rng)
    d = DEM(pts, rng.normal(0, 0.3, (60, 3)), np.zeros((60, 3)), rng.uniform(0.8, 1.0, 60) * R, m, None,
            0.05 * rayleigh_time(0.8 * R, m), periodic=box, gravity=(0, 0, 0))
    e0 = energy(d)
    pairs = 0
    for _ in range(100):
        pairs += d.run(1000).pair_contacts
    drift = abs(energy(d) / e0 - 1)
    assert d.n == 60
    assert drift < 1e-4
