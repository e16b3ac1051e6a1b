"""One-way coupled settling in the DEM: single spheres (Di Felice) and clumps S1, S2 (Hölzer–Sommerfeld).

Set-up (every test): one grain starts at rest in a quiescent, unbounded fluid
(``u_f = 0``, ``alpha = 1``, no walls, no contacts); gravity (0, 0, -9.81) m/s².

Buoyancy: the fluid pressure is the *dynamic* pressure (zero gradient in a
quiescent fluid), so the buoyancy enters explicitly as ``-rho_f V_p g`` in the
external force, and the pressure-gradient force is not applied. (The other
formulation, ``-V_p grad p`` with the hydrostatic ``grad p = rho_f g``, is checked
to give the same terminal velocity in ``test_buoyancy_through_the_hydrostatic_gradient``;
applying both would count the buoyancy twice.)

Drag update: between ``DEM.run(every)`` calls the drag is computed from the
whole-step velocity and held fixed for ``every`` steps. The terminal state is a
fixed point of that update (force balance at the current velocity), so the
terminal velocity carries no update error; the transient lags by about
``(every + 1) dt / 2`` (see ``test_update_interval_limits_the_transient``), and the update
is stable only while about ``every * dt < 2 tau``
(``tau = m / K``, the particle's response time). ``test_update_interval_limits_the_transient``
measures that lag against an ODE solution.

Expected terminal velocities are solved independently of the package: the
force balance ``(rho_p - rho_f) V g = 1/2 rho_f C_D(Re) A v²`` with ``C_D`` written out
again below and ``scipy.optimize.brentq``.

The Young's modulus is low (1 kPa) because there are no contacts: it only sets the
DEM's dt limit (contact stability), which must stay above the fluid response time steps used here.
"""

import functools
import math

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from transport.config import Material
from transport.coupling import clump_drag_force, clump_shape_factors, drag_coefficients, shape_factors_from_sphericity
from transport.dem import DEM, Clumps, builtin_template

G = 9.81
RHO_F, MU_F, RHO_P = 1000.0, 1e-3, 2650.0  # water, quartz sand


@pytest.fixture(autouse=True)
def one_numba_thread():
    """One grain: threads only add wake-up cost, and on a loaded machine (more busy threads than cores) a parallel
    region per step can take milliseconds; run these on one thread and restore the count after."""
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)


def material():
    return Material(density=RHO_P, young=1e3, poisson=0.3, restitution=0.5)


# -------------------------------------------------------- independent laws


def cd_di_felice_single(re):
    """Dallavalle's C_D (Di Felice at alpha = 1, where alpha^(2-chi) = 1): (0.63 + 4.8 / sqrt(Re))²."""
    return (0.63 + 4.8 / math.sqrt(re)) ** 2


def cd_holzer_sommerfeld(re, phi, phi_perp, phi_par):
    """Hölzer & Sommerfeld (2008), written out again."""
    return (8 / (re * math.sqrt(phi_par)) + 16 / (re * math.sqrt(phi)) + 3 / (math.sqrt(re) * phi**0.75)
            + 0.42 * 10 ** (0.4 * (-math.log10(phi)) ** 0.2) / phi_perp)


def terminal_velocity(d, cd):
    """v with (rho_p - rho_f) V g = 1/2 rho_f cd(Re) (pi d²/4) v², Re = rho_f v d / mu_f (brentq)."""
    weight = (RHO_P - RHO_F) * math.pi * d**3 / 6 * G

    def balance(v):
        return weight - 0.5 * RHO_F * cd(RHO_F * v * d / MU_F) * math.pi * d * d / 4 * v * v

    # bracket: every C_D here is above 12/Re (Dallavalle's >= 23.04/Re), so v_t < 2 x the Stokes velocity
    stokes = (RHO_P - RHO_F) * G * d * d / (18 * MU_F)
    return brentq(balance, 1e-6 * stokes, 2.0 * stokes, xtol=1e-14, rtol=1e-13)


# ------------------------------------------------------------------ runs


