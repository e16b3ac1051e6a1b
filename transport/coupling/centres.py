"""Nearest cell centre of many points: a uniform bin grid searched ring by ring (numba).

The coupled run asks, at every fluid step, which mid-surface cell is nearest each grain; a k-d tree
query took about 0.5 µs a grain (13 ms for 20 000 grains, more than the DEM sub-steps it serves).
Bins of the cell size hold the centres (CSR: ``start``, ``order``); a query searches the bins at
Chebyshev distance 0, 1, 2, ... from its own and stops once the best distance found is at most ``r h``
after ring ``r``: every centre in a farther ring is at least that far. Ties go to the lower index.
"""

from __future__ import annotations

import math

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


@njit(parallel=True, cache=True)
def _nearest(p, c, lo, h, dims, start, order, out):
    for q in prange(p.shape[0]):
        out[q] = _ring_nearest(p[q, 0], p[q, 1], p[q, 2], c, lo, h, dims, start, order)
