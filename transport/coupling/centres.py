"""Nearest cell centre of many points: a uniform bin grid searched ring by ring (numba).

The coupled run asks, at every fluid step, which mid-surface cell is nearest each grain; a k-d tree
query took about 0.5 µs a grain (13 ms for 20 000 grains, more than the DEM sub-steps it serves).
Bins of the cell size hold the centres (CSR: ``start``, ``order``); a query searches the bins at
Chebyshev distance 0, 1, 2, ... from its own and stops once the best distance found is at most ``r h``
after ring ``r``: every centre in a farther ring is at least that far. Ties go to the lower index.

Across steps (``CentreGrid.nearest_tracked``, the 3-D model's diffusion kernel): a point keeps last step's
centre while it stays within a certified margin of where that centre was found (its distance to the boundary
of that centre's Voronoi cell, from the bisectors of the centres listed near it); any other point is searched from its last
centre (the centres near it, sorted by distance) and only past those by the rings. The same centres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange


class CentreGrid:
    """The bins of a fixed set of centres (k, 3) [m], bin size ``h`` [m] > 0."""

    def __init__(self, centres, h: float):
        c = np.ascontiguousarray(centres, dtype=np.float64)
        if c.ndim != 2 or c.shape[1] != 3 or len(c) == 0:
            raise ValueError(f"centres must be a non-empty (k, 3) array, got {c.shape}")
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"bin size h = {h!r} must be a finite number > 0 [m]")
        self.centres, self.h = c, float(h)
        self.lo = c.min(axis=0)
        self.dims = (np.floor((c.max(axis=0) - self.lo) / h).astype(np.int64) + 1)
        key = _bin_keys(c, self.lo, self.h, self.dims)
        self.order = np.argsort(key, kind="stable").astype(np.int64)
        self.start = np.searchsorted(key[self.order], np.arange(int(np.prod(self.dims)) + 1)).astype(np.int64)
        self.binned = np.ascontiguousarray(c[self.order])  # the centres in bin order, for scans bin by bin

    def nearest(self, points) -> np.ndarray:
        """Index (n,) int64 of the nearest centre of each point (n, 3)."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.empty(len(p), np.int64)
        _nearest(p, self.centres, self.lo, self.h, self.dims, self.start, self.order, out)
        return out

    def nearest_tracked(self, points, track: "NearestTrack | None" = None):
        """``(nearest, track)``: the nearest centre of each point (n, 3), as :meth:`nearest`, and a
        :class:`NearestTrack` for the next call. ``track`` (this grid's, from the last call, or None): a point
        within its slot's margin of the slot's reference point keeps the slot's centre (no search); any other
        is searched from the slot's centre as a hint and gets a new reference and margin. Only a shortcut:
        the centres are the nearest ones whatever the track held."""
        p = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        n = len(p)
        t = track
        if t is None or t.grid is not self:
            t = NearestTrack(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0), self)
        r2, ns, near, near_r, near_c = self._hints()
        out, ref, margin = np.empty(n, np.int64), np.empty((n, 3)), np.empty(n)
        _nearest_tracked(p, t.ref, t.cell, t.margin, self.centres, r2, ns, near, near_r, near_c, self._reach, self.lo,
                         self.h, self.dims, self.start, self.order, out, ref, margin)
        return out, NearestTrack(ref, out.copy(), margin, self)

    def _hints(self):
        """``(r2, near_start, near, near_r, near_c)``: each centre's ball ``R_m²`` (shrunk a hair) and the centres
        within ``2 R_m`` of it (CSR), sorted by their distance ``near_r`` from it (then by index), with their
        coordinates ``near_c`` in the same order (read in turn: a few cache lines a query)."""
        if getattr(self, "_hint_lists", None) is None:
            from scipy.spatial import cKDTree

            c = self.centres
            tree = cKDTree(c)
            kk = min(HINT_NEIGHBOURS + 1, len(c))
            dist = tree.query(c, k=kk)[0].reshape(len(c), kk)
            r = dist[:, -1]
            lists = tree.query_ball_point(c, 2.0 * r * (1.0 + 1e-9))
            start = np.zeros(len(c) + 1, np.int64)
            np.cumsum([len(v) for v in lists], out=start[1:])
            near = np.empty(start[-1], np.int64)
            near_r = np.empty(start[-1])
            for m, v in enumerate(lists):
                v = np.asarray(v, np.int64)
                d = np.sqrt(((c[v] - c[m]) ** 2).sum(axis=1))
                o = np.lexsort((v, d))
                near[start[m]:start[m + 1]], near_r[start[m]:start[m + 1]] = v[o], d[o]
            self._hint_lists = ((r * (1.0 - 1e-9)) ** 2, start, near, near_r, np.ascontiguousarray(c[near]))
            self._reach = 2.0 * r * (1.0 + 1e-9)  # every centre farther than this from x_m is off m's list
        return self._hint_lists


