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
           "tangential_spring", "rolling_resistance", "contact_law", "pair_contact", "plane_contact", "SQRT_5_6",
           "ROLL_OFF", "ROLL_CDT", "ROLL_EPSD2"]

ROLL_OFF, ROLL_CDT, ROLL_EPSD2 = 0, 1, 2
"""Rolling-resistance models (``Material.rolling_code``)."""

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


# The laws below are written with conditional expressions, not branches, and never divide by
# zero on a path whose result is kept: the pair kernel maps ``pair_contact`` over a block of
# contacts in one loop that the compiler vectorises (the selects become masks).


@njit(cache=True, inline="always")
def tangential_spring(vtx, vty, vtz, nx, ny, nz, sx, sy, sz, k_t, gamma_t, mu, fn_abs, dt):
    """Mindlin spring with history and Coulomb cap (LIGGGHTS ``tangential_model_history.h``).

    The spring ``s`` [m] grows by ``v_t dt`` and is projected onto the tangent plane (normal ``n``);
    ``F_t = -k_t s - gamma_t v_t``; where ``k_t |s| > mu |F_n|`` the force is capped,
    ``F_t = -mu |F_n| s/|s|``, and the spring shortened to ``s = -F_t/k_t``.
    Returns ``(F_t xyz [N], s xyz [m])``.
    """
    sx = sx + vtx * dt
    sy = sy + vty * dt
    sz = sz + vtz * dt
    sn = sx * nx + sy * ny + sz * nz
    sx -= sn * nx
    sy -= sn * ny
    sz -= sn * nz
    s_mag = math.sqrt(sx * sx + sy * sy + sz * sz)
    cap = mu * fn_abs
    slide = k_t * s_mag > cap
    cut = slide and s_mag > 0.0  # (a zero spring that "slides" gives no force)
    # products with reciprocals, as LIGGGHTS writes them (6 divisions fewer per pair than dividing each
    # component; the rounding differs in the last bits)
    ratio = cap / s_mag if cut else 0.0
    inv_kt = 1.0 / k_t
    ftx = -ratio * sx if slide else -k_t * sx - gamma_t * vtx
    fty = -ratio * sy if slide else -k_t * sy - gamma_t * vty
    ftz = -ratio * sz if slide else -k_t * sz - gamma_t * vtz
    return ftx, fty, ftz, (-ftx * inv_kt if cut else sx), (-fty * inv_kt if cut else sy), (-ftz * inv_kt if cut else sz)


@njit(cache=True, inline="always")
def rolling_resistance(wx, wy, wz, nx, ny, nz, mx, my, mz, model, mu_r, r_eff, k_n, delta, k_t, fn_abs, dt):
    """Rolling-resistance torque on i from the relative angular velocity ``w`` [rad/s] (its part
    along ``n`` removed), and the new rolling spring ``M`` [N m] (kept only by epsd2).

    cdt (LIGGGHTS ``rolling_model_cdt.h``): ``-mu_r k_n delta R* w/|w|``, no spring.
    epsd2 (``rolling_model_epsd2.h``): ``M += k_r w dt`` with ``k_r = k_t R*²``, capped at
    ``|M| <= mu_r R* |F_n|``; torque ``-M``. off: none. Returns ``(torque xyz, M xyz)``.
    """
    wn = wx * nx + wy * ny + wz * nz
    wx -= wn * nx
    wy -= wn * ny
    wz -= wn * nz
    if model == ROLL_CDT:
        w_mag = math.sqrt(wx * wx + wy * wy + wz * wz)
        still = w_mag == 0.0
        m = 0.0 if still else mu_r * k_n * delta * r_eff / w_mag
        return (0.0 if still else -m * wx), (0.0 if still else -m * wy), (0.0 if still else -m * wz), mx, my, mz
    if model == ROLL_EPSD2:
        k_r = k_t * r_eff * r_eff
        mx = mx + k_r * wx * dt
        my = my + k_r * wy * dt
        mz = mz + k_r * wz * dt
        m_mag = math.sqrt(mx * mx + my * my + mz * mz)
        cap = mu_r * r_eff * fn_abs
        over = m_mag > cap and m_mag > 0.0
        mx = mx * (cap / m_mag) if over else mx
        my = my * (cap / m_mag) if over else my
        mz = mz * (cap / m_mag) if over else mz
        return -mx, -my, -mz, mx, my, mz
    return 0.0, 0.0, 0.0, mx, my, mz


