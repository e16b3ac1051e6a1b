"""Locate points in cells and sample cell fields there (the fluid side of the coupling interface)."""

from __future__ import annotations

import numpy as np

from .mesh import FVMesh

__all__ = ["Locator", "sample_cells"]


class Locator:
    """Find the cell that holds each point.

    Candidates are the ``k`` cells with the nearest centroids (a k-d tree); a
    candidate holds the point when the point lies on the inner side of every
    face plane of the cell, ``sign_f (x - x_f) . S_f <= tol |S_f| h`` with ``h``
    the cell size (exact for convex cells with planar faces; a warped face is
    taken as its mean plane). Points in no candidate get -1.

    Parameters
    ----------
    mesh : FVMesh
    k : int
        Candidates per point (default 12).
    tol : float
        Relative tolerance of the half-space test (default 1e-9).
    """

    def __init__(self, mesh: FVMesh, *, k: int = 12, tol: float = 1e-9):
        from scipy.spatial import cKDTree

        if int(k) != k or k < 1:
            raise ValueError(f"k = {k!r} must be an integer >= 1")
        self.mesh = mesh
        self.k = int(min(k, mesh.n_cells))
        self.tol = float(tol)
        self.tree = cKDTree(mesh.cell_centre)
        start, faces, sign = mesh.cell_faces
        counts = np.diff(start)
        width = int(counts.max())
        self.faces = np.zeros((mesh.n_cells, width), dtype=np.int64)
        self.sign = np.zeros((mesh.n_cells, width))
        col = np.arange(len(faces)) - np.repeat(start[:-1], counts)
        row = np.repeat(np.arange(mesh.n_cells), counts)
        self.faces[row, col] = faces
        self.sign[row, col] = sign
        self.size = np.cbrt(mesh.cell_volume)

    def inside(self, cells: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(m,) bool: is ``points[i]`` inside cell ``cells[i]``."""
        f = self.faces[cells]
        s = self.sign[cells]
        m = self.mesh
        r = points[:, None, :] - m.face_centre[f]
        val = s * np.einsum("mfk,mfk->mf", r, m.face_area[f])
        lim = self.tol * m.face_mag[f] * self.size[cells][:, None]
        return np.all(val <= lim, axis=1)

    def __call__(self, points) -> np.ndarray:
        """(m,) int64 cell index of each point (m, 3) [m]; -1 outside the mesh."""
        x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        _, cand = self.tree.query(x, k=self.k)
        cand = cand.reshape(len(x), -1)
        out = np.full(len(x), -1, dtype=np.int64)
        todo = np.arange(len(x))
        for j in range(cand.shape[1]):
            if len(todo) == 0:
                break
            c = cand[todo, j]
            hit = self.inside(c, x[todo])
            out[todo[hit]] = c[hit]
            todo = todo[~hit]
        return out


def sample_cells(mesh: FVMesh, cell, x, U, grad_U, grad_p, alpha) -> dict:
    """Cell fields at points ``x`` (m, 3) held by ``cell`` (m,) (-1: outside, NaN out).

    ``U`` is reconstructed linearly, ``U_P + (x - x_P) . grad U_P``; ``grad_p``, the vorticity
    ``curl U`` and ``alpha`` are the holding cell's values. ``grad_U[c, i, j] = dU_j/dx_i``.
    """
    ok = cell >= 0
    c = cell[ok]
    out_U = np.full((len(x), 3), np.nan)
    out_U[ok] = U[c] + np.einsum("mi,mij->mj", x[ok] - mesh.cell_centre[c], grad_U[c])
    gp = np.full((len(x), 3), np.nan)
    gp[ok] = grad_p[c]
    G = grad_U[c]
    w = np.full((len(x), 3), np.nan)
    w[ok] = np.column_stack([G[:, 1, 2] - G[:, 2, 1], G[:, 2, 0] - G[:, 0, 2], G[:, 0, 1] - G[:, 1, 0]])
    a = np.full(len(x), np.nan)
    a[ok] = alpha[c]
    return {"cell": cell, "U": out_U, "grad_p": gp, "vorticity": w, "alpha": a}