@dataclass(frozen=True)
class NearestTrack:
    """Where each slot's nearest centre was certified (``CentreGrid.nearest_tracked``): any point within
    ``margin[q]`` [m] of ``ref[q]`` (n, 3) [m] has the nearest centre ``cell[q]`` (n,) int64 (margin 0: none
    certified). Made by ``grid``, for it only."""

    ref: np.ndarray
    cell: np.ndarray
    margin: np.ndarray
    grid: "CentreGrid"

    def permuted(self, slot) -> "NearestTrack":
        """The track of grains that moved slots: new slot ``q`` takes old slot ``slot[q]`` (n,) int64, or nothing
        certified where ``slot[q] < 0`` (a new grain; no hint either)."""
        slot = np.asarray(slot, dtype=np.int64)
        keep = (slot >= 0) & (slot < len(self.cell))  # all False when there was no track
        ref, cell, margin = np.zeros((len(slot), 3)), np.full(len(slot), -1, np.int64), np.zeros(len(slot))
        ref[keep], cell[keep], margin[keep] = self.ref[slot[keep]], self.cell[slot[keep]], self.margin[slot[keep]]
        return NearestTrack(ref, cell, margin, self.grid)


HINT_NEIGHBOURS = 8
"""The hinted search's ball about a centre: out to its 8th nearest centre (a time choice only)."""


def _bin_keys(c, lo, h, dims):
    ijk = np.clip(np.floor((c - lo) / h).astype(np.int64), 0, dims - 1)
    return (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]


@njit(cache=True)
def _bin_of(x, lo, h, n):
    v = int(np.floor((x - lo) / h))
    return min(max(v, 0), n - 1)


@njit(cache=True)
def _ring_nearest(x, y, z, c, lo, h, dims, start, order):
    n0, n1, n2 = dims[0], dims[1], dims[2]
    rmax = max(n0, max(n1, n2))
    b0, b1, b2 = _bin_of(x, lo[0], h, n0), _bin_of(y, lo[1], h, n1), _bin_of(z, lo[2], h, n2)
    best, arg = math.inf, -1
    for r in range(rmax + 1):
        for i in range(max(b0 - r, 0), min(b0 + r, n0 - 1) + 1):
            for j in range(max(b1 - r, 0), min(b1 + r, n1 - 1) + 1):
                for k in range(max(b2 - r, 0), min(b2 + r, n2 - 1) + 1):
                    if max(abs(i - b0), max(abs(j - b1), abs(k - b2))) != r:
                        continue  # inner rings are done
                    cell = (i * n1 + j) * n2 + k
                    for s in range(start[cell], start[cell + 1]):
                        m = order[s]
                        d = (x - c[m, 0]) ** 2 + (y - c[m, 1]) ** 2 + (z - c[m, 2]) ** 2
                        if d < best or (d == best and m < arg):
                            best, arg = d, m
        if arg >= 0 and best <= (r * h) ** 2:
            break
    return arg


@njit(cache=True)
def _near_hint(x, y, z, m, c, gap2, near_start, near):
    """The nearest centre if the point lies within the hint ``m``'s ball of radius ``g_m``, else -1."""
    if m < 0:
        return -1
    d0 = (x - c[m, 0]) ** 2 + (y - c[m, 1]) ** 2 + (z - c[m, 2]) ** 2
    if d0 < 0.25 * gap2[m]:
        return m
    if d0 >= gap2[m]:
        return -1
    best, arg = math.inf, -1
    for s in range(near_start[m], near_start[m + 1]):
        j = near[s]
        d = (x - c[j, 0]) ** 2 + (y - c[j, 1]) ** 2 + (z - c[j, 2]) ** 2
        if d < best or (d == best and j < arg):
            best, arg = d, j
    return arg