def settle_sphere(d, dt, n_steps, every=1, hydrostatic=False):
    """Velocity history (n_steps // every + 1,) [m/s] of a sphere settling from rest (z component)."""
    dem = DEM(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), [d / 2], material(), None, dt,
              gravity=(0.0, 0.0, -G))
    vp = math.pi * d**3 / 6
    history = [0.0]
    for _ in range(n_steps // every):
        u_rel = -dem.vel  # u_f = 0
        k = drag_coefficients("di_felice", 2 * dem.radius, 1.0, u_rel, RHO_F, MU_F)
        dem.fext[:] = k[:, None] * u_rel
        if hydrostatic:  # -V_p grad p with grad p = rho_f g = (0, 0, -rho_f G)
            dem.fext[:, 2] += -vp * (-RHO_F * G)
        else:  # explicit buoyancy -rho_f V_p g
            dem.fext[:, 2] += RHO_F * vp * G
        dem.run(every)
        history.append(float(dem.vel[0, 2]))
    return np.array(history), dem


def response_time(d, v_t):
    """tau = m / K at the terminal velocity [s] (K = net weight / v_t)."""
    m = RHO_P * math.pi * d**3 / 6
    k = (RHO_P - RHO_F) * math.pi * d**3 / 6 * G / v_t
    return m / k


# Diameters chosen (from the force balance) to give terminal Re_p near 0.1, 10 and 100 for sand in water
CASES = [(0.1, 48.7e-6), (10.0, 0.278e-3), (100.0, 0.83e-3)]  # Re_t = 0.0998, 10.0, 100.1


@pytest.mark.parametrize("re_target, d", CASES)
def test_sphere_reaches_di_felice_terminal_velocity(re_target, d):
    v_t = terminal_velocity(d, cd_di_felice_single)
    re_t = RHO_F * v_t * d / MU_F
    assert 0.8 * re_target < re_t < 1.25 * re_target  # the regime asked for
    tau = response_time(d, v_t)
    dt = tau / 50  # drag updated every step: transient lag ~ dt/2 = tau/100
    hist, dem = settle_sphere(d, dt, n_steps=600)  # 12 tau: the deviation decays below 1e-4 of v_t
    measured = -hist[-1]
    assert measured == pytest.approx(v_t, rel=0.01)
    # the claim above, measured: the fixed point is reached to much better than 1 %
    assert abs(measured / v_t - 1) < 1e-3
    assert np.all(np.diff(-hist) >= -1e-12 * v_t)  # monotone approach from rest (no overshoot at dt = tau/50)
    assert abs(dem.vel[0, 0]) == 0 and abs(dem.vel[0, 1]) == 0  # straight down


def test_buoyancy_through_the_hydrostatic_gradient():
    # -V_p grad p with grad p = rho_f g is the same force as -rho_f V_p g: same run to round-off
    d = CASES[1][1]
    v_t = terminal_velocity(d, cd_di_felice_single)
    dt = response_time(d, v_t) / 50
    a, _ = settle_sphere(d, dt, 300)
    b, _ = settle_sphere(d, dt, 300, hydrostatic=True)
    assert np.allclose(a, b, rtol=1e-12, atol=1e-15)


def test_update_interval_limits_the_transient():
    """Re_t ~ 0.1 (nearly Stokes): the DEM history against the ODE m dv/dt = (m - m_f) g - K(v) v (solve_ivp).

    Error model. External forces set before ``run(k)`` act from its first half kick on, so a drag
    computed at the start of a block of k steps and held over it is centred ``k dt / 2`` behind the
    block's midpoint. A lag ``delta`` on ``dv/dt = (v_t - v) / tau`` gives an error
    ``(delta/tau)(t/tau) e^(-t/tau) v_t``, at most ``(delta/tau) / e``; first order in dt.
    """
    d = CASES[0][1]
    v_t = terminal_velocity(d, cd_di_felice_single)
    tau = response_time(d, v_t)
    m = RHO_P * math.pi * d**3 / 6
    weight = (RHO_P - RHO_F) * math.pi * d**3 / 6 * G

    def rhs(t, y):
        v = max(-y[0], 1e-30)
        return [-(weight - 0.5 * RHO_F * cd_di_felice_single(RHO_F * v * d / MU_F) * math.pi * d * d / 4 * v * v)
                / m]

    def measured_and_predicted(steps_per_tau, every):
        dt = tau / steps_per_tau
        hist, _ = settle_sphere(d, dt, 4 * steps_per_tau, every=every)
        t = dt * every * np.arange(len(hist))
        ref = solve_ivp(rhs, (0, t[-1]), [0.0], t_eval=t, rtol=1e-10, atol=1e-14 * v_t).y[0]
        lag = every * dt / 2 / tau
        s = np.linspace(0, 4, 4001)
        return float(np.max(np.abs(hist - ref)) / v_t), float(np.max(lag * s * np.exp(-s)))

    e1, p1 = measured_and_predicted(100, 1)  # measured 0.185 %, predicted 0.184 %
    e1h, p1h = measured_and_predicted(200, 1)  # measured 0.092 %
    e10, p10 = measured_and_predicted(100, 10)  # measured 1.92 %, predicted 1.84 %
    assert e1 == pytest.approx(p1, rel=0.1)
    assert e10 == pytest.approx(p10, rel=0.1)
    assert e1h / e1 == pytest.approx(0.5, abs=0.05)  # first order in dt


# ------------------------------------------------------------------ clumps


@functools.lru_cache(maxsize=None)
def template_and_factors(name, d_eq):
    """Built-in template and its shape factors for flow along z (computed once per module run)."""
    t = builtin_template(name, d_eq)
    return t, clump_shape_factors(t.centres, t.radii, t.volume, [0.0, 0.0, 1.0])


def settle_clump(t, d_eq, factors, dt, n_steps):
    clumps = Clumps([t], [0], [[0.0, 0.0, 0.0]])
    dem = DEM(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), material(), None, dt,
              clumps=clumps, gravity=(0.0, 0.0, -G))
    q0 = dem.bq.copy()
    for _ in range(n_steps):
        u_rel = -dem.bvel
        dem.bfext[:, :3] = clump_drag_force([d_eq], 1.0, u_rel, RHO_F, MU_F, factors.phi, factors.phi_perp,
                                            factors.phi_par)
        dem.bfext[:, 2] += RHO_F * t.volume * G  # explicit buoyancy of the clump's volume
        dem.run(1)
    return dem, q0


