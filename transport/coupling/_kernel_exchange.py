"""The 3-D model's kernel coupling of free spheres in passes over arrays (numba; only ``@njit`` code).

What ``Simulation.couple`` and ``apply_fluid_forces`` do through the fluid interface for the volume model
(``W`` the kernel matrix of ``transport.coupling.exchange``), fused (the public wrapper is
``VolumeModel.kernel_exchange``). Row ``p`` of ``W`` is ``cols``/``w[start[p]:start[p] + used[p]]`` (the rows
as ``_kernel_rows`` fills them, not packed)::

    1. void fraction (cell ranges)   solid_c <- sum_p W[p, c] V_p in grain order ;
                                     alpha_c <- clip(1 - solid_c / V_c, floor, 1)
    2. drag (prange over grains)     alpha_p <- min(W alpha, 1) ; u_f <- W U ; K <- Di Felice (alpha_p, |u_f - u_p|)
    3. source (cell ranges)          K_imp,c <- (sum_p W[p, c] K_p) / V_c ; S_exp,c <- (sum_p W[p, c] K_p u_p) / V_c
    4. forces (prange over grains)   after the fluid step: exchange_p <- K_p (W U - u_p) ;
                                     force_p <- exchange_p - rho_f V_p g (buoyancy)

Each sum runs in the order scipy's ``csr_matvec`` (``W @ x``: a row's entries in turn) or ``csc_matvec``
(``W.T @ x``: grain by grain, each adding into its cells) takes it, from 0, so the numbers are those of the
general path's sparse products to the bit. The per-cell sums (1, 3) give each thread a range of cells, which
it sums grain by grain over every row (one writer per cell: the same numbers for any ranges, so at any
thread count); the passes over grains write only their own grain's slots (STYLE.md principle 3).
"""

from __future__ import annotations

import math

from numba import njit, prange

from .drag import k_di_felice


@njit(parallel=True, cache=True)
def kernel_void_fraction(start, used, cols, w, volume, cell_volume, floor, n_parts, solid, alpha_out):
    """``solid`` (k,) [m³] <- ``W.T V_p`` (``volume`` (n,) [m³], the grains'), summed grain by grain; ``alpha_out``
    (k,) <- clip(1 - solid / V, floor, 1). The cells in ``n_parts`` ranges, one writer each (any number of
    ranges gives the same bits: each cell's sum runs grain by grain)."""
    kc = cell_volume.shape[0]
    for r in prange(n_parts):
        c0, c1 = r * kc // n_parts, (r + 1) * kc // n_parts
        for c in range(c0, c1):
            solid[c] = 0.0
        for p in range(used.shape[0]):
            v = volume[p]
            for e in range(start[p], start[p] + used[p]):
                c = cols[e]
                if c0 <= c < c1:
                    solid[c] += w[e] * v
        for c in range(c0, c1):
            a = 1.0 - solid[c] / cell_volume[c]
            alpha_out[c] = min(max(a, floor), 1.0)


@njit(parallel=True, cache=True)
def kernel_drag(start, used, cols, w, alpha, u, u_p, radius, rho_f, mu_f, k_out, ku_out):
    """Di Felice ``K`` (n,) [kg/s] at the kernel means ``min(W alpha, 1)`` and ``W U`` (``u`` (k, 3) [m/s]), and
    ``ku_out`` (n, 3) = ``K u_p`` [N] (the explicit part of the fluid's source)."""
    for q in prange(used.shape[0]):
        a = 0.0
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for e in range(start[q], start[q] + used[q]):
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
def kernel_source(start, used, cols, w, k, ku, cell_volume, n_parts, implicit_out, explicit_out):
    """``implicit_out`` (k_cells,) [kg/(m³ s)] <- ``(W.T K) / V``; ``explicit_out`` (k_cells, 3) [N/m³] <-
    ``(W.T K u_p) / V``; the sums grain by grain, the cells in ``n_parts`` ranges as in
    :func:`kernel_void_fraction`."""
    kc = cell_volume.shape[0]
    for r in prange(n_parts):
        c0, c1 = r * kc // n_parts, (r + 1) * kc // n_parts
        for c in range(c0, c1):
            implicit_out[c] = 0.0
            explicit_out[c, 0] = 0.0
            explicit_out[c, 1] = 0.0
            explicit_out[c, 2] = 0.0
        for p in range(used.shape[0]):
            for e in range(start[p], start[p] + used[p]):
                c = cols[e]
                if c0 <= c < c1:
                    we = w[e]
                    implicit_out[c] += we * k[p]
                    explicit_out[c, 0] += we * ku[p, 0]
                    explicit_out[c, 1] += we * ku[p, 1]
                    explicit_out[c, 2] += we * ku[p, 2]
        for c in range(c0, c1):
            v = cell_volume[c]
            implicit_out[c] = implicit_out[c] / v
            explicit_out[c, 0] = explicit_out[c, 0] / v
            explicit_out[c, 1] = explicit_out[c, 1] / v
            explicit_out[c, 2] = explicit_out[c, 2] / v


@njit(cache=True, inline="always")
def _row_sum3(first, count, cols, w, field):
    """One grain's row of ``W field`` over the first three columns of a cell field: ``sum_e w_e field[c_e]``, the
    entries in row order (scipy's CSR product's order, to the bit)."""
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    for e in range(first, first + count):
        c = cols[e]
        we = w[e]
        f0 += we * field[c, 0]
        f1 += we * field[c, 1]
        f2 += we * field[c, 2]
    return f0, f1, f2


@njit(parallel=True, cache=True)
def kernel_forces(start, used, cols, w, u, u_p, k, volume, rho_f, gravity, exchange_out, force_out):
    """The drag ``K (W U - u_p)`` (n, 3) [N] on the grains at the fluid's velocity ``u`` (k, 3) [m/s], and the
    force with buoyancy ``exchange - rho_f V_p g`` (n, 3) [N] (``gravity`` (3,) [m/s²])."""
    for q in prange(used.shape[0]):
        u0, u1, u2 = _row_sum3(start[q], used[q], cols, w, u)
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


@njit(parallel=True, cache=True)
def kernel_gather(start, used, cols, w, field, out):
    """``out`` (n, 3) <- ``W field`` of a cell field (k, 3) (or wider: its first three columns), each grain's sum
    over its row as :func:`kernel_forces` gathers ``u`` (:func:`_row_sum3`)."""
    for q in prange(used.shape[0]):
        out[q, 0], out[q, 1], out[q, 2] = _row_sum3(start[q], used[q], cols, w, field)
