"""Placing new grains: fill a box at random, or stream grains in through a face.

Both place grains by random sequential addition (RSA): a random position is
kept if the grain's bounding sphere overlaps no grain already there, else
drawn again. RSA of equal spheres jams at a packing fraction of about 0.384
(Torquato, Uche & Stillinger 2006); :func:`random_fill` refuses targets above
``RSA_LIMIT`` with an error that says what to do instead (fill looser and let
gravity or a servo wall compact the bed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RSA_LIMIT", "random_fill", "FaceInserter", "Placement"]

RSA_LIMIT = 0.36
"""Highest packing fraction :func:`random_fill` attempts (RSA jams near 0.38 and slows down long before)."""


class _Hash:
    """Spheres in a uniform grid of cells for overlap queries (cell >= the largest diameter)."""

    def __init__(self, cell: float):
        self.cell = float(cell)
        self.cells: dict = {}
        self.pos: list = []
        self.rad: list = []

    def _key(self, p):
        return tuple(np.floor(p / self.cell).astype(np.int64))

    def add(self, p, r) -> None:
        self.cells.setdefault(self._key(p), []).append(len(self.pos))
        self.pos.append(np.asarray(p, float))
        self.rad.append(float(r))

    def free(self, p, r) -> bool:
        kx, ky, kz = self._key(p)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for k in self.cells.get((kx + dx, ky + dy, kz + dz), ()):
                        d = self.pos[k] - p
                        if d @ d < (r + self.rad[k]) ** 2:
                            return False
        return True


def random_fill(lo, hi, radii, *, rng: np.random.Generator, max_attempts: int = 5000) -> np.ndarray:
    """Centres of non-overlapping spheres (or bounding spheres of clumps) inside the box ``[lo, hi]``.

    Parameters
    ----------
    lo, hi : (3,) [m]
    radii : (n,) [m], bounding radii, placed largest first
    rng : numpy Generator
    max_attempts : int, draws per grain before giving up

    Returns (n, 3) [m] in the order of ``radii``. Raises ``ValueError`` when the solid
    fraction ``sum(4/3 pi r³) / box volume`` exceeds ``RSA_LIMIT`` or a grain finds no room.
    """
    lo = np.asarray(lo, float).reshape(3)
    hi = np.asarray(hi, float).reshape(3)
    r = np.asarray(radii, float).reshape(-1)
    if np.any(~(r > 0)):
        raise ValueError(f"radius {r[~(r > 0)][0]!r} must be > 0 [m]")
    if np.any(hi - lo <= 2 * r.max()):
        raise ValueError(f"box {lo.tolist()}..{hi.tolist()} m is narrower than a grain ({2 * r.max():.4g} m)")
    fraction = float(np.sum(4 / 3 * np.pi * r**3) / np.prod(hi - lo))
    if fraction > RSA_LIMIT:
        raise ValueError(f"packing fraction {fraction:.3f} is above {RSA_LIMIT} where random sequential addition "
                         "jams (~0.38): fill a taller box and let the grains settle, or compress them with a "
                         "servo wall")
    grid = _Hash(2 * r.max())
    out = np.empty((r.size, 3))
    for k in np.argsort(-r, kind="stable"):
        for _ in range(max_attempts):
            p = rng.uniform(lo + r[k], hi - r[k])
            if grid.free(p, r[k]):
                grid.add(p, r[k])
                out[k] = p
                break
        else:
            raise ValueError(f"no room for grain {k} of {r.size} after {max_attempts} draws (fraction {fraction:.3f}): "
                             "use a larger box or fewer grains")
    return out


@dataclass(frozen=True)
class Placement:
    """Grains placed by a :class:`FaceInserter`: ``index`` into the request, centres [m]."""

    index: np.ndarray
    position: np.ndarray


@dataclass(frozen=True)
class FaceInserter:
    """Streams grains in through a rectangular face.

    ``origin`` (3,) [m] a corner, ``edge_u``, ``edge_v`` (3,) [m] its two edges,
    ``normal`` (3,) pointing into the domain, ``depth`` [m] the slab in front of the
    face where new grains are put (at least one grain diameter). A grain is placed
    at a random point of the slab, inset by its radius, where it overlaps neither
    a grain already in the slab nor one placed in the same call; grains that find
    no room are left for the next call (the caller keeps them pending, so the
    ledger stays exact).
    """

    origin: np.ndarray
    edge_u: np.ndarray
    edge_v: np.ndarray
    normal: np.ndarray
    depth: float

    def __post_init__(self):
        for name in ("origin", "edge_u", "edge_v", "normal"):
            a = np.asarray(getattr(self, name), float).reshape(3)
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} = {a.tolist()} must be finite")
            object.__setattr__(self, name, a)
        n = self.normal / np.linalg.norm(self.normal)
        if abs(n @ self.edge_u) > 1e-9 * np.linalg.norm(self.edge_u) or \
                abs(n @ self.edge_v) > 1e-9 * np.linalg.norm(self.edge_v):
            raise ValueError("the face normal must be perpendicular to both edges")
        if not self.depth > 0:
            raise ValueError(f"depth = {self.depth!r} must be > 0 [m]")
        object.__setattr__(self, "normal", n)

    @property
    def area(self) -> float:
        return float(np.linalg.norm(np.cross(self.edge_u, self.edge_v)))

    def place(self, radii, existing_position, existing_radius, *, rng: np.random.Generator,
              attempts: int = 50) -> Placement:
        """Place as many of the grains (bounding ``radii`` [m]) as fit, in request order."""
        r = np.asarray(radii, float).reshape(-1)
        if r.size == 0:
            return Placement(np.zeros(0, np.int64), np.zeros((0, 3)))
        lu, lv = np.linalg.norm(self.edge_u), np.linalg.norm(self.edge_v)
        eu, ev = self.edge_u / lu, self.edge_v / lv
        if np.any(2 * r > min(lu, lv, self.depth)):
            raise ValueError(f"a grain of {2 * r.max():.4g} m does not fit the inlet face ({lu:.4g} x {lv:.4g} m, "
                             f"depth {self.depth:.4g} m)")
        p_ex = np.asarray(existing_position, float).reshape(-1, 3)
        r_ex = np.asarray(existing_radius, float).reshape(-1)
        grid = _Hash(2 * max(r.max(), r_ex.max() if r_ex.size else 0.0))
        # only grains near the slab matter
        rel = p_ex - self.origin
        h = rel @ self.normal
        near = (h > -2 * grid.cell) & (h < self.depth + 2 * grid.cell)
        for p, q in zip(p_ex[near], r_ex[near]):
            grid.add(p, q)
        idx, pos = [], []
        for k in range(r.size):
            for _ in range(attempts):
                a, b, c = rng.uniform([r[k], r[k], r[k]], [lu - r[k], lv - r[k], self.depth - r[k]])
                p = self.origin + a * eu + b * ev + c * self.normal
                if grid.free(p, r[k]):
                    grid.add(p, r[k])
                    idx.append(k)
                    pos.append(p)
                    break
            else:
                break  # the slab is full: the rest waits (keeps the request order)
        return Placement(np.asarray(idx, np.int64), np.asarray(pos, float).reshape(-1, 3))
