"""Grains into and out of a DEM between runs, and the ledger that counts them.

``DEM.insert_spheres``, ``DEM.insert_clumps``, ``DEM.remove`` and ``DEM.remove_in_box`` call these
functions. Each changes the rows of the state (:mod:`~transport.dem.layout`), then rebuilds the
neighbour list, carrying the contact history of the grains that stay through the list from before
the change, and recomputes the forces, so that the next :meth:`DEM.run` starts from a consistent
state. Where to put new grains is :mod:`~transport.dem.insertion`'s business.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _clump_kernels as CK
from . import _list_kernels as L
from .clumps import Clumps, clump_rows
from .layout import BODY_ARRAYS, OPTIONAL_ARRAYS, SPHERE_ARRAYS

__all__ = ["Ledger", "sphere_rows", "append_rows", "insert_spheres", "insert_clumps", "remove", "remove_in_box"]


@dataclass
class Ledger:
    """Grains (a clump counts once) inserted and removed; ``inserted == present + removed`` always.

    ``removed`` maps a name (an outlet) to the grains removed under it.
    """

    inserted: int = 0
    removed: dict = field(default_factory=dict)

    @property
    def n_removed(self) -> int:
        return int(sum(self.removed.values()))


def sphere_rows(material, position, velocity, omega, radius) -> dict:
    """Validated rows of new free spheres (arrays of :data:`~transport.dem.layout.SPHERE_ARRAYS`)."""
    pos = np.array(position, dtype=np.float64).reshape(-1, 3)
    n = pos.shape[0]
    vel = np.array(velocity, dtype=np.float64).reshape(n, 3)
    om = np.array(omega, dtype=np.float64).reshape(n, 3)
    rad = np.array(radius, dtype=np.float64).reshape(n)
    if np.any(~(rad > 0)):
        raise ValueError(f"radius {rad[~(rad > 0)][0]!r} must be > 0 [m]")
    for name, a in (("position", pos), ("velocity", vel), ("omega", om)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} contains NaN or infinite values")
    mass = material.density * 4.0 / 3.0 * np.pi * rad**3
    return dict(pos=pos, vel=vel, omega=om, radius=rad, mass=mass, inertia=0.4 * mass * rad**2,
                body=np.full(n, -1, np.int64))


def _joined(old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``old`` with the rows ``new`` appended (``new`` itself, no copy, when ``old`` has no rows)."""
    return np.ascontiguousarray(new) if len(old) == 0 else np.concatenate([old, new])


def append_rows(dem, spheres: dict | None, bodies) -> None:
    """Add sphere rows (:func:`sphere_rows`) and clump rows (``clumps.clump_rows``) to the state of
    ``dem``, counted as inserted (the caller rebuilds the list next)."""
    s = dem.mkey.shape[1]
    rows = []
    if spheres is not None and len(spheres["radius"]):
        rows.append(spheres)
    nb0 = len(dem.bmass)
    if bodies is not None:
        b, members = bodies
        members = dict(members)
        members["body"] = members["body"] + nb0
        rows.append(members)
        start_new = dem.bstart[-1] + np.cumsum(np.concatenate([[0], b["counts"]]))[1:]
        first = dem.n + (len(spheres["radius"]) if spheres is not None else 0)
        dem.bstart = np.concatenate([dem.bstart, start_new])
        dem.bmember = np.concatenate([dem.bmember, first + np.arange(len(members["radius"]))])
        dem.boffset = np.concatenate([dem.boffset, b["boffset"]])
        for name in ("bpos", "bvel", "bq", "bL", "bmass", "bmoments", "bvolume"):
            setattr(dem, name, _joined(getattr(dem, name), b[name]))
        m = len(b["bmass"])
        dem.bid = np.concatenate([dem.bid, dem.next_bid + np.arange(m)])
        dem.next_bid += m
        dem.bfext = np.concatenate([dem.bfext, np.zeros((m, 6))])
        dem.btag = np.concatenate([dem.btag, np.full(m, -1, np.int64)])
        dem.ledger.inserted += m
    for r in rows:
        k = len(r["radius"])
        if r is spheres:
            dem.ledger.inserted += k
        add = dict(r)
        add["pid"] = dem.next_pid + np.arange(k)
        dem.next_pid += k
        add["force"], add["torque"] = np.zeros((k, 3)), np.zeros((k, 3))
        add["mkey"] = np.full((k, s), -1, np.int64)
        add["mhist"] = np.zeros((k, s, 6))
        add["mnorm"] = np.zeros((k, s, 3))
        for name in SPHERE_ARRAYS:
            setattr(dem, name, _joined(getattr(dem, name), add[name]))
        for name in OPTIONAL_ARRAYS:  # only where the DEM has them already
            if getattr(dem, name) is not None:
                setattr(dem, name, _joined(getattr(dem, name), np.zeros((k, 3))))
        # no wall within reach until the rebuild that follows lists them
        dem.wnear = np.concatenate([dem.wnear, np.zeros(k, np.int64)])
        dem.wstart = np.concatenate([dem.wstart, np.full(k, dem.wstart[-1], np.int64)])
        dem.n += k
    if bodies is not None:  # spheres of new clumps follow their clump from the start
        CK.clump_step(dem.pos, dem.vel, dem.omega, dem.force, dem.torque, dem.bstart, dem.bmember, dem.boffset,
                      dem.bpos, dem.bvel, dem.bq, dem.bL, dem.bmass, dem.bmoments, dem.bfext, dem.gravity,
                      dem.period, dem.dt, 0.0, False, dem.pos, dem.skin, dem.pos, dem.skin)