@njit(cache=True, inline="always")
def contact_law(nx, ny, nz, delta, r_eff, m_eff, ci, cj, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz,
                sx, sy, sz, mx, my, mz, f_coh, law, roll_model, dt):
    """Hertz–Mindlin contact of i with j given the contact's geometry (LIGGGHTS 3.8, see the module
    docstring): the law :func:`pair_contact` and :func:`plane_contact` share.

    Unit normal ``n`` from j to i, overlap ``delta`` [m], effective radius and mass, lever arms
    ``c_i``, ``c_j`` [m] from the centres to the contact point, ``v_i - v_j`` [m/s], ``w_i``, ``w_j``
    [rad/s], the tangential spring ``s`` [m] and rolling spring ``M`` [N m] (i relative to j), the
    SJKR cohesive pull ``f_coh`` [N] (0: none) and ``law = (Y*, G*, beta, mu, mu_r)``. The tangential
    velocity at the contact is ``v_t = v_r - (v_r.n) n - (c_i w_i + c_j w_j) x n``. (The material
    comes as one tuple: a call of more than 30 arguments is compiled by CPython as a call with
    ``*args``, which numba cannot inline.)
    Returns (force on i xyz [N] (on j: its negative), torque on i xyz, torque on j xyz [N m],
    new s xyz, new M xyz).
    """
    y_star, g_star, beta, mu, mu_r = law
    vn = vrx * nx + vry * ny + vrz * nz
    wrx = ci * wix + cj * wjx
    wry = ci * wiy + cj * wjy
    wrz = ci * wiz + cj * wjz
    vtx = vrx - vn * nx - (wry * nz - wrz * ny)
    vty = vry - vn * ny - (wrz * nx - wrx * nz)
    vtz = vrz - vn * nz - (wrx * ny - wry * nx)
    k_n, k_t, gamma_n, gamma_t = hertz_mindlin(delta, r_eff, m_eff, y_star, g_star, beta)
    fn = k_n * delta - gamma_n * vn
    fn_abs = abs(fn)
    fn = fn - f_coh
    ftx, fty, ftz, sx, sy, sz = tangential_spring(vtx, vty, vtz, nx, ny, nz, sx, sy, sz, k_t, gamma_t, mu,
                                                  fn_abs, dt)
    # torque of F_t on i: -c_i n x F_t ; on j: -c_j n x F_t ; rolling resistance: +M_r on i, -M_r on j
    tx = ny * ftz - nz * fty
    ty = nz * ftx - nx * ftz
    tz = nx * fty - ny * ftx
    mrx, mry, mrz, mx, my, mz = rolling_resistance(wix - wjx, wiy - wjy, wiz - wjz, nx, ny, nz, mx, my, mz,
                                                   roll_model, mu_r, r_eff, k_n, delta, k_t, fn_abs, dt)
    return (fn * nx + ftx, fn * ny + fty, fn * nz + ftz, -ci * tx + mrx, -ci * ty + mry, -ci * tz + mrz,
            -cj * tx - mrx, -cj * ty - mry, -cj * tz - mrz, sx, sy, sz, mx, my, mz)


@njit(cache=True, inline="always")
def pair_contact(dx, dy, dz, r_i, r_j, m_i, m_j, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz,
                 sx, sy, sz, mx, my, mz, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """Hertz–Mindlin contact of two touching spheres (:func:`contact_law`).

    ``d = x_i - x_j`` [m] (``|d| < r_i + r_j``), radii [m], masses [kg], ``v_i - v_j`` [m/s],
    ``w_i``, ``w_j`` [rad/s], the tangential spring ``s`` [m] and rolling spring ``M`` [N m] of
    the pair (i relative to j). The contact point sits at ``c_i = r_i - delta/2`` from i
    (``c_j`` from j); ``R* = r_i r_j / (r_i + r_j)``, ``m* = m_i m_j / (m_i + m_j)``. SJKR cohesion
    when ``k_coh > 0``. Returns (force on i xyz [N] (on j: its negative), torque on i xyz, torque
    on j xyz [N m], new s xyz, new M xyz).
    """
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    rsum = r_i + r_j
    delta = rsum - dist
    f_coh = sjkr_cohesion(dist, r_i, r_j, k_coh) if k_coh > 0.0 else 0.0
    inv = 1.0 / dist
    return contact_law(dx * inv, dy * inv, dz * inv, delta, r_i * r_j / rsum, m_i * m_j / (m_i + m_j),
                       r_i - 0.5 * delta, r_j - 0.5 * delta, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz,
                       sx, sy, sz, mx, my, mz, f_coh, (y_star, g_star, beta, mu, mu_r), roll_model, dt)


@njit(cache=True, inline="always")
def plane_contact(nx, ny, nz, delta, d, r, m, ux, uy, uz, wx, wy, wz, sx, sy, sz, mx, my, mz,
                  y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """Hertz–Mindlin contact of a sphere with a plane (:func:`contact_law` with ``R* = r``,
    ``m* = m``, ``c_i = r - delta/2``, the plane not turning).

    Unit normal ``n`` from the plane to the sphere, overlap ``delta`` [m], centre distance ``d``
    [m] (for SJKR cohesion, ``k_coh > 0``), radius and mass, the sphere's velocity relative to the
    plane ``u`` [m/s] and spin ``w`` [rad/s], springs ``s`` [m], ``M`` [N m].
    Returns (force xyz [N], torque xyz [N m] on the sphere, new s xyz, new M xyz).
    """
    f_coh = sjkr_cohesion(d, r, 0.0, k_coh) if k_coh > 0.0 else 0.0
    fx, fy, fz, tx, ty, tz, _, _, _, sx, sy, sz, mx, my, mz = contact_law(
        nx, ny, nz, delta, r, m, r - 0.5 * delta, 0.0, ux, uy, uz, wx, wy, wz, 0.0, 0.0, 0.0,
        sx, sy, sz, mx, my, mz, f_coh, (y_star, g_star, beta, mu, mu_r), roll_model, dt)
    return fx, fy, fz, tx, ty, tz, sx, sy, sz, mx, my, mz