@njit(cache=True)
def _certified_hint(x, y, z, m, c, r2, near_start, near, near_r, near_c, reach):
    """The nearest centre if the point lies within ``R_m`` of the hint ``m``, else -1, and a margin:
    ``(nearest or -1, margin)``. The centres within ``2 R_m`` of ``x_m`` (every centre at least as near as
    ``x_m``, by the triangle inequality) in order of their distance ``r_s`` from it, until ``r_s`` exceeds
    ``|x - x_m| + best`` (none farther can be nearer; a margin of 1e-9 for rounding). The margin: the
    point's distance to the boundary of the nearest centre's Voronoi cell (:func:`_voronoi_margin`); a point
    that moves less than it keeps its nearest centre. ``reach`` (k,): each centre's list reach ``2 R``."""
    if m < 0:
        return -1, 0.0
    d0 = (x - c[m, 0]) ** 2 + (y - c[m, 1]) ** 2 + (z - c[m, 2]) ** 2
    if d0 >= r2[m]:
        return -1, 0.0
    s0 = math.sqrt(d0)
    best, arg, far = math.inf, -1, math.inf
    for s in range(near_start[m], near_start[m + 1]):
        if near_r[s] > far:
            break
        d = (x - near_c[s, 0]) ** 2 + (y - near_c[s, 1]) ** 2 + (z - near_c[s, 2]) ** 2
        if d < best or (d == best and near[s] < arg):
            best, arg = d, near[s]
            far = (s0 + math.sqrt(best)) * (1.0 + 1e-9)
    return arg, _voronoi_margin(x, y, z, arg, best, near_start, near, near_r, near_c, reach[arg])


@njit(cache=True)
def _voronoi_margin(x, y, z, a, da2, near_start, near, near_r, near_c, reach_a):
    """The distance from the point to the boundary of centre ``a``'s Voronoi cell (``a`` its nearest, at squared
    distance ``da2``), less 1e-12 of the scales for rounding, or 0: the bisector of ``a`` and a centre ``j`` at
    ``D = |x_j - x_a|`` lies ``(d_j² - d_a²) / (2 D)`` from the point, at least ``D / 2 - d_a`` (the triangle
    inequality). ``a``'s list (every centre within ``reach_a`` of it, by ``D``) is read until ``D / 2 - d_a``
    reaches the least found; the centres past the list lie at least ``reach_a / 2 - d_a`` away.
    Never less than half the gap between the nearest and second-nearest distances (``d_j + d_a >= D``)."""
    sa = math.sqrt(da2)
    g = 0.5 * reach_a - sa
    for s in range(near_start[a], near_start[a + 1]):
        dd = near_r[s]
        if 0.5 * dd - sa >= g:
            break
        if near[s] == a:
            continue
        dj2 = (x - near_c[s, 0]) ** 2 + (y - near_c[s, 1]) ** 2 + (z - near_c[s, 2]) ** 2
        t = (dj2 - da2) / (2.0 * dd)
        if t < g:
            g = t
    return max(g - 1e-12 * (sa + reach_a), 0.0)


@njit(parallel=True, cache=True)
def _nearest_tracked(p, ref, cell, margin, c, r2, near_start, near, near_r, near_c, reach, lo, h, dims, start,
                     order, out, out_ref, out_margin):
    """Each point's nearest centre: the slot's certified one while the point lies within the slot's margin of
    its reference point, else searched from it (:func:`_certified_hint`, the ring search past the list) with
    a new reference (the point) and margin."""
    n_ref = ref.shape[0]
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        if q < n_ref:
            d = (x - ref[q, 0]) ** 2 + (y - ref[q, 1]) ** 2 + (z - ref[q, 2]) ** 2
            if d < margin[q] * margin[q]:
                out[q] = cell[q]
                out_ref[q, 0], out_ref[q, 1], out_ref[q, 2] = ref[q, 0], ref[q, 1], ref[q, 2]
                out_margin[q] = margin[q]
                continue
        hint = cell[q] if q < n_ref else -1
        m, g = _certified_hint(x, y, z, hint, c, r2, near_start, near, near_r, near_c, reach)
        if m < 0:  # no hint, or the point beyond the hint's ball: the ring search, then the margin from there
            m = _ring_nearest(x, y, z, c, lo, h, dims, start, order)
            m2, g = _certified_hint(x, y, z, m, c, r2, near_start, near, near_r, near_c, reach)
            if m2 != m:
                g = 0.0
        out[q] = m
        out_ref[q, 0], out_ref[q, 1], out_ref[q, 2] = x, y, z
        out_margin[q] = g


@njit(parallel=True, cache=True)
def _nearest(p, c, lo, h, dims, start, order, out):
    for q in prange(p.shape[0]):
        out[q] = _ring_nearest(p[q, 0], p[q, 1], p[q, 2], c, lo, h, dims, start, order)
