"""Discrete operators on an :class:`~transport.fluid.mesh.FVMesh`: gradients, interpolation, sparse patterns.

Everything here maps arrays to arrays; the operators are sparse matrices built
once per mesh, so a gradient is two sparse products.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mesh import FVMesh

__all__ = ["LeastSquaresGradient", "interpolate", "FacePattern"]


class LeastSquaresGradient:
    """Weighted least-squares cell gradient, exact for linear fields on any cell shape.

    ``grad_P = M_P^-1 sum_f w_f d_f (phi_f' - phi_P)`` with ``d_f`` the vector
    from ``P`` to the neighbour centroid (internal faces) or to the boundary
    face centroid, ``w_f = 1 / |d_f|^2`` and ``M_P = sum_f w_f d_f d_f^T``
    (Moukalled et al. 2016, sec. 9.3). Boundary values come in per field;
    ``include`` (n_boundary_faces,) bool leaves boundary faces out of the stencil:
    a zero-gradient face is better left out than given the cell value, which on a
    skewed cell (the face centre offset along the wall) would pull the tangential
    gradient toward zero. Where the stencil spans fewer than three directions, the
    pseudo-inverse gives the gradient in the directions it spans.

    Call with ``phi`` (n_cells,) or (n_cells, m) and boundary values
    (n_boundary_faces,) or (n_boundary_faces, m); returns (n_cells, 3) or
    (n_cells, 3, m) [unit of phi / m], axis 1 the derivative direction.
    """

    def __init__(self, mesh: FVMesh, include=None):
        n, ni, nf = mesh.n_cells, mesh.n_internal_faces, mesh.n_faces
        d = mesh.delta
        w = 1.0 / np.einsum("ij,ij->i", d, d)
        if include is not None:  # boundary faces left out of the stencil (zero-gradient faces)
            include = np.asarray(include, dtype=bool)
            if include.shape != (nf - ni,):
                raise ValueError(f"include must have shape ({nf - ni},), got {include.shape}")
            w[ni:][~include] = 0.0
        own, nei = mesh.owner, mesh.neighbour
        M = np.zeros((n, 3, 3))
        outer = w[:, None, None] * d[:, :, None] * d[:, None, :]
        for a in range(3):
            for b in range(3):
                M[:, a, b] = np.bincount(own, outer[:, a, b], minlength=n) + np.bincount(
                    nei, outer[:ni, a, b], minlength=n)
        Minv = np.linalg.pinv(M)
        c_own = np.einsum("fab,fb->fa", Minv[own], w[:, None] * d)        # (nf, 3)
        c_nei = np.einsum("fab,fb->fa", Minv[nei], w[:ni, None] * d[:ni])  # (ni, 3)
        rows, cols, vals = [], [], []
        k3 = np.arange(3)
        # internal: grad_P += c_own (phi_N - phi_P); grad_N += c_nei (phi_N - phi_P)
        for cell, coef in ((own[:ni], c_own[:ni]), (nei, c_nei)):
            r = (3 * cell[:, None] + k3).ravel()
            rows += [r, r]
            cols += [np.repeat(nei, 3), np.repeat(own[:ni], 3)]
            vals += [coef.ravel(), -coef.ravel()]
        # boundary: grad_P += c_own (phi_b - phi_P)
        ob = own[ni:]
        r = (3 * ob[:, None] + k3).ravel()
        rows.append(r)
        cols.append(np.repeat(ob, 3))
        vals.append(-c_own[ni:].ravel())
        self.cells = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                   shape=(3 * n, n))
        self.boundary = sp.csr_matrix((c_own[ni:].ravel(), (r, np.repeat(np.arange(nf - ni), 3))),
                                      shape=(3 * n, nf - ni))
        self.n = n

    def __call__(self, phi: np.ndarray, phi_boundary: np.ndarray) -> np.ndarray:
        g = self.cells @ phi + self.boundary @ phi_boundary
        return g.reshape((self.n, 3) + phi.shape[1:])


def interpolate(mesh: FVMesh, phi: np.ndarray) -> np.ndarray:
    """Linear interpolation of a cell field to the internal faces: ``w phi_P + (1 - w) phi_N``."""
    if phi.ndim <= 2:
        return mesh.interpolation_matrix @ phi
    shape = phi.shape
    return (mesh.interpolation_matrix @ phi.reshape(shape[0], -1)).reshape((-1,) + shape[1:])


class FacePattern:
    """CSR pattern of a cell-to-cell matrix with one entry per internal face side.

    :meth:`matrix` fills it from a diagonal (n,) and the off-diagonal
    coefficients ``upper`` (row owner, column neighbour) and ``lower`` (row
    neighbour, column owner), both (n_internal_faces,), without re-sorting.
    """

    def __init__(self, mesh: FVMesh):
        n, ni = mesh.n_cells, mesh.n_internal_faces
        own, nei = mesh.owner[:ni], mesh.neighbour
        rows = np.concatenate([np.arange(n), own, nei])
        cols = np.concatenate([np.arange(n), nei, own])
        tag = np.arange(len(rows), dtype=np.float64) + 1.0
        a = sp.coo_matrix((tag, (rows, cols)), shape=(n, n)).tocsr()
        a.sum_duplicates()
        self.unique = a.nnz == len(rows)
        self.rows, self.cols, self.n = rows, cols, n
        if self.unique:
            self.perm = (a.data - 1.0).astype(np.int64)
            self.indptr, self.indices = a.indptr, a.indices

    def matrix(self, diag: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> sp.csr_matrix:
        data = np.concatenate([diag, upper, lower])
        if not self.unique:  # two faces between the same cells: let scipy sum them
            return sp.csr_matrix((data, (self.rows, self.cols)), shape=(self.n, self.n))
        return sp.csr_matrix((data[self.perm], self.indices, self.indptr), shape=(self.n, self.n))