@pytest.mark.parametrize("name", ["S1", "S2"])
def test_clump_reaches_holzer_sommerfeld_terminal_velocity(name):
    d_eq = 0.5e-3
    # flow along z relative to the grain: S1's axis (x) lies across it (broadside), S2's ring (x-y) faces it
    t, f = template_and_factors(name, d_eq)
    v_t = terminal_velocity(d_eq, lambda re: cd_holzer_sommerfeld(re, f.phi, f.phi_perp, f.phi_par))
    re_t = RHO_F * v_t * d_eq / MU_F
    assert 10 < re_t < 100
    tau = response_time(d_eq, v_t)
    dem, q0 = settle_clump(t, d_eq, f, tau / 50, 600)
    measured = -dem.bvel[0, 2]
    assert measured == pytest.approx(v_t, rel=0.05)  # issue 5's tolerance
    assert abs(measured / v_t - 1) < 1e-3  # measured: the fixed point, as for the spheres
    # force at the centre, no fluid torque: the clump neither turns nor drifts sideways
    assert np.allclose(dem.bq, q0, atol=1e-12)
    assert np.all(np.abs(dem.bvel[0, :2]) < 1e-12 * v_t)
    # the shape slows the grain below the sphere of equal volume (Hölzer–Sommerfeld at phi = 1)
    v_sphere = terminal_velocity(d_eq, lambda re: cd_holzer_sommerfeld(re, 1.0, 1.0, 1.0))
    assert measured < v_sphere


def test_sphericity_only_assumption_against_measured_factors():
    # With only the sphericity known, phi_perp = phi_par = phi. For S2 face-on the measured crosswise and
    # lengthwise sphericities are well below Wadell's phi, so the assumption settles the grain faster.
    d_eq = 0.5e-3
    _, f = template_and_factors("S2", d_eq)
    only = shape_factors_from_sphericity(f.phi)
    v_measured = terminal_velocity(d_eq, lambda re: cd_holzer_sommerfeld(re, f.phi, f.phi_perp, f.phi_par))
    v_only = terminal_velocity(d_eq, lambda re: cd_holzer_sommerfeld(re, only.phi, only.phi_perp, only.phi_par))
    assert f.phi_perp < f.phi and f.phi_par < f.phi
    assert v_only > v_measured
