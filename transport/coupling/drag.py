"""Drag laws of one sphere in a suspension: Di Felice, Schiller–Naumann, Wen–Yu, Ergun, Gidaspow.

Every law takes scalars ``(d, alpha, slip, rho_f, mu_f)`` and returns the drag
coefficient ``K`` [kg/s] of one sphere, so that the drag force on it is

    F_d = K (u_f - u_p)                                                  [N]

with ``d`` the diameter [m], ``alpha`` the fluid volume fraction (void
fraction) at the particle [-], ``slip = |u_f - u_p|`` [m/s], ``rho_f`` the fluid
density [kg/m³] and ``mu_f`` its dynamic viscosity [Pa s]. The momentum-exchange
coefficient per unit volume of a suspension of such spheres is
``beta = K (1 - alpha) / V_p`` [kg/(m³ s)] (:func:`exchange_coefficient`).

One particle Reynolds number is used by every law here (Di Felice 1994; seed 004 eq. 7):

    Re_p = alpha rho_f |u_f - u_p| d / mu_f                              (superficial slip)

so that Wen–Yu's ``C_D(alpha Re)`` (Gidaspow 1994, eq. 5.74 convention) and
Di Felice's ``C_D(Re_p)`` are evaluated at the same number.

The laws are written through ``C_D Re_p`` (finite at ``Re_p = 0``):
``K = (1/2) rho_f C_D A |u| (...) = (1/2) A (C_D Re_p) mu_f / (alpha d) (...)``,
``A = pi d² / 4``, so a particle at rest relative to the fluid gets its Stokes-limit
coefficient, not a division by zero.

Coupling model: these are the drag forces of CFDEM "model A" (Zhou et al. 2010,
J. Fluid Mech. 661, set I; seed 003 §2.3 notes): the pressure-gradient force
``-V_p grad p`` is a separate force (:mod:`transport.coupling.lift`), and the
fluid's momentum equation carries ``-alpha grad p``. For Ergun this makes the
bed's pressure gradient ``-dp/dx = beta u / alpha`` equal Ergun's equation.

References
----------
Di Felice R. (1994), Int. J. Multiphase Flow 20, 153–159 (voidage function, eq. 7 of seed 004).
Dallavalle J. M. (1948), Micromeritics (``C_D = (0.63 + 4.8 / sqrt(Re))²``).
Schiller L., Naumann A. (1933), Z. Ver. Dtsch. Ing. 77, 318.
Wen C. Y., Yu Y. H. (1966), Chem. Eng. Prog. Symp. Ser. 62, 100.
Ergun S. (1952), Chem. Eng. Prog. 48, 89.
Gidaspow D. (1994), Multiphase Flow and Fluidization, Academic Press (Ergun for alpha <= 0.8, Wen–Yu above).
Seed 004 eqs. 6–7 (misprints: ``4.8/Re_p`` must be ``4.8/sqrt(Re_p)``; ``log`` is ``log10``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["reynolds_particle", "cd_dallavalle", "cd_schiller_naumann", "di_felice_chi",
           "k_di_felice", "k_schiller_naumann", "k_wen_yu", "k_ergun", "k_gidaspow",
           "GIDASPOW_SWITCH", "WEN_YU_EXPONENT", "DRAG_LAWS", "exchange_coefficient",
           "drag_coefficients", "drag_force", "particle_volume"]

GIDASPOW_SWITCH = 0.8
"""Void fraction at which Gidaspow switches from Ergun (alpha <= 0.8) to Wen–Yu (alpha > 0.8)."""

WEN_YU_EXPONENT = -2.65
"""Wen–Yu's voidage exponent on ``beta`` (``alpha^-2.65``); per particle the force goes as ``alpha^-1.65``."""

DRAG_LAWS = ("di_felice", "schiller_naumann", "wen_yu", "ergun", "gidaspow")
"""Names of the drag laws (the integer code of a law is its index here)."""


@njit(cache=True)
def particle_volume(d):
    """Volume of a sphere of diameter ``d`` [m]: ``pi d³ / 6`` [m³]."""
    return math.pi * d * d * d / 6.0


@njit(cache=True)
def reynolds_particle(d, alpha, slip, rho_f, mu_f):
    """Particle Reynolds number ``Re_p = alpha rho_f slip d / mu_f`` [-] (superficial slip; seed 004 eq. 7)."""
    return alpha * rho_f * slip * d / mu_f


@njit(cache=True)
def cd_dallavalle(re):
    """Dallavalle drag coefficient ``C_D = (0.63 + 4.8 / sqrt(Re))²`` [-] used by Di Felice (1994).

    Seed 004 eq. 7 prints ``4.8 / Re_p``: a misprint (004 notes §2.6). As ``Re -> 0``,
    ``C_D -> 23.04 / Re``: 4 % below Stokes' ``24 / Re``.
    """
    return (0.63 + 4.8 / math.sqrt(re)) ** 2


@njit(cache=True)
def _cd_re_dallavalle(re):
    """``C_D Re = (0.63 sqrt(Re) + 4.8)²`` (finite at Re = 0)."""
    s = 0.63 * math.sqrt(re) + 4.8
    return s * s


