"""The gap model's per-cell coupling of free spheres in three passes over arrays (numba; only ``@njit`` code).

What ``Simulation.couple`` does through the fluid interface for the gap model with ``spread = "cell"``
(each grain in its nearest mid-surface cell), fused (the public wrapper is ``GapModel.cell_exchange``)::

    1. locate (prange over grains)   cell <- nearest centre: the hint cell c if the grain lies inside the ball
                                     of radius g_c / 2 about x_c (g_c the distance to c's nearest neighbour
                                     centre: no other centre can be nearer); else, inside the ball of radius
                                     g_c, the nearest of the centres within 2 g_c of x_c (every centre at
                                     least as near as x_c lies among them); else the ring search of the bin
                                     grid (``coupling.centres``). Ties go to the lower index, as in the ring search.
                                     y_hat <- (x - x_c) . n_c - offset
    2. void fraction (serial)        solid_c <- sum of V_p (numpy's 4/3 pi r³) over grains in grain order ;
                                     alpha_c <- clip(1 - solid_c / V_c, floor, 1)
    3. drag (prange over grains)     u_f <- parabolic profile of U_c at y_hat ; K <- Di Felice (alpha_c, |u_f - u_p|)
                                     exchange_p <- K (u_f - u_p) ; force_p <- exchange_p - rho_f V_p g (buoyancy)
    4. momentum source (serial)      f_c <- -sum over grains in grain order of exchange_p

The sums (2, 4) run in grain order, as ``numpy.bincount`` does, one writer per cell: the same numbers at
any thread count (STYLE.md principle 3). The prange passes write only their own grain's slots.
"""

from __future__ import annotations

import math

from numba import njit, prange

from ..coupling.drag import k_di_felice
from ..coupling.centres import _near_hint, _ring_nearest


@njit(parallel=True, cache=True)
def locate_cells(p, hint, c, gap2, near_start, near, lo, h, dims, start, order, normal, mid_offset,
                 cell_out, yhat_out):
    """Nearest centre ``cell_out`` (n,) and signed distance from the mid-surface ``yhat_out`` (n,) [m].

    ``gap2`` (k,): the squared distance from each centre to its nearest neighbour, shrunk a hair (rounding on
    the safe side); ``near_start``/``near``: CSR lists of the centres within twice that distance of each."""
    for q in prange(p.shape[0]):
        x, y, z = p[q, 0], p[q, 1], p[q, 2]
        m = _near_hint(x, y, z, hint[q], c, gap2, near_start, near)
        if m < 0:
            m = _ring_nearest(x, y, z, c, lo, h, dims, start, order)
        cell_out[q] = m
        # summed in the order numpy's einsum("ij,ij->i") sums three terms, (0 + 2) + 1: the same bits as before
        yhat_out[q] = (((x - c[m, 0]) * normal[m, 0] + (z - c[m, 2]) * normal[m, 2])
                       + (y - c[m, 1]) * normal[m, 1]) - mid_offset[m]


@njit(cache=True)
def cell_void_fraction(cell, volume, cell_volume, floor, solid, alpha_out):
    """``solid`` (k,) [m³] <- the grains' volumes ``volume`` (n,) [m³] summed per cell in grain order;
    ``alpha_out`` (k,) <- clip(1 - solid / V, floor, 1)."""
    solid[:] = 0.0
    for q in range(cell.shape[0]):
        solid[cell[q]] += volume[q]
    for i in range(solid.shape[0]):
        a = 1.0 - solid[i] / cell_volume[i]
        alpha_out[i] = min(max(a, floor), 1.0)


@njit(parallel=True, cache=True)
def cell_drag(cell, y_hat, u_mean, aperture, alpha, u_p, radius, volume, rho_f, mu_f, gravity, k_out, exchange_out,
              force_out):
    """Di Felice ``K`` (n,) [kg/s] at the grain's cell void fraction and the parabolic profile's velocity, the
    exchange ``K (u_f - u_p)`` (n, 3) [N], and the force on the grain with buoyancy,
    ``exchange - rho_f V_p g`` (n, 3) [N] (``gravity`` (3,) [m/s²])."""
    for q in prange(cell.shape[0]):
        m = cell[q]
        t = 2.0 * y_hat[q] / aperture[m]
        s = 1.5 * max(1.0 - t * t, 0.0)
        u0 = u_mean[m, 0] * s - u_p[q, 0]
        u1 = u_mean[m, 1] * s - u_p[q, 1]
        u2 = u_mean[m, 2] * s - u_p[q, 2]
        slip = math.sqrt(u0 ** 2 + u1 ** 2 + u2 ** 2)
        k = k_di_felice(2.0 * radius[q], alpha[m], slip, rho_f, mu_f)
        k_out[q] = k
        exchange_out[q, 0] = k * u0
        exchange_out[q, 1] = k * u1
        exchange_out[q, 2] = k * u2
        b = rho_f * volume[q]
        force_out[q, 0] = k * u0 - b * gravity[0]
        force_out[q, 1] = k * u1 - b * gravity[1]
        force_out[q, 2] = k * u2 - b * gravity[2]


@njit(cache=True)
def cell_source(cell, exchange, out):
    """``out`` (k, 3) [N] <- minus the exchange of the grains of each cell, summed in grain order."""
    out[:] = 0.0
    for q in range(cell.shape[0]):
        m = cell[q]
        out[m, 0] += -exchange[q, 0]
        out[m, 1] += -exchange[q, 1]
        out[m, 2] += -exchange[q, 2]
