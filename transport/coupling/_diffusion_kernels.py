"""The diffusion kernel's passes over cells and grains (numba; only ``@njit`` code; wrapper: ``diffusion.py``).

- :func:`deposit_intensive`: per-cell sums of per-grain values, each into its grain's cell, in grain order
  from 0 (``np.bincount``'s order), serial (the same bits at any thread count), divided by the cell volume.
- :func:`smooth`: ``n_sweeps`` explicit diffusion sweeps of a cell field (k, m), column by column::

      phi'_c = phi_c - sum_j coef_j (phi_c - phi_{N_j})       (j over the internal faces of cell c, in
                                                               face order; coef_j = delta w_f / V_c)

  each sweep a parallel pass over cells writing only its own cell from the last sweep's field (two
  buffers): one writer per cell, the same order of the sums, so the same bits at any thread count. The
  difference form keeps a uniform field uniform to the bit (``phi_c - phi_N = 0`` exactly).
- :func:`smooth_split`: the split schedule ``X Z X ... Z X`` (``diffusion.py``, "stiff faces implicit"):
  ``X`` an explicit sweep over the other faces and ``Z`` a dense block per group of cells joined by stiff
  faces, in difference form too (``phi'_c = phi_c + sum_j Z_cj (phi_j - phi_c)``, ``j`` over the block's
  other cells in block order), one writer per cell: the same bits at any thread count.
"""

from __future__ import annotations

from numba import njit, prange


@njit(cache=True)
def deposit_intensive(cell, values, volume, out):
    """``out[:, :m]`` (k, m' >= m) <- ``out[cell[p]] += values[p]`` for each grain ``p`` in turn from zeros, then
    divided by the cell ``volume`` (k,); the columns past ``m`` are left as they are."""
    k = out.shape[0]
    m = values.shape[1]
    for c in range(k):
        for j in range(m):
            out[c, j] = 0.0
    for p in range(cell.shape[0]):
        c = cell[p]
        for j in range(m):
            out[c, j] += values[p, j]
    for c in range(k):
        for j in range(m):
            out[c, j] = out[c, j] / volume[c]


@njit(cache=True)
def times_volume(f, volume):
    """``f`` (k, m) <- ``volume[:, None] * f`` in place."""
    for c in range(f.shape[0]):
        for j in range(f.shape[1]):
            f[c, j] = volume[c] * f[c, j]


@njit(cache=True, inline="always")
def _explicit_row(src, c, nb_start, nb_cell, nb_coef, out):
    """``out[c] = (X src)[c]``, every column: four at a time in scalars, then one at a time (as :func:`_sweep`)."""
    m = src.shape[1]
    a, b = nb_start[c], nb_start[c + 1]
    j = 0
    while j + 4 <= m:
        v0, v1, v2, v3 = src[c, j], src[c, j + 1], src[c, j + 2], src[c, j + 3]
        s0, s1, s2, s3 = v0, v1, v2, v3
        for e in range(a, b):
            n = nb_cell[e]
            w = nb_coef[e]
            s0 -= w * (v0 - src[n, j])
            s1 -= w * (v1 - src[n, j + 1])
            s2 -= w * (v2 - src[n, j + 2])
            s3 -= w * (v3 - src[n, j + 3])
        out[c, j], out[c, j + 1], out[c, j + 2], out[c, j + 3] = s0, s1, s2, s3
        j += 4
    while j < m:
        v = src[c, j]
        s = v
        for e in range(a, b):
            s -= nb_coef[e] * (v - src[nb_cell[e], j])
        out[c, j] = s
        j += 1


@njit(parallel=True, cache=True)
def _sweep(src, nb_start, nb_cell, nb_coef, dst):
    """One sweep ``src -> dst`` (k, m), cell by cell (:func:`_explicit_row`: columns four at a time in scalars,
    four independent chains of sums, then one at a time; each column's arithmetic is the same either way, its
    own sum in face order)."""
    for c in prange(src.shape[0]):
        _explicit_row(src, c, nb_start, nb_cell, nb_coef, dst)


