"""Gap-averaged flow laws for a thin gap of local aperture ``b`` (laminar, parabolic profile).

Between two parallel walls a distance ``b`` apart, laminar flow has the plane
Poiseuille profile across the gap. With ``ū`` the gap-averaged (mean)
velocity and ``ŷ`` the distance from the mid-surface (|ŷ| <= b/2):

    u(ŷ) = 1.5 ū (1 - (2ŷ/b)²)                                   (profile)
    q = b ū = -(b³ / 12 μ) ∇p                                     (cubic law)
    τ_w = μ |du/dŷ| at the wall = 6 μ ū / b                       (wall shear)
    friction per unit volume = 2 τ_w / b = 12 μ ū / b²
    ∫ u² dŷ / (b ū²) = 6/5                                        (momentum profile factor)

References: Zimmerman & Bodvarsson (1996), "Hydraulic conductivity of rock
fractures", Transport in Porous Media 23, 1-30 (cubic law, local cubic law);
Witherspoon et al. (1980), Water Resour. Res. 16, 1016-1024 (cubic law);
Gondret & Rabaud (1997), Phys. Fluids 9, 3267 (gap-averaged momentum with the
6/5 factor and the 12 ν/b² friction: the "Hele-Shaw with inertia" model).

The Brinkman closure (``fluid.gap_closure = "brinkman"``): grains spread uniformly
across the gap, with drag coefficient per unit volume ``β = Σ K / V`` [kg/(m³ s)],
moving at ``v``. Fully developed flow across the gap ``ŷ ∈ [-h, h]``, ``h = b/2``,
``G = -∂p/∂x``:

    α μ w'' - β (w - v) + α G = 0,   w(±h) = 0                    (Brinkman 1947)
    δ = √(α μ / β),  λ = h / δ = (b/2) √(β / (α μ)),  T(λ) = tanh(λ) / λ
    w(ŷ) = (v + αG/β) (1 - cosh(ŷ/δ) / cosh λ),   w̄ = (v + αG/β) (1 - T)
    w(ŷ) = w̄ (1 - cosh(2λŷ/b) / cosh λ) / (1 - T)      -> 1.5 w̄ (1 - (2ŷ/b)²) as λ -> 0
    wall friction per unit gap volume = α 2 τ_w / b = (12 α μ / b²) φ(λ) w̄,
    φ(λ) = λ² T / (3 (1 - T)),  φ(0) = 1,  φ -> λ/3 as λ -> ∞

So the closure multiplies the clean-gap friction ``12 μ / b²`` by ``φ(λ)`` and gives a
grain the Brinkman profile; the gap-mean drag ``β (w̄ - v)`` is unchanged. References:
Brinkman (1947), Appl. Sci. Res. A1, 27 (the equation); the channel solution is
standard, e.g. Nield & Bejan, "Convection in Porous Media" (Springer, 5th ed. 2017),
section 4.5 (fully developed flow in a channel filled with a Brinkman medium).
Each function takes scalars or numpy arrays.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "PROFILE_FACTOR",
    "transmissivity",
    "friction_coefficient",
    "wall_shear_stress",
    "parabolic_velocity",
    "parabolic_vorticity",
    "cubic_law_flow_rate",
    "development_length",
    "brinkman_lambda",
    "brinkman_friction_factor",
    "brinkman_velocity",
    "brinkman_shear",
    "brinkman_vorticity",
]

PROFILE_FACTOR = 6.0 / 5.0
"""Momentum flux of the parabolic profile over that of its mean: ``∫ u² dŷ / (b ū²) = 6/5``."""


def transmissivity(b, mu):
    """Local cubic-law transmissivity ``T = b³ / (12 μ)`` [m³/(Pa s)]: ``q = -T ∇p`` per unit width.

    Parameters
    ----------
    b : float or array [m]
        Local aperture.
    mu : float [Pa s]
        Dynamic viscosity.
    """
    return np.asarray(b, dtype=np.float64) ** 3 / (12.0 * mu)


def friction_coefficient(b, mu):
    """Wall friction per unit volume and unit mean velocity ``κ = 12 μ / b²`` [Pa s/m²].

    The friction force on the fluid is ``-κ ū`` per unit volume: two walls with
    shear ``6 μ ū / b`` each, over the gap ``b``.
    """
    return 12.0 * mu / np.asarray(b, dtype=np.float64) ** 2


def wall_shear_stress(u_mean, b, mu):
    """Wall shear stress of the parabolic profile ``τ_w = 6 μ ū / b`` [Pa] (vector if ``u_mean`` is one).

    Parameters
    ----------
    u_mean : float or (..., 3) array [m/s]
    b : float or (...,) array [m]
    mu : float [Pa s]
    """
    u = np.asarray(u_mean, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if u.ndim == b.ndim + 1:
        b = b[..., None]
    return 6.0 * mu * u / b


def parabolic_velocity(u_mean, y_hat, b):
    """Local velocity at distance ``y_hat`` from the mid-surface: ``u = 1.5 ū (1 - (2ŷ/b)²)`` [m/s].

    Zero at the walls (``|ŷ| = b/2``) and outside the gap (clipped there), 1.5 ū on the mid-surface.

    Parameters
    ----------
    u_mean : float or (..., 3) array [m/s]
        Gap-averaged velocity.
    y_hat : float or (...,) array [m]
        Signed distance from the mid-surface.
    b : float or (...,) array [m]
        Local aperture.
    """
    u = np.asarray(u_mean, dtype=np.float64)
    s = 1.0 - (2.0 * np.asarray(y_hat, dtype=np.float64) / np.asarray(b, dtype=np.float64)) ** 2
    s = 1.5 * np.clip(s, 0.0, None)
    if u.ndim == np.ndim(s) + 1:
        s = s[..., None]
    return u * s


def parabolic_vorticity(u_mean, y_hat, b, normal):
    """Vorticity of the parabolic profile at distance ``y_hat`` from the mid-surface [1/s], (..., 3).

    With ``u = 1.5 ū (1 - 4ŷ²/b²)`` along ``ū`` (in the mid-surface) and ``ŷ`` along the unit normal ``n``,
    ``du/dŷ = -12 ū ŷ / b²`` and ``curl u = n × du/dŷ = -12 (ŷ / b²) (n × ū)``: zero on the mid-surface,
    ``±6 |ū| / b`` at the walls, zero outside the gap (where :func:`parabolic_velocity` clips to zero).
    Slot flow ``ū = (U, 0, 0)``, ``n = +y``: ``curl u = (0, 0, 12 U ŷ / b²)`` (``-du_x/dy``).

    Parameters
    ----------
    u_mean : (..., 3) array [m/s], gap-averaged velocity (tangent to the mid-surface)
    y_hat : (...,) array [m], signed distance from the mid-surface along ``normal``
    b : (...,) array [m], local aperture
    normal : (..., 3) array [-], unit normal of the mid-surface
    """
    u = np.asarray(u_mean, dtype=np.float64)
    y = np.asarray(y_hat, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    g = np.where(np.abs(y) <= 0.5 * b, -12.0 * y / b**2, 0.0)
    return g[..., None] * np.cross(np.asarray(normal, dtype=np.float64), u)


def cubic_law_flow_rate(b, width, length, dp, mu):
    """Flow rate through a parallel-plate slot ``Q = b³ W Δp / (12 μ L)`` [m³/s] (Witherspoon et al. 1980)."""
    return b**3 * width * dp / (12.0 * mu * length)


def development_length(u_mean, b, rho, mu):
    """Decay length of an in-plane velocity disturbance in gap-averaged flow ``ℓ = (6/5) ρ ū b² / (12 μ)`` [m].

    Linearise ``ρ (6/5) ū·∇ū = -∇p - 12 μ ū / b²`` about a uniform stream ``U``
    along x: a disturbance with zero net flux across the stream (no pressure
    perturbation: its vorticity obeys ``(6/5) ρ U ∂ω/∂x = -(12 μ / b²) ω``)
    decays as ``exp(-x / ℓ)``, ``ℓ = (6/5) ρ U b² / (12 μ) = Re_b b / 10`` with
    ``Re_b = ρ U b / μ``. This is the frictional (shallow-flow) length of the
    depth-averaged equations (Gondret & Rabaud 1997; for shallow water,
    Chu & Babarutsi 1988, J. Hydraul. Eng. 114, 1257, friction length h / c_f).
    """
    return PROFILE_FACTOR * rho * u_mean * b**2 / (12.0 * mu)


# --------------------------------------------------------------------------- the Brinkman closure

_LAM_SERIES = 0.05
"""Below this ``λ``, ``1 - T`` and ``φ`` are taken from their series (``1 - tanh(λ)/λ`` loses digits there)."""
_LAM_PROFILE_SERIES = 1e-3
"""Below this ``λ`` the profile and its slope are taken from their series to λ⁴ (error below 1e-17)."""


def brinkman_lambda(beta, alpha, mu, b):
    """``λ = (b/2) √(β / (α μ))`` [-]: the half-aperture over the Brinkman screening length ``√(α μ / β)``.

    Parameters
    ----------
    beta : float or array [kg/(m³ s)], >= 0
        Drag coefficient of the grains per unit gap volume, ``Σ K / V``.
    alpha : float or array [-], in (0, 1]
        Fluid volume fraction.
    mu : float [Pa s]
    b : float or array [m]
        Local aperture.
    """
    beta = np.asarray(beta, dtype=np.float64)
    return 0.5 * np.asarray(b, dtype=np.float64) * np.sqrt(beta / (np.asarray(alpha, dtype=np.float64) * mu))


def _one_minus_t(lam):
    """``1 - tanh(λ)/λ``, (its series below ``_LAM_SERIES``: λ²/3 - 2λ⁴/15 + 17λ⁶/315 - 62λ⁸/2835
    + 1382λ¹⁰/155925 - 21844λ¹²/6081075, error below 1e-16 relative there)."""
    lam = np.asarray(lam, dtype=np.float64)
    x = lam * lam
    series = x * (1.0 / 3.0 + x * (-2.0 / 15.0 + x * (17.0 / 315.0 + x * (-62.0 / 2835.0 + x * (
        1382.0 / 155925.0 - x * 21844.0 / 6081075.0)))))
    with np.errstate(invalid="ignore", divide="ignore"):
        direct = 1.0 - np.tanh(lam) / lam
    return np.where(lam < _LAM_SERIES, series, direct)


def brinkman_friction_factor(lam):
    """Wall friction of the Brinkman slot over that of the clean gap at the same mean velocity, ``φ(λ)`` [-].

    ``φ(λ) = λ² T / (3 (1 - T))``, ``T = tanh(λ)/λ``: the friction per unit gap volume is
    ``(12 α μ / b²) φ(λ) w̄`` (module docstring). ``φ(0) = 1`` (the cubic law), ``φ = 1 + λ²/15 - λ⁴/525
    + 2λ⁶/23625 - 37λ⁸/9095625 + ...`` (used below λ = 0.05, error below 1e-15), ``φ -> λ²/(3 (λ - 1))``
    for large λ (tanh λ = 1 to rounding from λ = 19). Brinkman (1947); Nield & Bejan (2017), 4.5.

    Parameters
    ----------
    lam : float or array [-], >= 0
    """
    lam = np.asarray(lam, dtype=np.float64)
    x = lam * lam
    series = 1.0 + x * (1.0 / 15.0 + x * (-1.0 / 525.0 + x * (2.0 / 23625.0 - x * 37.0 / 9095625.0)))
    with np.errstate(invalid="ignore", divide="ignore"):
        direct = x * (np.tanh(lam) / lam) / (3.0 * _one_minus_t(lam))
    return np.where(lam < _LAM_SERIES, series, direct)


def _shape(s, lam):
    """``w / w̄`` at ``s = 2ŷ/b`` (|s| <= 1): ``(1 - cosh(λs)/cosh λ) / (1 - T)``.

    ``1 - cosh(λs)/cosh λ = expm1(-λ(1-|s|)) expm1(-λ(1+|s|)) / (1 + e^{-2λ})``: no overflow at large λ, no
    cancellation at small λ. Below ``_LAM_PROFILE_SERIES`` the series ``1.5 (1 - s²) + λ² (-1/40 + 3s²/20
    - s⁴/8) + λ⁴ (11/8400 - 27s²/2800 + s⁴/80 - s⁶/240)``."""
    a = np.abs(s)
    x = lam * lam
    s2 = s * s
    series = (1.5 * (1.0 - s2) + x * (-1.0 / 40.0 + s2 * (3.0 / 20.0 - s2 / 8.0))
              + x * x * (11.0 / 8400.0 + s2 * (-27.0 / 2800.0 + s2 * (1.0 / 80.0 - s2 / 240.0))))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        num = np.expm1(-lam * (1.0 - a)) * np.expm1(-lam * (1.0 + a)) / (1.0 + np.exp(-2.0 * lam))
        direct = num / _one_minus_t(lam)
    return np.where(lam < _LAM_PROFILE_SERIES, series, direct)


def _shape_slope(s, lam):
    """``d(w / w̄)/ds`` at ``s = 2ŷ/b`` (|s| <= 1): ``-λ sinh(λs) / (cosh λ (1 - T))``, with
    ``sinh(λs)/cosh λ = -sign(s) e^{-λ(1-|s|)} expm1(-2λ|s|) / (1 + e^{-2λ})``; below
    ``_LAM_PROFILE_SERIES`` the series ``-3s + λ² (3s/10 - s³/2) + λ⁴ (-27s/1400 + s³/20 - s⁵/40)``."""
    a = np.abs(s)
    x = lam * lam
    s2 = s * s
    series = s * (-3.0 + x * (3.0 / 10.0 - s2 / 2.0) + x * x * (-27.0 / 1400.0 + s2 * (1.0 / 20.0 - s2 / 40.0)))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        ratio = -np.sign(s) * np.exp(-lam * (1.0 - a)) * np.expm1(-2.0 * lam * a) / (1.0 + np.exp(-2.0 * lam))
        direct = -lam * ratio / _one_minus_t(lam)
    return np.where(lam < _LAM_PROFILE_SERIES, series, direct)


def brinkman_velocity(u_mean, y_hat, b, lam):
    """Local velocity of the Brinkman slot at ``y_hat`` from the mid-surface [m/s] (module docstring):

        w(ŷ) = ū (1 - cosh(2λŷ/b) / cosh λ) / (1 - tanh(λ)/λ)

    Its gap mean is ``ū``; zero at the walls and outside the gap (as :func:`parabolic_velocity`); where
    ``λ = 0`` exactly :func:`parabolic_velocity` itself (the same bits). Brinkman (1947); Nield & Bejan
    (2017), 4.5.

    Parameters
    ----------
    u_mean : float or (..., 3) array [m/s]
        Gap-averaged velocity.
    y_hat : float or (...,) array [m]
        Signed distance from the mid-surface.
    b : float or (...,) array [m]
        Local aperture.
    lam : float or (...,) array [-], >= 0
        :func:`brinkman_lambda` of the place.
    """
    u = np.asarray(u_mean, dtype=np.float64)
    s = 2.0 * np.asarray(y_hat, dtype=np.float64) / np.asarray(b, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    par = 1.5 * np.clip(1.0 - s ** 2, 0.0, None)
    inside = np.abs(s) <= 1.0
    sc = np.where(inside, s, 0.0)
    shape = np.where(lam == 0.0, par, np.where(inside, _shape(sc, lam), 0.0))
    if u.ndim == np.ndim(shape) + 1:
        shape = shape[..., None]
    return u * shape


def _slope_coefficient(y_hat, b, lam):
    """``g`` with ``dw/dŷ = g ū`` [1/m]: ``(2/b) d(w/w̄)/ds``; ``-12 ŷ / b²`` where λ = 0; 0 outside the gap."""
    y = np.asarray(y_hat, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    s = 2.0 * y / b
    inside = np.abs(y) <= 0.5 * b
    sc = np.where(np.abs(s) <= 1.0, s, 0.0)
    g = np.where(lam == 0.0, -12.0 * y / b**2, 2.0 / b * _shape_slope(sc, lam))
    return np.where(inside, g, 0.0)


def brinkman_shear(u_mean, y_hat, b, lam):
    """``dw/dŷ`` of :func:`brinkman_velocity` [1/s], shaped like ``u_mean``:

        dw/dŷ = -(2λ/b) ū sinh(2λŷ/b) / (cosh λ (1 - tanh(λ)/λ))     (-> -12 ū ŷ / b² as λ -> 0)

    Zero outside the gap. At the wall ``|dw/dŷ| = (6 |ū| / b) φ(λ)``: the wall shear stress is
    ``μ |dw/dŷ| = 6 μ φ(λ) |ū| / b`` (:func:`brinkman_friction_factor`). Arguments as :func:`brinkman_velocity`.
    """
    u = np.asarray(u_mean, dtype=np.float64)
    g = _slope_coefficient(y_hat, b, lam)
    if u.ndim == np.ndim(g) + 1:
        g = g[..., None]
    return g * u


def brinkman_vorticity(u_mean, y_hat, b, lam, normal):
    """Vorticity of the Brinkman profile at ``y_hat`` [1/s], (..., 3): ``curl u = g(ŷ) (n × ū)`` with
    ``dw/dŷ = g ū`` (:func:`brinkman_shear`), as :func:`parabolic_vorticity` (the same bits where λ = 0).

    Parameters
    ----------
    u_mean : (..., 3) array [m/s]; y_hat : (...,) [m]; b : (...,) [m]; lam : (...,) [-], >= 0
    normal : (..., 3) array [-], unit normal of the mid-surface
    """
    u = np.asarray(u_mean, dtype=np.float64)
    g = _slope_coefficient(y_hat, b, lam)
    return g[..., None] * np.cross(np.asarray(normal, dtype=np.float64), u)
