"""The 3-D model's kernel coupling of free spheres in passes over arrays (numba; only ``@njit`` code).

What ``Simulation.couple`` and ``apply_fluid_forces`` do through the fluid interface for the volume model
(``W`` the kernel matrix of ``transport.coupling.exchange``, CSR rows ``ptr``/``cols``/``w``), fused (the
public wrapper is ``VolumeModel.kernel_exchange``)::

    1. transpose (blocks of grains)  W.T as CSR: each cell's entries in grain order (a stable counting sort;
                                     the blocks are fixed, not the threads, so the layout is the same at
                                     any thread count)
    2. void fraction (prange, cells) solid_c <- sum_p W[p, c] V_p in grain order (V_p by numpy, whose
                                     ``r ** 3`` differs from libm's ``pow`` in the last bit for some r) ; alpha_c <- clip(1 - solid_c / V_c, floor, 1)
    3. drag (prange, grains)         alpha_p <- min(W alpha, 1) ; u_f <- W U ; K <- Di Felice (alpha_p, |u_f - u_p|)
    4. source (prange, cells)        K_imp,c <- (sum_p W[p, c] K_p) / V_c ; S_exp,c <- (sum_p W[p, c] K_p u_p) / V_c
    5. forces (prange, grains)       after the fluid step: exchange_p <- K_p (W U - u_p) ;
                                     force_p <- exchange_p - rho_f V_p g (buoyancy)

Each sum runs in the order scipy's ``csr_matvec`` (``W @ x``: a row's entries in turn) or ``csc_matvec``
(``W.T @ x``: a cell's grains in grain order) takes it, from 0, so the numbers are those of the general
path's sparse products to the bit. Every prange pass writes only its own grain's or cell's slots
(STYLE.md principle 3).
"""

from __future__ import annotations

import math

from numba import njit, prange

from .drag import k_di_felice

TRANSPOSE_BLOCKS = 16  # grain blocks of the counting sort (fixed: the layout does not depend on the threads)


@njit(parallel=True, cache=True)
def transpose_rows(ptr, cols, w, n_cells, counts, tptr, tgrain, tw):
    """``W.T`` as CSR (``tptr`` (k + 1,), ``tgrain``/``tw`` (nnz,)): each cell's grains in grain order.

    ``counts`` (b, k) int64 scratch, ``b`` the number of grain blocks (each block's entries per cell)."""
    n = ptr.shape[0] - 1
    nb = counts.shape[0]
    for b in prange(nb):
        for c in range(n_cells):
            counts[b, c] = 0
        for p in range(b * n // nb, (b + 1) * n // nb):
            for e in range(ptr[p], ptr[p + 1]):
                counts[b, cols[e]] += 1
    tptr[0] = 0
    off = 0
    for c in range(n_cells):  # block b's first slot in cell c: the cell's start plus the blocks before b
        for b in range(nb):
            m = counts[b, c]
            counts[b, c] = off
            off += m
        tptr[c + 1] = off
    for b in prange(nb):
        for p in range(b * n // nb, (b + 1) * n // nb):
            for e in range(ptr[p], ptr[p + 1]):
                c = cols[e]
                s = counts[b, c]
                tgrain[s] = p
                tw[s] = w[e]
                counts[b, c] = s + 1


@njit(parallel=True, cache=True)
def kernel_void_fraction(tptr, tgrain, tw, volume, cell_volume, floor, alpha_out):
    """``alpha_out`` (k,) <- clip(1 - (W.T V_p) / V, floor, 1), each cell's sum in grain order (``volume`` (n,)
    [m³], the grains')."""
    for c in prange(cell_volume.shape[0]):
        s = 0.0
        for e in range(tptr[c], tptr[c + 1]):
            s += tw[e] * volume[tgrain[e]]
        a = 1.0 - s / cell_volume[c]
        alpha_out[c] = min(max(a, floor), 1.0)


@njit(parallel=True, cache=True)
def kernel_drag(ptr, cols, w, alpha, u, u_p, radius, rho_f, mu_f, k_out, ku_out):
    """Di Felice ``K`` (n,) [kg/s] at the kernel means ``min(W alpha, 1)`` and ``W U`` (``u`` (k, 3) [m/s]), and
    ``ku_out`` (n, 3) = ``K u_p`` [N] (the explicit part of the fluid's source)."""
    for q in prange(ptr.shape[0] - 1):
        a = 0.0
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for e in range(ptr[q], ptr[q + 1]):
            c = cols[e]
            we = w[e]
            a += we * alpha[c]
            u0 += we * u[c, 0]
            u1 += we * u[c, 1]
            u2 += we * u[c, 2]
        a = min(a, 1.0)
        r0 = u0 - u_p[q, 0]
        r1 = u1 - u_p[q, 1]
        r2 = u2 - u_p[q, 2]
        slip = math.sqrt(r0 ** 2 + r1 ** 2 + r2 ** 2)
        k = k_di_felice(2.0 * radius[q], a, slip, rho_f, mu_f)
        k_out[q] = k
        ku_out[q, 0] = k * u_p[q, 0]  # the general path's ``K u_p - other``: x - 0.0 is x, bit for bit
        ku_out[q, 1] = k * u_p[q, 1]
        ku_out[q, 2] = k * u_p[q, 2]


@njit(parallel=True, cache=True)
def kernel_source(tptr, tgrain, tw, k, ku, cell_volume, implicit_out, explicit_out):
    """``implicit_out`` (k_cells,) [kg/(m³ s)] <- ``(W.T K) / V``; ``explicit_out`` (k_cells, 3) [N/m³] <-
    ``(W.T K u_p) / V``; each cell's sums in grain order."""
    for c in prange(cell_volume.shape[0]):
        s = 0.0
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for e in range(tptr[c], tptr[c + 1]):
            p = tgrain[e]
            we = tw[e]
            s += we * k[p]
            s0 += we * ku[p, 0]
            s1 += we * ku[p, 1]
            s2 += we * ku[p, 2]
        v = cell_volume[c]
        implicit_out[c] = s / v
        explicit_out[c, 0] = s0 / v
        explicit_out[c, 1] = s1 / v
        explicit_out[c, 2] = s2 / v


@njit(parallel=True, cache=True)
def kernel_forces(ptr, cols, w, u, u_p, k, volume, rho_f, gravity, exchange_out, force_out):
    """The drag ``K (W U - u_p)`` (n, 3) [N] on the grains at the fluid's velocity ``u`` (k, 3) [m/s], and the
    force with buoyancy ``exchange - rho_f V_p g`` (n, 3) [N] (``gravity`` (3,) [m/s²])."""
    for q in prange(ptr.shape[0] - 1):
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for e in range(ptr[q], ptr[q + 1]):
            c = cols[e]
            we = w[e]
            u0 += we * u[c, 0]
            u1 += we * u[c, 1]
            u2 += we * u[c, 2]
        kq = k[q]
        x0 = kq * (u0 - u_p[q, 0])
        x1 = kq * (u1 - u_p[q, 1])
        x2 = kq * (u2 - u_p[q, 2])
        exchange_out[q, 0] = x0
        exchange_out[q, 1] = x1
        exchange_out[q, 2] = x2
        b = rho_f * volume[q]
        force_out[q, 0] = x0 - b * gravity[0]
        force_out[q, 1] = x1 - b * gravity[1]
        force_out[q, 2] = x2 - b * gravity[2]
