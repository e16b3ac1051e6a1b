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