@njit(cache=True)
def cd_schiller_naumann(re):
    """Schiller–Naumann ``C_D = 24 / Re (1 + 0.15 Re^0.687)`` for ``Re <= 1000``, ``0.44`` above [-]."""
    if re <= 1000.0:
        return 24.0 / re * (1.0 + 0.15 * re**0.687)
    return 0.44


@njit(cache=True)
def _cd_re_schiller_naumann(re):
    if re <= 1000.0:
        return 24.0 * (1.0 + 0.15 * re**0.687)
    return 0.44 * re


@njit(cache=True)
def di_felice_chi(re):
    """Di Felice's voidage exponent ``chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)² / 2)`` [-].

    ``chi -> 3.7`` as ``Re -> 0`` (and at ``Re = 0`` exactly); minimum 3.05 at ``Re = 10^1.5``.
    """
    if re <= 0.0:
        return 3.7
    t = 1.5 - math.log10(re)
    return 3.7 - 0.65 * math.exp(-0.5 * t * t)


@njit(cache=True)
def k_di_felice(d, alpha, slip, rho_f, mu_f):
    """Di Felice (1994) drag coefficient of one sphere ``K`` [kg/s], ``F_d = K (u_f - u_p)``.

    ``F_d = 1/2 rho_f C_D (pi d²/4) alpha^(2 - chi) |u_f - u_p| (u_f - u_p)`` (seed 004 eq. 6),
    ``C_D`` of Dallavalle and ``chi`` of :func:`di_felice_chi`, both at ``Re_p`` (superficial slip).
    At ``alpha = 1``, ``Re_p -> 0``: ``K -> 2.88 pi mu_f d`` (0.96 of Stokes' ``3 pi mu_f d``).
    """
    re = alpha * rho_f * slip * d / mu_f
    area = 0.25 * math.pi * d * d
    return 0.5 * area * _cd_re_dallavalle(re) * mu_f / (alpha * d) * alpha ** (2.0 - di_felice_chi(re))


@njit(cache=True)
def k_schiller_naumann(d, alpha, slip, rho_f, mu_f):
    """Schiller–Naumann drag coefficient of one isolated sphere ``K`` [kg/s].

    ``F_d = 1/2 rho_f C_D(Re_p) (pi d²/4) |u_f - u_p| (u_f - u_p)``, no voidage function: a
    single-sphere law, meant for ``alpha = 1`` (Stokes' ``3 pi mu_f d`` as ``Re_p -> 0``).
    At ``alpha < 1`` it is Wen–Yu without Wen–Yu's hindrance factor ``alpha^-1.65``
    (``Re_p`` keeps the one definition of this module).
    """
    re = alpha * rho_f * slip * d / mu_f
    area = 0.25 * math.pi * d * d
    return 0.5 * area * _cd_re_schiller_naumann(re) * mu_f / (alpha * d)


@njit(cache=True)
def k_wen_yu(d, alpha, slip, rho_f, mu_f):
    """Wen–Yu (1966) drag coefficient of one sphere ``K`` [kg/s].

    ``beta = 3/4 C_D alpha (1 - alpha) rho_f |u_f - u_p| / d alpha^-2.65`` with the Schiller–Naumann
    ``C_D(Re_p)`` (Gidaspow 1994); per particle ``K = beta V_p / (1 - alpha)``, i.e.
    ``F_d = 1/2 rho_f C_D (pi d²/4) alpha^-1.65 |u_f - u_p| (u_f - u_p)``.
    """
    re = alpha * rho_f * slip * d / mu_f
    area = 0.25 * math.pi * d * d
    return 0.5 * area * _cd_re_schiller_naumann(re) * mu_f / (alpha * d) * alpha ** (WEN_YU_EXPONENT + 1.0)


@njit(cache=True)
def k_ergun(d, alpha, slip, rho_f, mu_f):
    """Ergun (1952) drag coefficient of one sphere in a dense bed ``K`` [kg/s], Gidaspow's form.

    ``beta = 150 (1 - alpha)² mu_f / (alpha d²) + 1.75 (1 - alpha) rho_f |u_f - u_p| / d``;
    per particle ``K = beta V_p / (1 - alpha) = V_p (150 (1 - alpha) mu_f / (alpha d²) + 1.75 rho_f slip / d)``.
    With ``-alpha grad p = beta (u_p - u_f)`` (model A, fixed bed) and the superficial velocity
    ``U = alpha (u_f - u_p)`` this is Ergun's ``-dp/dx = 150 mu U (1-alpha)²/(alpha³ d²) + 1.75 rho U² (1-alpha)/(alpha³ d)``.
    """
    vp = math.pi * d * d * d / 6.0
    return vp * (150.0 * (1.0 - alpha) * mu_f / (alpha * d * d) + 1.75 * rho_f * slip / d)


