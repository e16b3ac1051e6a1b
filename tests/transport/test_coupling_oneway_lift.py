"""One-way coupled lift and torque in the DEM: spin-down in still fluid, Saffman drift in a linear shear flow.

The fluid is prescribed (no fluid solver): water, rho_f = 1000 kg/m³, mu_f = 1e-3 Pa s,
alpha = 1. Forces are recomputed from the whole-step state before every ``DEM.run(1)``
and written into ``DEM.fext`` / ``DEM.text`` (a lag of about one step, see
docs/physics.md, "Particle–fluid forces"). Buoyancy is explicit (``-rho_f V_p g``).
"""

import math

import numba
import numpy as np
import pytest
from scipy.optimize import fsolve

from transport.config import Material
from transport.coupling import (drag_coefficients, magnus_force, relative_rotation, rotational_drag_torque,
                                saffman_mei_force)
from transport.dem import DEM

RHO_F, MU_F, RHO_P = 1000.0, 1e-3, 2650.0


@pytest.fixture(autouse=True)
def one_numba_thread():
    """One grain: threads only add wake-up cost, and on a loaded machine (more busy threads than cores) a parallel
    region per step can take milliseconds; run these on one thread and restore the count after."""
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(n)


def material():
    # no contacts: the modulus only sets the DEM's dt limit
    return Material(density=RHO_P, young=1e3, poisson=0.3, restitution=0.5)


def test_spin_down_in_still_fluid_is_stokes():
    # Re_r < 32: T = -pi mu d³ omega (Stokes' 8 pi mu R³), I = m d²/10 = rho_p pi d^5 / 60, so
    # omega(t) = omega_0 exp(-t / tau_r), tau_r = I / (pi mu d³) = rho_p d² / (60 mu).
    d, w0 = 0.5e-3, 20.0  # Re_r = 1000 * 0.25e-6 * 20 / 1e-3 = 5
    tau_r = RHO_P * d * d / (60 * MU_F)  # 11.04 ms
    dt = tau_r / 400
    dem = DEM(np.zeros((1, 3)), np.zeros((1, 3)), [[0.0, 0.0, w0]], [d / 2], material(), None, dt,
              gravity=(0.0, 0.0, 0.0))
    for _ in range(400):  # to t = tau_r
        dem.text[:] = rotational_drag_torque(2 * dem.radius, np.zeros((1, 3)), dem.omega, RHO_F, MU_F)
        dem.run(1)
    # a lag of ~dt on an exponential decay errs by ~(dt/tau_r)(t/tau_r) = 0.25 % at t = tau_r
    assert dem.omega[0, 2] / w0 == pytest.approx(math.exp(-1.0), rel=5e-3)
    assert dem.omega[0, 0] == 0 and dem.omega[0, 1] == 0


def saffman_expected(d, shear, weight_x, m):
    """Steady drift in u_f = (G z, 0, 0) under a net body force weight_x along x, solved independently.

    Unknowns: the slip s_x = (u_f - u_p)_x and the drift v_z. At a steady drift the particle's x velocity must
    follow the fluid's, du_p/dt = G v_z. With u_rel = (s_x, 0, -v_z), omega_f = (0, G, 0):
    u_rel x omega_f = (v_z G, 0, s_x G);  spin settled at curl/2 (no Magnus, no torque).
      x:  K s_x + C_S G v_z + weight_x = m G v_z
      z: -K v_z + C_S G s_x = 0
    with K (Di Felice, alpha = 1) = 1/2 rho (0.63 + 4.8/sqrt(Re))² A |u_rel| and
    C_S = 4.1126/sqrt(Re_s) f(Re_p, Re_s) rho pi/8 d³ (Mei's f, Re_p <= 40), written out again here.
    """
    area = math.pi * d * d / 4

    def k_drag(w):
        re = RHO_F * w * d / MU_F
        return 0.5 * RHO_F * (0.63 + 4.8 / math.sqrt(re)) ** 2 * area * w

    def c_saffman(w):
        re_p = RHO_F * w * d / MU_F
        re_s = RHO_F * d * d * shear / MU_F
        b = math.sqrt(0.5 * re_s / re_p)
        f = (1 - 0.3314 * b) * math.exp(-0.1 * re_p) + 0.3314 * b
        return 4.1126 / math.sqrt(re_s) * f * RHO_F * math.pi / 8 * d**3

    def eqs(x):
        s, v = x
        w = math.hypot(s, v)
        return [k_drag(w) * s + c_saffman(w) * shear * v + weight_x - m * shear * v,
                -k_drag(w) * v + c_saffman(w) * shear * s]

    s0 = -weight_x / k_drag(0.03)
    s, v = fsolve(eqs, [s0, 0.01 * s0], xtol=1e-13)
    return s, v


def test_saffman_drift_in_linear_shear():
    # sand d = 0.278 mm pulled along -x by g (Re_p ~ 10) through u_f = (G z, 0, 0), G = 25 1/s:
    # Re_s = 1000 * 0.278e-3² * 25 / 1e-3 = 1.93, beta_s = Re_s / (2 Re_p) ~ 0.1 (inside Mei's fit range)
    d, shear, g = 0.278e-3, 25.0, 9.81
    vp = math.pi * d**3 / 6
    m = RHO_P * vp
    weight_x = -(RHO_P - RHO_F) * vp * g
    s_exp, vz_exp = saffman_expected(d, shear, weight_x, m)
    assert vz_exp > 0  # lagging the flow (s_x > 0), the sphere drifts towards the faster fluid (+z)
    tau = 6.2e-3  # m / K at Re 10 (tests/transport/test_coupling_terminal.py: response time of this sphere)
    dt = tau / 50
    dem = DEM(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), [d / 2], material(), None, dt,
              gravity=(-g, 0.0, 0.0))
    for _ in range(600):  # ~12 tau; the spin settles in ~tau_r = rho_p d²/(60 mu) = 3.4 ms
        z = dem.pos[:, 2]
        u_f = np.column_stack([shear * z, np.zeros_like(z), np.zeros_like(z)])
        vort = np.tile([0.0, shear, 0.0], (len(z), 1))
        u_rel = u_f - dem.vel
        dd = 2 * dem.radius
        k = drag_coefficients("di_felice", dd, 1.0, u_rel, RHO_F, MU_F)
        dem.fext[:] = (k[:, None] * u_rel + saffman_mei_force(dd, u_rel, vort, RHO_F, MU_F)
                       + magnus_force(dd, u_rel, vort, dem.omega, RHO_F, MU_F))
        dem.fext[:, 0] += RHO_F * vp * g  # explicit buoyancy against the -x "gravity"
        dem.text[:] = rotational_drag_torque(dd, vort, dem.omega, RHO_F, MU_F)
        dem.run(1)
    z = dem.pos[0, 2]
    slip = shear * z - dem.vel[0, 0]
    assert dem.vel[0, 2] == pytest.approx(vz_exp, rel=0.01)
    assert slip == pytest.approx(s_exp, rel=0.01)
    # the spin has settled at the fluid's rotation curl/2 = G/2 about y: no Magnus lift left
    omega_rel = relative_rotation(np.array([[0.0, shear, 0.0]]), dem.omega)
    assert np.linalg.norm(omega_rel) < 1e-3 * shear / 2
