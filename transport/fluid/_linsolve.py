"""Compiled preconditioned CG with an AMG V-cycle (numba; arrays and scalars only).

The hierarchy is flattened: level ``l``'s CSR arrays are slices of one array per kind,
``ptr[po[l]:po[l] + n_l + 1]`` (local offsets), ``idx`` / ``val`` from ``no[l]``; work vectors
of level ``l`` start at ``vofs[l]``. The coarsest level is solved by a dense inverse.

Indices are unsigned (``uint64`` offsets and row pointers, ``uint32`` column indices): numba
checks every signed index for a negative wrap, which made a CSR product twice as slow as
scipy's; with unsigned ones it matches it.

Every result is independent of the thread count: a row's sum runs in index order on one
thread, dot products add fixed blocks of ``BLOCK`` entries in block order, and the smoother
is a serial Gauss–Seidel sweep (a hybrid sweep over row blocks, Jacobi between them, was tried
for threads and failed on meshes whose strongly coupled cells lie far apart in the cell
order: ``amg.py``). A forward sweep before and a backward sweep after the coarse-grid
correction keep the V-cycle symmetric, so CG may use it.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

BLOCK = 4096


@njit(cache=True)
def _ordered_sum(part):
    """Sum in index order (inside a parallel function numba may turn ``part.sum()`` into a threaded reduction)."""
    s = 0.0
    for k in range(part.shape[0]):
        s += part[k]
    return s


@njit(cache=True, inline="always")
def _blocks(n):
    """``(n, BLOCK, number of blocks)`` as uint64 for a blocked reduction over ``n`` entries."""
    n = np.uint64(n)
    bs = np.uint64(BLOCK)
    return n, bs, (n + bs - np.uint64(1)) // bs


@njit(cache=True, parallel=True)
def dot(a, b):
    """``a . b``, summed in fixed blocks (the same bits at any thread count)."""
    n, bs, nb = _blocks(a.shape[0])
    part = np.zeros(nb)
    for k in prange(nb):
        lo = np.uint64(k) * bs
        s = 0.0
        for i in range(lo, min(n, lo + bs)):
            s += a[i] * b[i]
        part[k] = s
    return _ordered_sum(part)


@njit(cache=True, parallel=True)
def _cg_update(x, r, p, Ap, alpha):
    """``x += alpha p``, ``r -= alpha Ap``; returns ``r . r`` (blocked as :func:`dot`)."""
    n, bs, nb = _blocks(x.shape[0])
    part = np.zeros(nb)
    for k in prange(nb):
        lo = np.uint64(k) * bs
        s = 0.0
        for i in range(lo, min(n, lo + bs)):
            x[i] += alpha * p[i]
            r[i] -= alpha * Ap[i]
            s += r[i] * r[i]
        part[k] = s
    return _ordered_sum(part)


@njit(cache=True, parallel=True)
def _cg_direction(p, z, beta):
    """``p = z + beta p``."""
    for k in prange(p.shape[0]):
        i = np.uint64(k)
        p[i] = z[i] + beta * p[i]


@njit(cache=True, parallel=True)
def _matvec(ptr, idx, val, po, no, n, x, xo, y, yo, beta):
    """``y[yo:yo+n] = beta y + A x`` for the level CSR at (po, no); x read from ``xo``."""
    for k in prange(n):
        i = np.uint64(k)
        s = 0.0
        for jj in range(ptr[po + i], ptr[po + i + np.uint64(1)]):
            s += val[no + jj] * x[xo + idx[no + jj]]
        if beta == 0.0:
            y[yo + i] = s
        else:
            y[yo + i] = beta * y[yo + i] + s


@njit(cache=True, parallel=True)
def _residual(ptr, idx, val, po, no, n, x, b, r, o):
    """``r = b - A x`` on one level (all vectors at offset ``o``)."""
    for k in prange(n):
        i = np.uint64(k)
        s = 0.0
        for jj in range(ptr[po + i], ptr[po + i + np.uint64(1)]):
            s += val[no + jj] * x[o + idx[no + jj]]
        r[o + i] = b[o + i] - s


@njit(cache=True)
def _gauss_seidel(ptr, idx, val, po, no, n, x, b, dinv, o, backward):
    """One Gauss–Seidel sweep on one level (rows in order, or in reverse when ``backward``).

    ``x_i += (b_i - sum_j a_ij x_j) dinv_i`` over the whole row, the diagonal included: the same update as
    ``x_i = (b_i - sum_{j != i} a_ij x_j) / a_ii`` without a test of every column (``dinv`` = 1 / a_ii, 0 on
    a zero diagonal, which leaves that row alone).
    """
    one = np.uint64(1)
    for t in range(n):
        i = n - one - t if backward else t
        s = 0.0
        for jj in range(ptr[po + i], ptr[po + i + one]):
            s += val[no + jj] * x[o + np.uint64(idx[no + jj])]
        x[o + i] += (b[o + i] - s) * dinv[o + i]


@njit(cache=True)
def vcycle(r, z, lv_n, a_ptr, a_idx, a_val, a_po, a_no, p_ptr, p_idx, p_val, p_po, p_no,
           q_ptr, q_idx, q_val, q_po, q_no, coarse_inv, dinv, vofs, wx, wb, wr):
    """``z = M r``: one V-cycle from a zero guess (``q`` is the restriction R, ``p`` the prolongation P)."""
    L = lv_n.shape[0]
    n0 = lv_n[0]  # every size and offset is uint64
    for i in range(n0):
        wb[i] = r[i]
    for lv in range(L - 1):
        o = vofs[lv]
        n = lv_n[lv]
        for i in range(n):
            wx[o + i] = 0.0
        _gauss_seidel(a_ptr, a_idx, a_val, a_po[lv], a_no[lv], n, wx, wb, dinv, o, False)
        _residual(a_ptr, a_idx, a_val, a_po[lv], a_no[lv], n, wx, wb, wr, o)
        _matvec(q_ptr, q_idx, q_val, q_po[lv], q_no[lv], lv_n[lv + 1], wr, o, wb, vofs[lv + 1], 0.0)
    o = vofs[L - 1]
    nc = lv_n[L - 1]
    for i in range(nc):
        s = 0.0
        for j in range(nc):
            s += coarse_inv[i * nc + j] * wb[o + j]
        wx[o + i] = s
    for lv in range(L - 2, -1, -1):
        o = vofs[lv]
        n = lv_n[lv]
        _matvec(p_ptr, p_idx, p_val, p_po[lv], p_no[lv], n, wx, vofs[lv + 1], wx, o, 1.0)
        _gauss_seidel(a_ptr, a_idx, a_val, a_po[lv], a_no[lv], n, wx, wb, dinv, o, True)
    for i in range(n0):
        z[i] = wx[i]


@njit(cache=True)
def pcg(ptr, idx, val, b, x, rtol, atol, maxiter, lv_n, a_ptr, a_idx, a_val, a_po, a_no, p_ptr, p_idx, p_val,
        p_po, p_no, q_ptr, q_idx, q_val, q_po, q_no, coarse_inv, dinv, vofs, wx, wb, wr):
    """Preconditioned CG on ``A x = b`` in place of ``x``; stops at ``|r| <= max(rtol |b|, atol)``.

    Returns the iteration count, or -1 when ``maxiter`` is reached (``x`` then holds the last iterate).
    """
    n = np.uint64(b.shape[0])
    zero = np.uint64(0)
    r = np.empty(n)
    Ap = np.empty(n)
    z = np.empty(n)
    _matvec(ptr, idx, val, zero, zero, n, x, zero, Ap, zero, 0.0)
    for i in range(n):
        r[i] = b[i] - Ap[i]
    tol = max(rtol * np.sqrt(dot(b, b)), atol)
    if np.sqrt(dot(r, r)) <= tol:
        return 0
    vcycle(r, z, lv_n, a_ptr, a_idx, a_val, a_po, a_no, p_ptr, p_idx, p_val, p_po, p_no, q_ptr, q_idx, q_val,
           q_po, q_no, coarse_inv, dinv, vofs, wx, wb, wr)
    p = z.copy()
    rz = dot(r, z)
    for k in range(1, maxiter + 1):
        _matvec(ptr, idx, val, zero, zero, n, p, zero, Ap, zero, 0.0)
        alpha = rz / dot(p, Ap)
        if np.sqrt(_cg_update(x, r, p, Ap, alpha)) <= tol:
            return k
        vcycle(r, z, lv_n, a_ptr, a_idx, a_val, a_po, a_no, p_ptr, p_idx, p_val, p_po, p_no, q_ptr, q_idx, q_val,
               q_po, q_no, coarse_inv, dinv, vofs, wx, wb, wr)
        rz_new = dot(r, z)
        _cg_direction(p, z, rz_new / rz)
        rz = rz_new
    return -1


@njit(cache=True, parallel=True)
def _scale(out, d, v):
    """``out = d * v`` elementwise."""
    for k in prange(out.shape[0]):
        i = np.uint64(k)
        out[i] = d[i] * v[i]


@njit(cache=True)
def bicgstab(ptr, idx, val, b, x, inv_diag, rtol, maxiter):
    """Jacobi-preconditioned BiCGSTAB (Saad 2003, alg. 7.7) on CSR ``A x = b`` in place of ``x``.

    Stops at ``|r| <= rtol |b|``; returns the iteration count, or -1 on breakdown or when
    ``maxiter`` is reached.
    """
    n = np.uint64(b.shape[0])
    zero = np.uint64(0)
    r = np.empty(n)
    _matvec(ptr, idx, val, zero, zero, n, x, zero, r, zero, 0.0)
    for i in range(n):
        r[i] = b[i] - r[i]
    tol = rtol * np.sqrt(dot(b, b))
    if np.sqrt(dot(r, r)) <= tol:
        return 0
    rhat = r.copy()
    rho = 1.0
    alpha = 1.0
    omega = 1.0
    v = np.zeros(n)
    p = np.zeros(n)
    ph = np.empty(n)
    sh = np.empty(n)
    s = np.empty(n)
    t = np.empty(n)
    for k in range(1, maxiter + 1):
        rho_new = dot(rhat, r)
        if rho_new == 0.0 or omega == 0.0:
            return -1
        c = (rho_new / rho) * (alpha / omega)
        for i in range(n):
            p[i] = r[i] + c * (p[i] - omega * v[i])
        _scale(ph, inv_diag, p)
        _matvec(ptr, idx, val, zero, zero, n, ph, zero, v, zero, 0.0)
        alpha = rho_new / dot(rhat, v)
        for i in range(n):
            s[i] = r[i] - alpha * v[i]
        if np.sqrt(dot(s, s)) <= tol:
            for i in range(n):
                x[i] += alpha * ph[i]
            return k
        _scale(sh, inv_diag, s)
        _matvec(ptr, idx, val, zero, zero, n, sh, zero, t, zero, 0.0)
        tt = dot(t, t)
        omega = dot(t, s) / tt if tt > 0 else 0.0
        for i in range(n):
            x[i] += alpha * ph[i] + omega * sh[i]
            r[i] = s[i] - omega * t[i]
        if np.sqrt(dot(r, r)) <= tol:
            return k
        rho = rho_new
    return -1