@njit(cache=True)
def k_gidaspow(d, alpha, slip, rho_f, mu_f):
    """Gidaspow (1994): Ergun for ``alpha <= 0.8``, Wen–Yu for ``alpha > 0.8`` [kg/s] (a sharp switch, no blending).

    The switch is discontinuous: at ``Re_p -> 0`` Ergun is 1.153 times Wen–Yu at ``alpha = 0.8``
    (``7.5 / (18 * 0.2 * 0.8^-2.65)``), and the jump grows with ``Re_p`` (3.67 as ``Re_p -> inf``).
    """
    if alpha <= GIDASPOW_SWITCH:
        return k_ergun(d, alpha, slip, rho_f, mu_f)
    return k_wen_yu(d, alpha, slip, rho_f, mu_f)


@njit(cache=True)
def drag_law(code, d, alpha, slip, rho_f, mu_f):
    """``K`` [kg/s] of the law ``DRAG_LAWS[code]``."""
    if code == 0:
        return k_di_felice(d, alpha, slip, rho_f, mu_f)
    if code == 1:
        return k_schiller_naumann(d, alpha, slip, rho_f, mu_f)
    if code == 2:
        return k_wen_yu(d, alpha, slip, rho_f, mu_f)
    if code == 3:
        return k_ergun(d, alpha, slip, rho_f, mu_f)
    return k_gidaspow(d, alpha, slip, rho_f, mu_f)


@njit(cache=True)
def _drag_coefficients(code, d, alpha, u_rel, rho_f, mu_f, out):
    for i in range(d.shape[0]):
        slip = math.sqrt(u_rel[i, 0] ** 2 + u_rel[i, 1] ** 2 + u_rel[i, 2] ** 2)
        out[i] = drag_law(code, d[i], alpha[i], slip, rho_f, mu_f)
    return out


@njit(cache=True)
def exchange_coefficient(k, d, alpha):
    """Momentum-exchange coefficient per unit volume ``beta = K (1 - alpha) / V_p`` [kg/(m³ s)]."""
    return k * (1.0 - alpha) / (math.pi * d * d * d / 6.0)


def _law_code(law: str) -> int:
    if law not in DRAG_LAWS:
        raise ValueError(f"law = {law!r} must be one of {DRAG_LAWS}")
    return DRAG_LAWS.index(law)


def _check_inputs(d, alpha, u_rel, rho_f, mu_f):
    d = np.ascontiguousarray(d, dtype=np.float64).reshape(-1)
    n = d.shape[0]
    alpha = np.ascontiguousarray(np.broadcast_to(np.asarray(alpha, dtype=np.float64), (n,)))
    u_rel = np.ascontiguousarray(u_rel, dtype=np.float64)
    if u_rel.size != 3 * n:
        raise ValueError(f"u_rel has shape {u_rel.shape}; expected ({n}, 3) for {n} diameters")
    u_rel = u_rel.reshape(n, 3)
    if n and not np.all(d > 0):
        raise ValueError(f"d = {d[~(d > 0)][0]!r} must be > 0 [m]")
    if n and not np.all((alpha > 0) & (alpha <= 1)):
        raise ValueError(f"alpha = {alpha[~((alpha > 0) & (alpha <= 1))][0]!r} must lie in (0, 1]")
    if not np.all(np.isfinite(u_rel)):
        raise ValueError("u_rel contains NaN or infinite values")
    if not (np.isfinite(rho_f) and rho_f > 0):
        raise ValueError(f"rho_f = {rho_f!r} must be > 0 [kg/m³]")
    if not (np.isfinite(mu_f) and mu_f > 0):
        raise ValueError(f"mu_f = {mu_f!r} must be > 0 [Pa s]")
    return d, alpha, u_rel, float(rho_f), float(mu_f)


def drag_coefficients(law: str, d, alpha, u_rel, rho_f: float, mu_f: float, *, out=None) -> np.ndarray:
    """Drag coefficients ``K`` of n spheres [kg/s] by the named law.

    Parameters
    ----------
    law : one of ``DRAG_LAWS``
    d : (n,) float64 [m]
    alpha : (n,) or scalar float64 [-], in (0, 1]
    u_rel : (n, 3) float64 [m/s], ``u_f - u_p`` at each particle
    rho_f : float [kg/m³]; mu_f : float [Pa s]
    out : (n,) float64, optional

    Returns
    -------
    (n,) float64 [kg/s]
    """
    code = _law_code(law)
    d, alpha, u_rel, rho_f, mu_f = _check_inputs(d, alpha, u_rel, rho_f, mu_f)
    out = np.empty(d.shape[0]) if out is None else out
    return _drag_coefficients(code, d, alpha, u_rel, rho_f, mu_f, out)


def drag_force(law: str, d, alpha, u_rel, rho_f: float, mu_f: float) -> np.ndarray:
    """Drag forces ``K (u_f - u_p)`` on n spheres, (n, 3) float64 [N] (arguments as :func:`drag_coefficients`)."""
    k = drag_coefficients(law, d, alpha, u_rel, rho_f, mu_f)
    return k[:, None] * np.ascontiguousarray(u_rel, dtype=np.float64).reshape(-1, 3)
