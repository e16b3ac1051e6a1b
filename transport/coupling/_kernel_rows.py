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


@njit(cache=True, inline="always")
def _take(x, y, z, s, cs, cw, order, reach2, g, cols, w, e, tot, best, arg):
    """Centre ``s`` (bin order) into the row at slot ``e`` if it lies within reach of ``(x, y, z)``: its cell,
    its unnormalised weight ``cw[m] exp(g d²)``; the row's running sum and nearest cell (ties to the lower
    index). Returns the updated ``(e, tot, best, arg)``. The one body of :func:`fill_rows` and
    :func:`fill_rows_from`, so their rows agree to the bit."""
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
    return e, tot, best, arg


@njit(cache=True, inline="always")
def _close_row(q, a, e, tot, arg, w, used, near):
    """Normalise row ``q`` (slots ``a:e``) by its sum; its length and nearest cell."""
    for t in range(a, e):
        w[t] /= tot
    used[q] = e - a
    near[q] = arg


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
                        e, tot, best, arg = _take(x, y, z, s, cs, cw, order, reach2, g, cols, w, e, tot, best, arg)
        _close_row(q, a, e, tot, arg, w, used, near)


@njit(parallel=True, cache=True)
def compact_rows(slot, used, ptr, cols, w, out_cols, out_w):
    """Rows ``[slot[q], slot[q] + used[q])`` packed to ``[ptr[q], ptr[q + 1])``."""
    for q in prange(used.shape[0]):
        a, b = slot[q], ptr[q]
        for t in range(used[q]):
            out_cols[b + t] = cols[a + t]
            out_w[b + t] = w[a + t]


@njit(parallel=True, cache=True)
def stale_points(p, ref, skin2, stale):
    """``stale[q]``: point ``q`` has no listed candidates (``q >= len(ref)``) or lies farther than ``sqrt(skin2)``
    from ``ref[q]``, the point its candidates were listed at. Returns how many are stale."""
    n_ref = ref.shape[0]
    m = 0
    for q in prange(p.shape[0]):
        s = True
        if q < n_ref:
            d = (p[q, 0] - ref[q, 0]) ** 2 + (p[q, 1] - ref[q, 1]) ** 2 + (p[q, 2] - ref[q, 2]) ** 2
            s = not (d <= skin2)
        stale[q] = s
        m += 1 if s else 0
    return m


@njit(parallel=True, cache=True)
def candidate_bounds(p, stale, old_count, lo, h, dims, start, bound):
    """``bound[q]``: room for point ``q``'s candidates, at least 1: the centres in its 27 bins if it is stale
    (as :func:`capacity_rows`), else its listed count."""
    n1, n2 = dims[1], dims[2]
    for q in prange(p.shape[0]):
        if stale[q]:
            i0, i1, j0, j1, k0, k1 = _bins_around(p[q, 0], p[q, 1], p[q, 2], lo, h, dims)
            m = 0
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    b = (i * n1 + j) * n2
                    m += start[b + k1 + 1] - start[b + k0]
        else:
            m = old_count[q]
        bound[q] = max(m, 1)


@njit(parallel=True, cache=True)
def refresh_candidates(p, stale, ref, cs, lo, h, dims, start, far2, old_start, old_count, old_cand, new_start,
                       new_count, new_cand, new_ref):
    """Each point's candidates into ``new_cand[new_start[q]:]``: a stale point's listed afresh (the bin-order
    indices ``s`` into ``cs`` of the centres within ``sqrt(far2)``, in the order :func:`fill_rows` scans
    them) and ``new_ref[q]`` its position; any other's copied with its ``ref``."""
    n1, n2 = dims[1], dims[2]
    for q in prange(p.shape[0]):
        a = new_start[q]
        if not stale[q]:
            o = old_start[q]
            for t in range(old_count[q]):
                new_cand[a + t] = old_cand[o + t]
            new_count[q] = old_count[q]
            new_ref[q, 0], new_ref[q, 1], new_ref[q, 2] = ref[q, 0], ref[q, 1], ref[q, 2]
            continue
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        i0, i1, j0, j1, k0, k1 = _bins_around(x, y, z, lo, h, dims)
        e = a
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    b = (i * n1 + j) * n2 + k
                    for s in range(start[b], start[b + 1]):
                        d = (x - cs[s, 0]) ** 2 + (y - cs[s, 1]) ** 2 + (z - cs[s, 2]) ** 2
                        if d <= far2:
                            new_cand[e] = s
                            e += 1
        new_count[q] = e - a
        new_ref[q, 0], new_ref[q, 1], new_ref[q, 2] = x, y, z


@njit(parallel=True, cache=True)
def fill_rows_from(p, cs, cw, order, reach2, sigma, cstart, ccount, cand, cols, w, used, near):
    """:func:`fill_rows` over each point's candidates ``cand[cstart[q]:cstart[q] + ccount[q]]`` (from
    :func:`refresh_candidates`): row ``q`` into ``cols``/``w`` from ``cstart[q]``. The same rows, to the bit, as
    :func:`fill_rows` wherever the candidates hold every centre within reach of the point: the same centres in
    the same order, the same arithmetic."""
    g = -0.5 / (sigma * sigma)
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        a = cstart[q]
        e = a
        tot = 0.0
        best, arg = reach2, -1
        for t in range(a, a + ccount[q]):
            e, tot, best, arg = _take(x, y, z, cand[t], cs, cw, order, reach2, g, cols, w, e, tot, best, arg)
        _close_row(q, a, e, tot, arg, w, used, near)


@njit(parallel=True, cache=True)
def pack_lists(slot, count, ptr, cand, out):
    """Lists ``cand[slot[q]:slot[q] + count[q]]`` packed to ``out[ptr[q]:]``."""
    for q in prange(count.shape[0]):
        a, b = slot[q], ptr[q]
        for t in range(count[q]):
            out[b + t] = cand[a + t]
