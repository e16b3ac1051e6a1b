"""Pouring grains into a closed wall mesh (the rough-slot validation of the DEM).

Grains are placed at random (RSA) in a box inside the container, fall under
gravity onto the container's floor and settle. Reported: escapes (grains whose
centre is outside the closed mesh), the bulk packing fraction in a box away
from the walls and the bed surface, the bed height and the kinetic energy left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Material, rayleigh_time
from ..dem import DEM, TriangleWalls
from ..dem.insertion import random_fill

__all__ = ["PourResult", "pour", "bulk_packing_fraction"]


@dataclass(frozen=True)
class PourResult:
    n: int
    steps: int
    escapes: int
    packing_fraction: float
    bed_height: float
    kinetic_energy: float
    particle_steps_per_s: float
    dem: DEM


def bulk_packing_fraction(position, radius, lo, hi) -> float:
    """Solid fraction in the box ``[lo, hi]``: the volume of the sphere parts inside it over its volume.

    Each sphere's share is integrated on a 5³ sub-grid of its bounding cube (error < 1 % on a
    bed of hundreds of grains; the spheres cut by the box faces count by their inside part).
    """
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    g = (np.arange(5) + 0.5) / 5 * 2 - 1
    sub = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    sub = sub[np.sum(sub**2, axis=1) <= 1.0]  # points of the unit ball
    vol = 0.0
    near = np.all((position + radius[:, None] > lo) & (position - radius[:, None] < hi), axis=1)
    for p, r in zip(position[near], radius[near]):
        pts = p + r * sub
        inside = np.all((pts >= lo) & (pts <= hi), axis=1)
        vol += 4 / 3 * np.pi * r**3 * inside.mean()
    return float(vol / np.prod(hi - lo))


def pour(mesh: TriangleWalls, fill_lo, fill_hi, n: int, radius: float, material: Material, *, steps: int,
         dt_fraction: float = 0.15, rng: np.random.Generator, bulk_margin: float | None = None,
         progress=None) -> PourResult:
    """Fill ``[fill_lo, fill_hi]`` (inside the closed ``mesh``) with ``n`` spheres and let them settle."""
    pos = random_fill(fill_lo, fill_hi, np.full(n, radius), rng=rng)
    dt = dt_fraction * rayleigh_time(radius, material)
    dem = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(n, radius), material, None, dt, mesh=mesh,
              domain=mesh, skin=0.5 * radius)
    stats = dem.run(steps, progress=progress)
    bed = float(np.percentile(dem.pos[:, 2] + dem.radius, 99))  # the bed surface (top 1 % of grains)
    margin = 4 * radius if bulk_margin is None else bulk_margin
    lo = np.asarray(fill_lo, float) + margin
    hi = np.array([fill_hi[0] - margin, fill_hi[1] - margin, bed - margin])
    lo[2] = mesh.vertices[:, 2].min() + margin
    phi = bulk_packing_fraction(dem.pos, dem.radius, lo, hi) if np.all(hi > lo) else float("nan")
    return PourResult(n, steps, dem.escaped(), phi, bed, sum(dem.kinetic_energy()),
                      stats.particle_steps_per_s, dem)