@njit(parallel=True, cache=True)
def _sweep_one(src, nb_start, nb_cell, nb_coef, dst):
    """:func:`_sweep` of a single column, two cells at a time (two independent chains of sums; each cell's
    arithmetic as in :func:`_sweep`, so the same bits): 27 % faster than one cell at a time."""
    k = src.shape[0]
    for h in prange((k + 1) // 2):
        c = 2 * h
        if c + 1 < k:
            a0, b0, b1 = nb_start[c], nb_start[c + 1], nb_start[c + 2]
            v0, v1 = src[c, 0], src[c + 1, 0]
            s0, s1 = v0, v1
            n0, n1 = b0 - a0, b1 - b0
            t = 0
            while t < n0 and t < n1:
                s0 -= nb_coef[a0 + t] * (v0 - src[nb_cell[a0 + t], 0])
                s1 -= nb_coef[b0 + t] * (v1 - src[nb_cell[b0 + t], 0])
                t += 1
            for u in range(t, n0):
                s0 -= nb_coef[a0 + u] * (v0 - src[nb_cell[a0 + u], 0])
            for u in range(t, n1):
                s1 -= nb_coef[b0 + u] * (v1 - src[nb_cell[b0 + u], 0])
            dst[c, 0] = s0
            dst[c + 1, 0] = s1
        else:
            v = src[c, 0]
            s = v
            for e in range(nb_start[c], nb_start[c + 1]):
                s -= nb_coef[e] * (v - src[nb_cell[e], 0])
            dst[c, 0] = s


@njit(cache=True)
def smooth(phi, nb_start, nb_cell, nb_coef, n_sweeps, scratch):
    """``phi`` (k, m) <- ``n_sweeps`` sweeps of it (module docstring); ``scratch`` (k, m), overwritten."""
    src, dst = phi, scratch
    one = phi.shape[1] == 1
    for _ in range(n_sweeps):
        if one:
            _sweep_one(src, nb_start, nb_cell, nb_coef, dst)
        else:
            _sweep(src, nb_start, nb_cell, nb_coef, dst)
        src, dst = dst, src
    if n_sweeps % 2 == 1:  # the result sits in scratch
        k, m = phi.shape
        for c in range(k):
            for j in range(m):
                phi[c, j] = scratch[c, j]


@njit(cache=True, inline="always")
def _block(src, dst, cells, a, s, mat, o):
    """``dst[cells] = Z src[cells]`` for one block (``s`` cells from ``cells[a]``, ``Z`` row-major at
    ``mat[o:]``), in difference form, columns as in :func:`_explicit_row`; ``dst`` may not be ``src``."""
    m = src.shape[1]
    for r in range(s):
        c = cells[a + r]
        row = o + r * s
        j = 0
        while j + 4 <= m:
            v0, v1, v2, v3 = src[c, j], src[c, j + 1], src[c, j + 2], src[c, j + 3]
            t0, t1, t2, t3 = v0, v1, v2, v3
            for q in range(s):
                if q != r:
                    z = mat[row + q]
                    n = cells[a + q]
                    t0 += z * (src[n, j] - v0)
                    t1 += z * (src[n, j + 1] - v1)
                    t2 += z * (src[n, j + 2] - v2)
                    t3 += z * (src[n, j + 3] - v3)
            dst[c, j], dst[c, j + 1], dst[c, j + 2], dst[c, j + 3] = t0, t1, t2, t3
            j += 4
        while j < m:
            v = src[c, j]
            t = v
            for q in range(s):
                if q != r:
                    t += mat[row + q] * (src[cells[a + q], j] - v)
            dst[c, j] = t
            j += 1


@njit(parallel=True, cache=True)
def _pass_zx(src, tmp, dst, grp_start, grp_cells, mat_start, mat, nb_start, nb_cell, nb_coef):
    """``dst = Z X src``, group by group (a single cell, or a block of cells joined by stiff faces), each
    writing only its own cells: a single cell's ``X`` straight into ``dst`` (its ``Z`` is 1); a block's into
    ``tmp``, then ``Z`` from there."""
    for g in prange(grp_start.shape[0] - 1):
        a, b = grp_start[g], grp_start[g + 1]
        if b - a == 1:
            _explicit_row(src, grp_cells[a], nb_start, nb_cell, nb_coef, dst)
        else:
            for r in range(a, b):
                _explicit_row(src, grp_cells[r], nb_start, nb_cell, nb_coef, tmp)
            _block(tmp, dst, grp_cells, a, b - a, mat, mat_start[g])


@njit(cache=True)
def smooth_split(phi, grp_start, grp_cells, mat_start, mat, nb_start, nb_cell, nb_coef, n_sweeps, scratch, tmp):
    """``phi`` (k, m) <- ``X Z X ... Z X phi``: ``n_sweeps`` explicit sweeps ``X`` over the faces ``nb_*`` with
    the blocks ``Z`` (``mat`` at ``mat_start``) between them; ``n_sweeps - 1`` passes of :func:`_pass_zx`,
    then one of :func:`_sweep` / :func:`_sweep_one`; ``scratch``, ``tmp`` (k, m), overwritten."""
    src, dst = phi, scratch
    for _ in range(n_sweeps - 1):
        _pass_zx(src, tmp, dst, grp_start, grp_cells, mat_start, mat, nb_start, nb_cell, nb_coef)
        src, dst = dst, src
    if phi.shape[1] == 1:
        _sweep_one(src, nb_start, nb_cell, nb_coef, dst)
    else:
        _sweep(src, nb_start, nb_cell, nb_coef, dst)
    if n_sweeps % 2 == 1:  # the result sits in scratch
        k, m = phi.shape
        for c in range(k):
            for j in range(m):
                phi[c, j] = scratch[c, j]
