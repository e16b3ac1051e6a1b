"""Contact laws as small pure functions (compiled with numba, callable from Python).

Hertz–Mindlin with viscous damping from restitution, exactly as LIGGGHTS 3.8
(``normal_model_hertz.h``, ``tangential_model_history.h``,
``rolling_model_epsd2.h``, ``rolling_model_cdt.h``); the same formulas are
written out in ``../shared/bench/liggghts/README.md`` and in ref. 003 eqs. 5–11
(with the misprints of 003 notes §2.10 corrected).

With ``R*`` the effective radius, ``m*`` the effective mass, ``Y*``, ``G*`` the
effective moduli and ``beta = ln e / sqrt(ln² e + pi²)``:

    S_n = 2 Y* sqrt(R* delta),   k_n = 4/3 Y* sqrt(R* delta)
    S_t = 8 G* sqrt(R* delta),   k_t = S_t
    gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),  gamma_t likewise with S_t
    F_n = k_n delta - gamma_n v_n        (along n, from j to i)
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["hertz_mindlin", "hertz_normal", "damping_coefficient", "hertz_contact_time", "sjkr_cohesion",
           "SQRT_5_6"]

SQRT_5_6 = math.sqrt(5.0 / 6.0)


@njit(cache=True, inline="always")
def damping_coefficient(beta: float, stiffness: float, m_eff: float) -> float:
    """``gamma = -2 sqrt(5/6) beta sqrt(S m*)`` [kg/s] (LIGGGHTS; Tsuji et al. 1992 form)."""
    return -2.0 * SQRT_5_6 * beta * math.sqrt(stiffness * m_eff)


@njit(cache=True, inline="always")
def hertz_mindlin(delta: float, r_eff: float, m_eff: float, y_star: float, g_star: float, beta: float):
    """Stiffnesses and damping of a Hertz–Mindlin contact: ``(k_n, k_t, gamma_n, gamma_t)``.

    ``k_n = 4/3 Y* sqrt(R* delta)``, ``k_t = S_t = 8 G* sqrt(R* delta)``,
    ``gamma = -2 sqrt(5/6) beta sqrt(S m*)`` with ``S_n = 2 Y* sqrt(R* delta)``.
    The kernels call this for every pair and wall contact.
    """
    sq = math.sqrt(r_eff * delta)
    s_n = 2.0 * y_star * sq
    k_n = 4.0 / 3.0 * y_star * sq
    s_t = 8.0 * g_star * sq
    return k_n, s_t, damping_coefficient(beta, s_n, m_eff), damping_coefficient(beta, s_t, m_eff)


@njit(cache=True, inline="always")
def sjkr_cohesion(dist: float, r_i: float, r_j: float, k_coh: float) -> float:
    """Simplified-JKR cohesive pull ``k_coh A`` [N] (subtract it from the normal force).

    ``A`` is the area of the overlap circle of two spheres at centre distance ``dist``,
    ``A = -pi/4 (d - r_i - r_j)(d + r_i - r_j)(d - r_i + r_j)(d + r_i + r_j) / d²``, or of a
    sphere at distance ``dist`` from a plane (``r_j = 0``), ``A = pi (r_i² - d²)``;
    ``k_coh`` is the cohesion energy density [J/m³] (LIGGGHTS 3.8 ``cohesion_model_sjkr.h``).
    """
    if r_j == 0.0:
        area = math.pi * (r_i * r_i - dist * dist)
    else:
        area = -math.pi / 4.0 * ((dist - r_i - r_j) * (dist + r_i - r_j) * (dist - r_i + r_j)
                                 * (dist + r_i + r_j)) / (dist * dist)
    return k_coh * area


@njit(cache=True)
def hertz_normal(delta: float, v_n: float, r_eff: float, m_eff: float, y_star: float, beta: float):
    """Hertz normal force with damping: returns ``(F_n, k_n, S_n)``.

    Parameters: overlap ``delta`` [m] (> 0), normal approach velocity ``v_n``
    [m/s] (``(v_i - v_j) . n``, negative when approaching), effective radius
    and mass, effective modulus ``Y*`` [Pa], damping factor ``beta``.
    ``F_n = k_n delta - gamma_n v_n``; not clipped when negative (LIGGGHTS'
    ``limitForce`` off).
    """
    k_n, _, gamma_n, _ = hertz_mindlin(delta, r_eff, m_eff, y_star, 0.0, beta)
    return k_n * delta - gamma_n * v_n, k_n, 2.0 * y_star * math.sqrt(r_eff * delta)


def hertz_contact_time(r_eff: float, m_eff: float, y_star: float, v_impact: float) -> float:
    """Duration of an elastic Hertz impact, ``2.868 (m*² / (R* Y*'² v))^(1/5)`` [s].

    With the Hertz force ``F = (4/3) Y* sqrt(R*) delta^(3/2)`` (so Hertz's
    ``E*`` is ``Y*`` here), ``t_c = 2.86813 (m*² / (R* E*² v))^(1/5)``
    (Johnson, *Contact Mechanics*, 1985, §11.4: ``t = 2.87 (m²/(R E² V))^(1/5)``).
    """
    return 2.868130 * (m_eff**2 / (r_eff * y_star**2 * v_impact)) ** 0.2
