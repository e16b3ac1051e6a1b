"""The kernel matrix's rows, compiled: every cell centre within the kernel's reach of each grain (numba).

The centres sit in bins of side ``h`` >= the reach (``centres.CentreGrid``), so a grain's neighbours lie in
the 27 bins around its own. Each grain writes only its own slots: :func:`capacity_rows` counts the centres
in its 27 bins (a bound on its row, no distances), :func:`fill_rows` writes the centres within reach into
those slots (weights ``a_c V_c exp(-|x_c - x_p|² / 2 sigma²)``, normalised over the row) and
:func:`compact_rows` packs the rows into CSR. A grain with no centre within reach takes its own cell with
weight 1. The rows list the centres bin by bin (bins in ``(i, j, k)`` order, centres by index within a
bin), the same at any thread count.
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
def capacity_rows(p, lo, h, dims, start, cap):
    """``cap[q]``: the centres in the 27 bins around point ``q``, at least 1 (a bound on its row's length)."""
    n1, n2 = dims[1], dims[2]
    for q in prange(p.shape[0]):
        i0, i1, j0, j1, k0, k1 = _bins_around(p[q, 0], p[q, 1], p[q, 2], lo, h, dims)
        m = 0
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                b = (i * n1 + j) * n2
                m += start[b + k1 + 1] - start[b + k0]
        cap[q] = max(m, 1)


@njit(parallel=True, cache=True)
def fill_rows(p, cs, cw, lo, h, dims, start, order, reach2, sigma, slot, cols, w, used, near):
    """Row ``q`` into ``cols``/``w`` from ``slot[q]`` (the offsets of :func:`capacity_rows`' bounds): the centres
    within ``sqrt(reach2)`` and their normalised weights; ``used[q]`` their number (0: none within reach);
    ``near[q]`` the nearest of them (ties to the lower index, as ``CentreGrid.nearest``), -1 if none.
    ``cs``: the centres in bin order (``CentreGrid.binned``), read in turn; ``cw`` by cell index."""
    n1, n2 = dims[1], dims[2]
    g = -0.5 / (sigma * sigma)
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        i0, i1, j0, j1, k0, k1 = _bins_around(x, y, z, lo, h, dims)
        a = slot[q]
        e = a
        tot = 0.0
        best, arg = reach2, -1
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    b = (i * n1 + j) * n2 + k
                    for s in range(start[b], start[b + 1]):
                        d = (x - cs[s, 0]) ** 2 + (y - cs[s, 1]) ** 2 + (z - cs[s, 2]) ** 2
                        if d <= reach2:
                            m = order[s]
                            if d < best or (d == best and (m < arg or arg < 0)):
                                best, arg = d, m
                            cols[e] = m
                            we = cw[m] * math.exp(g * d)
                            w[e] = we
                            tot += we
                            e += 1
        for t in range(a, e):
            w[t] /= tot
        used[q] = e - a
        near[q] = arg


@njit(parallel=True, cache=True)
def compact_rows(slot, used, ptr, cols, w, out_cols, out_w):
    """Rows ``[slot[q], slot[q] + used[q])`` packed to ``[ptr[q], ptr[q + 1])``."""
    for q in prange(used.shape[0]):
        a, b = slot[q], ptr[q]
        for t in range(used[q]):
            out_cols[b + t] = cols[a + t]
            out_w[b + t] = w[a + t]
