"""Planar walls (fixed, moving, or a servo holding a normal load) and periodic boxes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlaneWalls", "box_walls", "ServoWall", "PeriodicBox"]


@dataclass(frozen=True)
class PlaneWalls:
    """Planar walls: a point on each, the unit normal pointing into the domain, a velocity.

    ``points``, ``normals``, ``velocities`` : (n_walls, 3) float64 [m], [-], [m/s]
    (velocities default to zero; a moving wall translates at its velocity).
    """

    points: np.ndarray
    normals: np.ndarray
    velocities: np.ndarray | None = None

    def __post_init__(self):
        p = np.ascontiguousarray(self.points, dtype=np.float64).reshape(-1, 3)
        n = np.ascontiguousarray(self.normals, dtype=np.float64).reshape(-1, 3)
        if p.shape != n.shape:
            raise ValueError(f"wall points {p.shape} and normals {n.shape} must have the same shape")
        v = np.zeros_like(p) if self.velocities is None else np.ascontiguousarray(self.velocities, np.float64)
        v = v.reshape(-1, 3)
        if v.shape != p.shape:
            raise ValueError(f"wall velocities {v.shape} must have the shape of the points {p.shape}")
        norm = np.linalg.norm(n, axis=1)
        if np.any(norm == 0):
            raise ValueError(f"wall normal {int(np.argmin(norm))} is zero")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n)) and np.all(np.isfinite(v))):
            raise ValueError("wall points, normals and velocities must be finite")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n / norm[:, None])
        object.__setattr__(self, "velocities", v)

    @classmethod
    def none(cls) -> "PlaneWalls":
        return cls(np.zeros((0, 3)), np.zeros((0, 3)))

    def __len__(self) -> int:
        return int(self.points.shape[0])


def box_walls(lo, hi, *, skip=()) -> PlaneWalls:
    """The faces of the box ``[lo, hi]`` as walls facing inwards (order: -x, +x, -y, +y, -z, +z).

    ``skip``: axes (0, 1, 2) to leave open, e.g. the periodic ones.
    """
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    if np.any(hi <= lo):
        raise ValueError(f"box hi {hi} must exceed lo {lo} on every axis")
    pts, nrm = [], []
    for a in range(3):
        if a in skip:
            continue
        e = np.zeros(3)
        e[a] = 1.0
        pts += [lo.copy(), hi.copy()]
        nrm += [e, -e]
    return PlaneWalls(np.array(pts).reshape(-1, 3), np.array(nrm).reshape(-1, 3))


@dataclass(frozen=True)
class ServoWall:
    """A planar wall that moves along its normal to hold a normal load from the grains.

    Each step the wall's normal velocity is
    ``max_speed * clip(gain * (target_force - load) / target_force, -1, 1)``, with
    ``load`` the total normal force the wall exerts on the grains: a wall pushed harder
    than the target backs off, one pushed less advances (LIGGGHTS ``fix wall/gran``
    with ``servo``, a proportional controller with a speed cap).

    wall : int, index in the DEM's planar walls
    target_force : float [N] (> 0; a stress times the wall area)
    max_speed : float [m/s] (> 0)
    gain : float [-] (> 0)
    """

    wall: int
    target_force: float
    max_speed: float
    gain: float = 1.0

    def __post_init__(self):
        if not self.target_force > 0:
            raise ValueError(f"target_force = {self.target_force!r} must be > 0 [N]")
        if not self.max_speed > 0:
            raise ValueError(f"max_speed = {self.max_speed!r} must be > 0 [m/s]")
        if not self.gain > 0:
            raise ValueError(f"gain = {self.gain!r} must be > 0")

    def speed(self, load: float) -> float:
        """Normal velocity of the wall [m/s] (along its normal, into the domain) for a load [N]."""
        err = self.gain * (self.target_force - load) / self.target_force
        return float(self.max_speed * min(1.0, max(-1.0, err)))


@dataclass(frozen=True)
class PeriodicBox:
    """Periodic axes of the box ``[lo, hi]`` (``axes``: booleans for x, y, z).

    Grains leaving through a periodic face come back through the opposite one;
    contacts use the minimum image. Each periodic side must hold at least three
    neighbour-list cells (about 3 grain diameters).
    """

    lo: tuple
    hi: tuple
    axes: tuple = (True, True, True)

    def __post_init__(self):
        lo = np.asarray(self.lo, float).reshape(3)
        hi = np.asarray(self.hi, float).reshape(3)
        if np.any(hi <= lo):
            raise ValueError(f"periodic box hi {hi} must exceed lo {lo} on every axis")
        axes = tuple(bool(a) for a in np.asarray(self.axes).reshape(3))
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "axes", axes)

    @property
    def period(self) -> np.ndarray:
        """(3,) [m]: the box length on periodic axes, 0 on the others."""
        return np.where(self.axes, self.hi - self.lo, 0.0)
