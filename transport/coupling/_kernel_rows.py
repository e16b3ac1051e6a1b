"""The kernel matrix's rows, compiled: every cell centre within the kernel's reach of each grain (numba).

The centres sit in bins of side ``h`` >= the reach (``centres.CentreGrid``), so a grain's neighbours lie in
the 27 bins around its own. Two passes over the grains, each grain writing only its own row: count, then
fill (weights ``a_c V_c exp(-|x_c - x_p|² / 2 sigma²)``, normalised over the row); a grain with no centre
within reach takes its own cell with weight 1. The rows list the centres bin by bin (bins in ``(i, j, k)``
order, centres by index within a bin), the same at any thread count.
"""

from __future__ import annotations

import math

from numba import njit, prange

from .centres import _bin_of


@njit(cache=True, inline="always")
def _bins_around(x, y, z, lo, h, dims):
    n0, n1, n2 = dims[0], dims[1], dims[2]
    b0, b1, b2 = _bin_of(x, lo[0], h, n0), _bin_of(y, lo[1], h, n1), _bin_of(z, lo[2], h, n2)
    return (max(b0 - 1, 0), min(b0 + 1, n0 - 1), max(b1 - 1, 0), min(b1 + 1, n1 - 1),
            max(b2 - 1, 0), min(b2 + 1, n2 - 1))


@njit(parallel=True, cache=True)
def count_rows(p, c, lo, h, dims, start, order, reach2, count, near):
    """``count[q]``: the centres within ``sqrt(reach2)`` of point ``q`` (at least 1: the lonely grain's own cell);
    ``near[q]``: the nearest of them (ties to the lower index, as ``CentreGrid.nearest``), -1 if none."""
    n1, n2 = dims[1], dims[2]
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        i0, i1, j0, j1, k0, k1 = _bins_around(x, y, z, lo, h, dims)
        m_in = 0
        best, arg = reach2, -1
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    b = (i * n1 + j) * n2 + k
                    for s in range(start[b], start[b + 1]):
                        m = order[s]
                        d = (x - c[m, 0]) ** 2 + (y - c[m, 1]) ** 2 + (z - c[m, 2]) ** 2
                        if d <= reach2:
                            m_in += 1
                            if d < best or (d == best and (m < arg or arg < 0)):
                                best, arg = d, m
        count[q] = max(m_in, 1)
        near[q] = arg


@njit(parallel=True, cache=True)
def fill_rows(p, c, cw, lo, h, dims, start, order, reach2, sigma, own, ptr, cols, w):
    """The rows of :func:`count_rows`'s counts (``ptr`` their CSR offsets): columns and normalised weights."""
    n1, n2 = dims[1], dims[2]
    g = -0.5 / (sigma * sigma)
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        i0, i1, j0, j1, k0, k1 = _bins_around(x, y, z, lo, h, dims)
        a = ptr[q]
        e = a
        tot = 0.0
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    b = (i * n1 + j) * n2 + k
                    for s in range(start[b], start[b + 1]):
                        m = order[s]
                        d = (x - c[m, 0]) ** 2 + (y - c[m, 1]) ** 2 + (z - c[m, 2]) ** 2
                        if d <= reach2:
                            cols[e] = m
                            w[e] = cw[m] * math.exp(g * d)
                            tot += w[e]
                            e += 1
        if e == a:  # no centre within reach: the grain's own cell
            cols[a] = own[q]
            w[a] = 1.0
        else:
            for t in range(a, e):
                w[t] /= tot
