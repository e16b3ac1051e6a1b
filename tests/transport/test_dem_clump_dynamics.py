"""Rigid clumps in the step loop: Euler's equations, energy, an incline, resting on a plane."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from transport.config import Material, rayleigh_time
from transport.dem import DEM, Clumps, PlaneWalls, builtin_template, clump_template
from transport.dem._clump_kernels import body_omega

R = 3e-4
NONE = np.zeros((0, 3))


def material(e=0.5, mu=0.5):
    return Material(density=2650, young=1e7, poisson=0.2, restitution=e, friction=mu)


def lone_clump(template, omega, dt_fraction=0.05):
    m = material()
    dt = dt_fraction * rayleigh_time(float(template.radii.min()), m)
    c = Clumps([template], [0], [[0, 0, 0]], omega=[omega])
    return DEM(NONE, NONE, NONE, np.zeros(0), m, None, dt, clumps=c, gravity=(0, 0, 0)), dt


@pytest.fixture(scope="module")
def asymmetric():
    # three unequal spheres: principal moments all different (an asymmetric top)
    return clump_template(np.array([[0, 0, 0], [1.2, 0, 0], [0, 0.9, 0.3]]) * R, np.array([1.0, 0.8, 0.6]) * R,
                          resolution=80)


def test_torque_free_clump_follows_eulers_equations(asymmetric):
    # Euler: I1 w1' = (I2 - I3) w2 w3 (cyclic), integrated by scipy to 1e-12; the clump's body-frame
    # angular velocity must follow it (the spec: precession rate within 1 %)
    omega = np.array([30.0, 400.0, 60.0])  # rad/s, mostly about the intermediate... any axis
    d, dt = lone_clump(asymmetric, omega)
    moments = d.bmoments[0]
    rot = np.empty((3, 3))
    w0 = body_omega(d.bq[0], d.bL[0], moments, rot)
    n_steps, every = 40000, 400
    samples = [w0]
    for _ in range(n_steps // every):
        d.run(every)
        samples.append(body_omega(d.bq[0], d.bL[0], moments, rot))
    samples = np.array(samples)
    i1, i2, i3 = moments

    def euler(t, w):
        return [(i2 - i3) * w[1] * w[2] / i1, (i3 - i1) * w[2] * w[0] / i2, (i1 - i2) * w[0] * w[1] / i3]

    t = np.arange(len(samples)) * every * dt
    ref = solve_ivp(euler, (0, t[-1]), w0, t_eval=t, rtol=1e-12, atol=1e-12 * np.abs(w0).max()).y.T
    # the body-frame components swing through a full cycle (precession) several times here
    assert np.ptp(samples[:, 0]) > 0.5 * np.abs(w0).max() or np.ptp(samples[:, 2]) > 0.5 * np.abs(w0).max()
    err = np.abs(samples - ref).max() / np.linalg.norm(w0)
    assert err < 0.01


def test_torque_free_clump_keeps_its_kinetic_energy(asymmetric):
    # 1e5 steps; the spec asks for 1e-6 relative. L is exact (no torque), the midpoint rotation is
    # time reversible, so the energy error stays bounded at O((w dt)^2)
    d, dt = lone_clump(asymmetric, np.array([150.0, -80.0, 300.0]))
    e0 = sum(d.kinetic_energy())
    d.run(100000)
    e1 = sum(d.kinetic_energy())
    assert abs(e1 / e0 - 1) < 1e-6
    assert np.linalg.norm(d.bq[0]) == pytest.approx(1.0, abs=1e-14)


def block():
    """A flat 2 x 2 block of spheres (a 'block of spheres' resting on four points)."""
    c = np.array([[-1, -1, 0], [1, -1, 0], [-1, 1, 0], [1, 1, 0]]) * 0.9 * R
    return clump_template(c, np.full(4, R), resolution=80)


@pytest.mark.parametrize("tan_theta, slides", [(0.4, False), (0.6, True)])
def test_block_on_incline_sticks_below_and_slides_above_friction(tan_theta, slides):
    # gravity tilted by theta about y on a plane z = 0; mu = 0.5. Sliding: a = g (sin t - mu cos t)
    mu, g = 0.5, 9.81
    theta = np.arctan(tan_theta)
    m = material(e=0.3, mu=mu)
    t = block()
    dt = 0.05 * rayleigh_time(R, m)
    grav = g * np.array([np.sin(theta), 0, -np.cos(theta)])
    c = Clumps([t], [0], [[0, 0, R - 1e-7]])
    d = DEM(NONE, NONE, NONE, np.zeros(0), m, PlaneWalls([[0, 0, 0]], [[0, 0, 1]]), dt, clumps=c, gravity=grav)
    d.run(4000)  # the contacts load up
    x0, v0, t0 = d.bpos[0, 0], d.bvel[0, 0], d.time
    d.run(20000)
    span = d.time - t0
    if slides:
        a = (d.bvel[0, 0] - v0) / span
        assert a == pytest.approx(g * (np.sin(theta) - mu * np.cos(theta)), rel=0.02)
    else:
        assert abs(d.bpos[0, 0] - x0) < 1e-3 * R  # creeps by less than a thousandth of a radius
        assert abs(d.bvel[0, 0]) < 1e-4


def test_rod_comes_to_rest_lying_on_a_plane():
    # a rod of three spheres dropped at a tilt settles flat: its centre of mass rests one sphere
    # radius (minus the static Hertz overlap, < 1 %) above the plane, its spheres level
    m = Material(density=2650, young=1e7, poisson=0.2, restitution=0.3, friction=0.5, rolling_friction=0.05,
                 rolling_model="cdt")
    t = clump_template(np.array([[-1.2, 0, 0], [0, 0, 0], [1.2, 0, 0]]) * R, np.full(3, R), resolution=80)
    q = np.array([np.cos(0.3), 0, np.sin(0.3), 0])  # tilted 34° about y
    c = Clumps([t], [0], [[0, 0, 2.5 * R]], orientation=[q])
    d = DEM(NONE, NONE, NONE, np.zeros(0), m, PlaneWalls([[0, 0, 0]], [[0, 0, 1]]), 0.05 * rayleigh_time(R, m),
            clumps=c)
    d.run(30000)
    assert d.bpos[0, 2] == pytest.approx(R, rel=0.01)
    z = d.pos[d.bmember, 2]
    assert np.ptp(z) < 0.01 * R
    assert np.linalg.norm(d.bvel[0]) < 1e-4


def test_clump_spheres_do_not_collide_with_each_other():
    t = builtin_template("S2", 2 * R)  # twelve overlapping spheres
    d, _ = lone_clump(t, np.zeros(3))
    assert d.nbr.size == 0
    assert d.run(10).pair_contacts == 0
