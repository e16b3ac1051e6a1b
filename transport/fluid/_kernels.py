"""Compiled loops of the fluid mesh (numba; arrays and scalars only)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def face_geometry(nodes, points, area, centroid):
    """Fill ``area`` (n, 3) and ``centroid`` (n, 3) of faces ``nodes`` (n, 4) (a triangle repeats its last node).

    Fan of triangles about the node mean: ``S = sum 1/2 (a - c) x (b - c)``, centroid the
    |S_t|-weighted mean of the triangle centroids.
    """
    for f in prange(nodes.shape[0]):
        nv = 3 if nodes[f, 3] == nodes[f, 2] else 4
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        for k in range(nv):
            c0 += points[nodes[f, k], 0]
            c1 += points[nodes[f, k], 1]
            c2 += points[nodes[f, k], 2]
        c0 /= nv
        c1 /= nv
        c2 /= nv
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        wt = 0.0
        for k in range(nv):
            i = nodes[f, k]
            j = nodes[f, (k + 1) % nv]
            a0 = points[i, 0] - c0
            a1 = points[i, 1] - c1
            a2 = points[i, 2] - c2
            b0 = points[j, 0] - c0
            b1 = points[j, 1] - c1
            b2 = points[j, 2] - c2
            t0 = 0.5 * (a1 * b2 - a2 * b1)
            t1 = 0.5 * (a2 * b0 - a0 * b2)
            t2 = 0.5 * (a0 * b1 - a1 * b0)
            m = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            s0 += t0
            s1 += t1
            s2 += t2
            w0 += m * (a0 + b0) / 3.0
            w1 += m * (a1 + b1) / 3.0
            w2 += m * (a2 + b2) / 3.0
            wt += m
        area[f, 0] = s0
        area[f, 1] = s1
        area[f, 2] = s2
        if wt > 0:
            w0 /= wt
            w1 /= wt
            w2 /= wt
        centroid[f, 0] = c0 + w0
        centroid[f, 1] = c1 + w1
        centroid[f, 2] = c2 + w2


@njit(cache=True, parallel=True)
def face_flux(own, nei, w, U, S, out):
    """``out[f] = (w U_P + (1 - w) U_N) . S_f`` over the internal faces: the flux of a linearly interpolated vector."""
    for f in prange(out.shape[0]):
        P = own[f]
        N = nei[f]
        a = w[f]
        out[f] = ((a * U[P, 0] + (1.0 - a) * U[N, 0]) * S[f, 0] + (a * U[P, 1] + (1.0 - a) * U[N, 1]) * S[f, 1]
                  + (a * U[P, 2] + (1.0 - a) * U[N, 2]) * S[f, 2])


@njit(cache=True)
def net_outflow(own, nei, v, out):
    """``out[c] = sum of v over faces owned by c - sum over faces whose neighbour is c``; ``v`` (ni, k), ``out`` (n, k).

    One serial pass in face order (a threaded scatter would race on shared cells).
    """
    out[:] = 0.0
    for f in range(v.shape[0]):
        P = own[f]
        N = nei[f]
        for c in range(v.shape[1]):
            out[P, c] += v[f, c]
            out[N, c] -= v[f, c]


@njit(cache=True)
def linear_upwind_correction(own, nei, flux, r_own, r_nei, G, b):
    """Deferred correction of upwind to linear-upwind convection, subtracted from ``b`` (n, 3) in place.

    Face value ``U_up + (x_f - x_up) . grad U_up`` with ``up`` the upwind cell; the correction
    ``F (x_f - x_up) . G_up`` leaves the owner and enters the neighbour. ``r_own`` / ``r_nei`` (ni, 3)
    are ``x_f - x_P`` and ``x_f - x_N``; ``G`` (n, 3, 3) with ``G[c, i, j] = dU_j / dx_i``.
    """
    for f in range(flux.shape[0]):
        F = flux[f]
        if F >= 0.0:
            up = own[f]
            r0, r1, r2 = r_own[f, 0], r_own[f, 1], r_own[f, 2]
        else:
            up = nei[f]
            r0, r1, r2 = r_nei[f, 0], r_nei[f, 1], r_nei[f, 2]
        P = own[f]
        N = nei[f]
        for c in range(3):
            q = F * (r0 * G[up, 0, c] + r1 * G[up, 1, c] + r2 * G[up, 2, c])
            b[P, c] -= q
            b[N, c] += q
