"""Frozen, validated configuration of the DEM: materials and run controls.

No hidden physical defaults: particle density and elastic constants are
always given by the caller (the reference study never states a density).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Material", "ROLLING_MODELS", "rayleigh_time", "hertz_time", "stability_limit", "recommended_dt"]

ROLLING_MODELS = ("off", "cdt", "epsd2")


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return value


@dataclass(frozen=True)
class Material:
    """One granular material (grains and walls of the same material).

    Parameters
    ----------
    density : float [kg/m³]
    young : float [Pa]
        Young's modulus (often reduced from the rock's, as is standard practice).
    poisson : float [-], in (-1, 0.5)
    restitution : float [-], in (0, 1]
    friction : float [-], >= 0 (Coulomb, sliding)
    rolling_friction : float [-], >= 0
    rolling_model : {"off", "cdt", "epsd2"}
        Constant directional torque, or the elastic–plastic spring–dashpot of
        LIGGGHTS (``rolling_model_epsd2.h``).
    cohesion_energy_density : float [J/m³], >= 0
        Simplified-JKR cohesion (LIGGGHTS ``cohesion sjkr``); 0 = none.
    """

    density: float
    young: float
    poisson: float
    restitution: float
    friction: float = 0.5
    rolling_friction: float = 0.0
    rolling_model: str = "off"
    cohesion_energy_density: float = 0.0

    def __post_init__(self):
        if not (_finite("density", self.density) > 0):
            raise ValueError(f"density = {self.density!r} must be > 0 [kg/m³]")
        if not (_finite("young", self.young) > 0):
            raise ValueError(f"young = {self.young!r} must be > 0 [Pa]")
        if not (-1 < _finite("poisson", self.poisson) < 0.5):
            raise ValueError(f"poisson = {self.poisson!r} must lie in (-1, 0.5)")
        if not (0 < _finite("restitution", self.restitution) <= 1):
            raise ValueError(f"restitution = {self.restitution!r} must lie in (0, 1]")
        if not (_finite("friction", self.friction) >= 0):
            raise ValueError(f"friction = {self.friction!r} must be >= 0")
        if not (_finite("rolling_friction", self.rolling_friction) >= 0):
            raise ValueError(f"rolling_friction = {self.rolling_friction!r} must be >= 0")
        if not (_finite("cohesion_energy_density", self.cohesion_energy_density) >= 0):
            raise ValueError(f"cohesion_energy_density = {self.cohesion_energy_density!r} must be >= 0 [J/m³]")
        if self.rolling_model not in ROLLING_MODELS:
            raise ValueError(f"rolling_model = {self.rolling_model!r} must be one of {ROLLING_MODELS}")

    @property
    def y_star(self) -> float:
        """Effective modulus of two like bodies, ``E / (2 (1 - nu²))`` [Pa]."""
        return self.young / (2.0 * (1.0 - self.poisson**2))

    @property
    def g_star(self) -> float:
        """Effective shear modulus, ``E / (4 (2 - nu)(1 + nu))`` [Pa] (LIGGGHTS convention)."""
        return self.young / (4.0 * (2.0 - self.poisson) * (1.0 + self.poisson))

    @property
    def beta(self) -> float:
        """Damping factor ``ln e / sqrt(ln² e + pi²)`` (0 for e = 1)."""
        le = np.log(self.restitution)
        return float(le / np.sqrt(le * le + np.pi**2))

    @property
    def rolling_code(self) -> int:
        return ROLLING_MODELS.index(self.rolling_model)


def rayleigh_time(radius: float, material: Material) -> float:
    """Rayleigh time ``pi r sqrt(rho / G) / (0.1631 nu + 0.8766)`` [s] (G = E / (2 (1 + nu)))."""
    g = material.young / (2.0 * (1.0 + material.poisson))
    return float(np.pi * radius * np.sqrt(material.density / g) / (0.1631 * material.poisson + 0.8766))


def hertz_time(radius: float, material: Material, v_impact: float) -> float:
    """Duration of a Hertz impact of two equal grains at approach speed ``v_impact`` [s].

    ``2.868 (m*² / (R* Y*² v))^(1/5)`` with ``R* = r/2``, ``m* = m/2`` (Johnson 1985, §11.4).
    """
    from .dem.contact import hertz_contact_time  # the law lives with the contact laws

    m = material.density * 4.0 / 3.0 * np.pi * radius**3
    return float(hertz_contact_time(radius / 2, m / 2, material.y_star, v_impact))


def stability_limit(radius: float, material: Material, max_overlap_fraction: float = 0.05) -> float:
    """Largest stable explicit step for two equal grains, ``2 / omega`` [s].

    ``omega = sqrt(k / m*)`` with the stiffer of the normal and tangential
    springs (``k_n = 4/3 Y* sqrt(R* delta)``, ``k_t = 8 G* sqrt(R* delta)``) at the
    deepest overlap a run accepts, ``delta = max_overlap_fraction * 2 r``; velocity
    Verlet is unstable above ``omega dt = 2``.
    """
    m = material.density * 4.0 / 3.0 * np.pi * radius**3
    sq = np.sqrt(radius / 2 * max_overlap_fraction * 2 * radius)
    k = max(4.0 / 3.0 * material.y_star * sq, 8.0 * material.g_star * sq)
    return float(2.0 / np.sqrt(k / (m / 2)))


def recommended_dt(radius: float, material: Material, v_max: float = 1.0) -> float:
    """``min(0.2 t_Rayleigh, 0.05 t_Hertz(v_max))`` [s]: the usual DEM practice (LIGGGHTS warns above 0.2 t_R)."""
    return float(min(0.2 * rayleigh_time(radius, material), 0.05 * hertz_time(radius, material, v_max)))