def insert_spheres(dem, position, velocity, omega, radius) -> None:
    """Add free spheres to ``dem``; they count as inserted in its ledger."""
    _grow(dem, sphere_rows(dem.material, position, velocity, omega, radius), None)


def insert_clumps(dem, clumps: Clumps, *, tag=None) -> None:
    """Add rigid clumps to ``dem``; ``tag`` (m,) int labels them in ``btag`` (kept through
    removals and checkpoints; e.g. which template each came from)."""
    if not len(clumps):
        return
    _grow(dem, None, clump_rows(clumps, dem.material.density))
    if tag is not None:
        dem.btag[-len(clumps):] = np.asarray(tag, np.int64).reshape(len(clumps))


def _grow(dem, spheres, bodies) -> None:
    r = np.concatenate(([] if spheres is None else [spheres["radius"]])
                       + ([] if bodies is None else [bodies[1]["radius"]]))
    if r.size == 0:
        return
    dem._admit_radii(r)
    old = (dem.pid, dem.start, dem.nbr, dem.hist)
    append_rows(dem, spheres, bodies)
    with dem._threads():
        dem._rebuild(old)
        dem._forces()
    dem._mark_external()


def remove_in_box(dem, lo, hi, name: str = "outlet") -> int:
    """Remove the grains whose centre (a clump's centre of mass) lies in the box ``[lo, hi]`` [m];
    counted under ``name`` in the ledger. Returns how many grains were removed."""
    lo = np.asarray(lo, float).reshape(3)
    hi = np.asarray(hi, float).reshape(3)
    free_out = (dem.body < 0) & np.all((dem.pos >= lo) & (dem.pos <= hi), axis=1)
    body_out = np.all((dem.bpos >= lo) & (dem.bpos <= hi), axis=1) if len(dem.bmass) else np.zeros(0, bool)
    return remove(dem, free_out, body_out, name)


def remove(dem, spheres_mask, clumps_mask=None, name: str = "removed") -> int:
    """Remove free spheres (mask over storage rows; rows of clumps are ignored) and clumps (mask over
    clumps); counted under ``name`` in the ledger. Returns how many grains were removed."""
    spheres_mask = np.asarray(spheres_mask, bool) & (dem.body < 0)
    clumps_mask = np.zeros(len(dem.bmass), bool) if clumps_mask is None else np.asarray(clumps_mask, bool)
    count = int(spheres_mask.sum() + clumps_mask.sum())
    if count == 0:
        return 0
    old = (dem.pid, dem.start, dem.nbr, dem.hist)
    drop = spheres_mask.copy()
    if len(dem.bmass):
        drop |= (dem.body >= 0) & clumps_mask[np.maximum(dem.body, 0)]
    keep = ~drop
    new_index = np.cumsum(keep) - 1
    for a in SPHERE_ARRAYS + OPTIONAL_ARRAYS:
        if getattr(dem, a) is not None:
            setattr(dem, a, np.ascontiguousarray(getattr(dem, a)[keep]))
    dem.wnear, dem.wstart, dem.whist, dem.wtouch = L.wall_rows(
        np.flatnonzero(keep), dem.wnear, dem.wstart, dem.whist, dem.wtouch, dem.pos, dem.radius, dem.skin,
        dem.wall_p, dem.wall_n, False)
    dem.n = int(keep.sum())
    if len(dem.bmass):
        kb = ~clumps_mask
        counts = np.diff(dem.bstart)
        member_keep = np.repeat(kb, counts)
        body_new = np.cumsum(kb) - 1
        dem.bmember = np.ascontiguousarray(new_index[dem.bmember[member_keep]])
        dem.boffset = np.ascontiguousarray(dem.boffset[member_keep])
        dem.bstart = np.concatenate([[0], np.cumsum(counts[kb])]).astype(np.int64)
        for a in BODY_ARRAYS:
            if a not in ("bstart", "bmember", "boffset"):
                setattr(dem, a, np.ascontiguousarray(getattr(dem, a)[kb]))
        dem.body = np.where(dem.body >= 0, body_new[np.maximum(dem.body, 0)], -1).astype(np.int64)
    dem.ledger.removed[name] = dem.ledger.removed.get(name, 0) + count
    with dem._threads():
        dem._rebuild(old)
        dem._forces()
    dem._mark_external()
    return count
