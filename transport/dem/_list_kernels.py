"""Compiled DEM kernels of the list rebuild: cell sort, half neighbour list, reverse index,
history carried from the old list, planar-wall entries.

Only arrays and scalars here (STYLE.md, principle 2); each parallel loop writes only the rows of
its own grain (principle 3).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._kernels import min_image

MAX_INDEX = 2**31 - 1
"""Largest grain or pair index of the neighbour list (``nbr``, ``rpos`` are int32)."""

ROW_CAPACITY = 24
"""Neighbours of a row that ``build_half_list`` keeps from its one scan of the cells (a row of more,
rare, is scanned again into its place). The settled slot-settle bed (equal spheres, skin half a
diameter) lists 5.5 per row, 15 at most; 96 bytes per grain, only during a rebuild."""


@njit(cache=True)
def bounds(pos):
    """Smallest and largest coordinate on each axis of ``pos`` (n >= 1, 3): ``(lo, hi)`` (3,) each;
    NaN where a coordinate is NaN (as ``pos.min(axis=0)``, which is much slower on an (n, 3) array)."""
    lo = pos[0].copy()
    hi = pos[0].copy()
    for i in range(1, pos.shape[0]):
        for a in range(3):
            x = pos[i, a]
            if x != x:  # (NaN: it stays, as no comparison with it is true)
                lo[a] = x
                hi[a] = x
            elif x < lo[a]:
                lo[a] = x
            elif x > hi[a]:
                hi[a] = x
    return lo, hi


@njit(cache=True)
def cell_order(pos, lo, cell, dims):
    """Permutation sorting particles by cell (x fastest), and each particle's cell index.

    A counting sort over the cells: stable, so the permutation is that of a stable sort of the
    cell indices (``np.argsort(cid, kind="mergesort")``), in time linear in grains plus cells."""
    n = pos.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    cid = np.empty(n, np.int64)
    for i in range(n):
        cx = min(max(int((pos[i, 0] - lo[0]) / cell), 0), nx - 1)
        cy = min(max(int((pos[i, 1] - lo[1]) / cell), 0), ny - 1)
        cz = min(max(int((pos[i, 2] - lo[2]) / cell), 0), nz - 1)
        cid[i] = cx + nx * (cy + ny * cz)
    n_cells = nx * ny * nz
    if n_cells > 4 * n + 1024:  # (a sparse grid: the counts would cost more than the sort)
        order = np.argsort(cid, kind="mergesort")
        return order, cid[order]
    first = np.zeros(n_cells + 1, np.int64)
    for i in range(n):
        first[cid[i] + 1] += 1
    for c in range(n_cells):
        first[c + 1] += first[c]
    order = np.empty(n, np.int64)
    sorted_cid = np.empty(n, np.int64)
    for i in range(n):
        c = cid[i]
        order[first[c]] = i
        sorted_cid[first[c]] = c
        first[c] += 1
    return order, sorted_cid


@njit(cache=True, inline="always")
def _wrap_cell(x, n, periodic):
    """Cell index ``x`` on an axis of ``n`` cells: wrapped if periodic, else -1 outside."""
    if x >= 0 and x < n:
        return x
    if periodic:
        return x % n
    return -1


@njit(cache=True, inline="always")
def _scan_neighbours(i, pos, radius, skin, cstart, cid_sorted, nx, ny, nz, out, k0, cap, body, period):
    """Neighbours j > i of particle i within ``r_i + r_j + skin``: returns how many, and writes the
    first ``cap`` of them from ``out[k0]``.

    Spheres of the same clump (``body[i] == body[j] >= 0``) are not neighbours. Axes with
    ``period > 0`` wrap (minimum image; at least 3 cells on them, so no cell is seen twice).
    """
    c = cid_sorted[i]
    cz = c // (nx * ny)
    cy = (c // nx) % ny
    cx = c % nx
    xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
    bi = body[i]
    lx, ly, lz = period[0], period[1], period[2]
    k = 0
    for dz in range(-1, 2):
        z = _wrap_cell(cz + dz, nz, lz > 0.0)
        if z < 0:
            continue
        for dy in range(-1, 2):
            y = _wrap_cell(cy + dy, ny, ly > 0.0)
            if y < 0:
                continue
            for dx in range(-1, 2):
                x = _wrap_cell(cx + dx, nx, lx > 0.0)
                if x < 0:
                    continue
                cc = x + nx * (y + ny * z)
                for j in range(max(cstart[cc], i + 1), cstart[cc + 1]):
                    if bi >= 0 and body[j] == bi:
                        continue
                    ddx = min_image(pos[j, 0] - xi, lx)
                    ddy = min_image(pos[j, 1] - yi, ly)
                    ddz = min_image(pos[j, 2] - zi, lz)
                    cut = ri + radius[j] + skin
                    if ddx * ddx + ddy * ddy + ddz * ddz < cut * cut:
                        if k < cap:
                            out[k0 + k] = j
                        k += 1
    return k


@njit(cache=True, parallel=True)
def build_half_list(pos, radius, skin, lo, cell, dims, cid_sorted, body, period):
    """Half neighbour list (j > i) of particles already sorted by cell.

    Returns ``start`` (n + 1) int64, ``nbr`` (pairs, increasing j per particle) int32,
    and the reverse index ``rstart`` (n + 1) int64, ``rpos`` (p,) int32 (see
    :func:`reverse_index`; 32-bit grain and pair indices: 8 bytes less per listed pair). Pairs are
    kept when ``|x_i - x_j| < r_i + r_j + skin`` (minimum image on the axes where
    ``period > 0``), except spheres of one clump. One scan of the cells per row (in parallel over
    particles, each writing only its own row) counts the row and keeps its first ``ROW_CAPACITY``
    neighbours; the rows are then copied into place (a longer row is scanned again there) and
    sorted.
    """
    n = pos.shape[0]
    nx, ny, nz = dims[0], dims[1], dims[2]
    n_cells = nx * ny * nz
    cstart = np.zeros(n_cells + 1, np.int64)
    for i in range(n):
        cstart[cid_sorted[i] + 1] += 1
    for c in range(n_cells):
        cstart[c + 1] += cstart[c]
    cap = ROW_CAPACITY
    held = np.empty(n * cap, np.int32)
    counts = np.empty(n, np.int64)
    for i in prange(n):
        counts[i] = _scan_neighbours(i, pos, radius, skin, cstart, cid_sorted, nx, ny, nz, held, i * cap, cap, body,
                                     period)
    start = np.zeros(n + 1, np.int64)
    for i in range(n):
        start[i + 1] = start[i] + counts[i]
    if start[n] > MAX_INDEX or n > MAX_INDEX:
        raise ValueError("more than 2**31 - 1 grains or listed pairs: the list indexes them in int32")
    nbr = np.empty(start[n], np.int32)
    for i in prange(n):
        if counts[i] <= cap:
            for a in range(counts[i]):
                nbr[start[i] + a] = held[i * cap + a]
        else:
            _scan_neighbours(i, pos, radius, skin, cstart, cid_sorted, nx, ny, nz, nbr, start[i], counts[i], body,
                             period)
        # insertion sort of the short row, in place (no allocation per particle)
        for a in range(start[i] + 1, start[i + 1]):
            v = nbr[a]
            b = a - 1
            while b >= start[i] and nbr[b] > v:
                nbr[b + 1] = nbr[b]
                b -= 1
            nbr[b + 1] = v
    rstart, rpos = reverse_index(start, nbr)
    return start, nbr, rstart, rpos


@njit(cache=True)
def reverse_index(start, nbr):
    """The pairs by their second grain: the pairs where grain j is the second grain take the
    slots ``rstart[j]:rstart[j + 1]`` (in increasing first grain), and pair k takes slot ``rpos[k]``.
    ``rstart`` (n + 1) int64, ``rpos`` (p,) int32."""
    n = start.size - 1
    rcount = np.zeros(n + 1, np.int64)
    for k in range(nbr.size):
        rcount[nbr[k] + 1] += 1
    rstart = np.zeros(n + 1, np.int64)
    for i in range(n):
        rstart[i + 1] = rstart[i] + rcount[i + 1]
    rpos = np.empty(nbr.size, np.int32)
    rfill = rstart[:-1].copy()
    for i in range(n):  # serial: the slots of j fill in increasing i
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rpos[k] = rfill[j]
            rfill[j] += 1
    return rstart, rpos


@njit(cache=True, parallel=True)
def carry_history(old_index, old_start, old_nbr, old_hist, pid, start, nbr, hist, touch):
    """Copy contact history from the previous list to the new one.

    ``old_index[p]`` is the old storage index of grain id ``p``. A pair was
    stored in the old row of its lower old index; its history is that of the
    row grain relative to the other, so it changes sign when the new row grain
    is the other one. Parallel over new rows; every row writes only its slots.
    ``touch[k]`` is set where a history was carried (the pair was touching).
    Grains new since the old list (``old_index = -1``) start without history.
    """
    n = start.size - 1
    for i in prange(n):
        oi = old_index[pid[i]]
        for k in range(start[i], start[i + 1]):
            oj = old_index[pid[nbr[k]]]
            if oi < 0 or oj < 0:
                for c in range(hist.shape[1]):
                    hist[k, c] = 0.0
                touch[k] = 0
                continue
            row = min(oi, oj)
            other = max(oi, oj)
            sign = 1.0 if row == oi else -1.0
            found = -1
            for q in range(old_start[row], old_start[row + 1]):
                if old_nbr[q] == other:
                    found = q
                    break
            live = 0
            for c in range(hist.shape[1]):
                h = 0.0 if found < 0 else sign * old_hist[found, c]
                hist[k, c] = h
                if h != 0.0:
                    live = 1
            touch[k] = live


@njit(cache=True, parallel=True)
def wall_rows(rows, wnear, wstart, whist, wtouch, pos, radius, skin, wall_p, wall_n, relist):
    """Wall-contact entries of the grains after a change of storage order: new grain i is old grain
    ``rows[i]``.

    A grain holds one entry (``whist``: shear xyz, then the rolling torque xyz if the model keeps one
    (epsd2); ``wtouch``) per wall in
    its bit mask ``wnear``, at ``wstart[i]:wstart[i + 1]`` in increasing wall index. With
    ``relist`` the mask becomes the walls a grain touches now plus those within ``r + skin`` of
    its centre (``pos``, ``radius``: new order), i.e. every wall it can reach before the next
    rebuild; without, each grain keeps its mask. Entries of walls kept carry over; a wall left
    untouched has a zero history (zeroed when the grain left it), so dropping it loses nothing.
    Returns the new ``wnear``, ``wstart``, ``whist``, ``wtouch``.
    """
    n = rows.size
    n_walls = wall_p.shape[0]
    new_near = np.zeros(n, np.int64)
    counts = np.zeros(n, np.int64)
    for i in prange(n):
        o = rows[i]
        old = wnear[o]
        mask = old
        if relist:
            mask = 0
            e = wstart[o]
            for w in range(n_walls):
                if (old >> w) & 1:
                    if wtouch[e]:
                        mask |= np.int64(1) << w
                    e += 1
            for w in range(n_walls):
                d = ((pos[i, 0] - wall_p[w, 0]) * wall_n[w, 0] + (pos[i, 1] - wall_p[w, 1]) * wall_n[w, 1]
                     + (pos[i, 2] - wall_p[w, 2]) * wall_n[w, 2])
                if d < radius[i] + skin:
                    mask |= np.int64(1) << w
        new_near[i] = mask
        c = 0
        for w in range(n_walls):
            c += (mask >> w) & 1
        counts[i] = c
    new_start = np.zeros(n + 1, np.int64)
    for i in range(n):
        new_start[i + 1] = new_start[i] + counts[i]
    new_hist = np.zeros((new_start[n], whist.shape[1]))
    new_touch = np.zeros(new_start[n], np.uint8)
    for i in prange(n):
        o = rows[i]
        old = wnear[o]
        mask = new_near[i]
        e = wstart[o]
        f = new_start[i]
        for w in range(n_walls):
            held = (old >> w) & 1
            if held and (mask >> w) & 1:
                for c in range(whist.shape[1]):
                    new_hist[f, c] = whist[e, c]
                new_touch[f] = wtouch[e]
            e += held
            f += (mask >> w) & 1
    return new_near, new_start, new_hist, new_touch
