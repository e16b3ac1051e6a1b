"""The diffusion kernel: grains into their cells, the cell fields smoothed by diffusion on the mesh.

Sun & Xiao (2015, Int. J. Multiphase Flow 72, 233, "Diffusion-based coarse graining in hybrid
continuum-discrete solvers"; Capecelatro & Desjardins 2013, J. Comput. Phys. 238, 1): each grain
deposits its value into its own cell (the model's located cell: the nearest cell centre), and the cell
field is then smoothed by the diffusion equation ``d phi / dt = D lap phi`` run for a "time" ``T`` with
zero flux through every boundary. In free space that is the convolution with a Gaussian of variance
``2 D T`` per axis, so ``2 D T = sigma²`` (D = 1 m²/s, ``T = sigma² / 2`` [s]) makes it comparable with
the Gaussian kernel of ``exchange.py`` of the same ``sigma``.

Discretely, in volume-weighted form: ``M = diag(V_c)`` and ``A`` the two-point-flux graph Laplacian of
the internal faces, ``(A phi)_c = sum_f w_f (phi_c - phi_N)``, ``w_f = |S_f| / |x_N - x_P|`` [m]
(symmetric, ``A 1 = 0``). An explicit sweep of pseudo-time ``delta``::

    S_1 = I - delta M^-1 A            (an intensive field: phi' = S_1 phi)
    S   = S_1^m,  m delta = T         (m sweeps)

``S`` is M-self-adjoint (``M S = S^T M``), keeps a uniform field (``S 1 = 1``) and, for ``delta`` under the
positivity bound ``delta_+ = min_c V_c / sum_f w_f`` (the diagonal ``1 - delta sum_f w_f / V_c >= 0``), maps
non-negative fields to non-negative fields. The sweeps take ``delta <= 3/4 delta_+`` (``SAFETY``): every
sweep's diagonal is then at least 1/4, and on a uniform mesh the sweep's symbol
``1 - 4 (delta / h²) sum_i sin²(k_i h / 2)`` lies in ``[1 - 2 SAFETY, 1] = [-1/2, 1]``, so the cell-to-cell
mode is halved each sweep. At ``delta_+`` itself (symbol -1) that mode is not damped at all and a point
deposit alternates cell to cell (L1 distance 1.0 from the Gaussian on a uniform box, against 0.028 at 3/4
and at 1/2, which takes 1.5 times the sweeps). ``m = ceil(T / (SAFETY delta_+))``, ``delta = T / m``.

The coupling's two directions, with ``P`` (n, k) the grains' cells (``P[p, c_p] = 1``)::

    gather (cells -> grain, intensive):   phi_p = (S phi)_{c_p}          W = P S
    spread (grain -> cells, extensive):   q = M S M^-1 P^T v = W^T v       (M-self-adjointness: S^T = M S M^-1)

so the spread is exactly the transpose of the gather, as the Gaussian kernel's ``W.T`` of its ``W``: the
coupling's momentum balance holds to rounding, and ``1^T W^T v = (S 1)^T_{c} v = 1^T v`` conserves the sums
(``A`` symmetric with zero row sums: each face's flux leaves one cell and enters the other). One routine,
:meth:`DiffusionKernel.smooth`, serves both: the spread converts to an intensive field, smooths, and
multiplies back. Zero flux at every boundary (only internal faces carry flux): a uniform solid fraction
stays uniform at walls, which the Gaussian needed the cell factors of ``exchange.kernel_balance`` for.

Second moment on a uniform hexahedral mesh (spacing h, the deposit more than m cells from every wall): a
sweep convolves the field with the 7-point stencil (centre ``1 - 6 lam``, each neighbour ``lam = delta /
h²``), of mass 1, mean 0 and second moment ``2 lam h² = 2 delta`` per axis; variances add under
convolution, so m sweeps give ``2 m delta = 2 T = sigma²`` exactly (the support reaches m cells, so the
walls are never felt).
"""

from __future__ import annotations

import math

import numpy as np

from ..dem.engine import threads_for
from . import _diffusion_kernels as _dk

__all__ = ["DiffusionKernel", "DiffusionWeights", "SAFETY", "anisotropic_weights"]

SAFETY = 0.75
"""The sweeps' pseudo-time step as a fraction of the positivity bound ``min_c V_c / sum_f w_f``."""


class DiffusionKernel:
    """The smoothing operator ``S = (I - delta M^-1 A)^m`` of a mesh (module docstring).

    Parameters
    ----------
    cell_volume : (k,) float64 [m³], > 0
    owner, neighbour : (n_f,) int, the two cells of each internal face
    weight : (n_f,) float64 [m], > 0, the face weights ``|S_f| / |x_N - x_P|``
    sigma : float [m], > 0, the width: diffusion for ``T = sigma² / 2`` at unit diffusivity

    Attributes: ``n_sweeps`` (m), ``step`` (delta [m²]), ``bound`` (delta_+ [m²]), ``time`` (T [m²]).
    """

    def __init__(self, cell_volume, owner, neighbour, weight, sigma: float):
        if not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma = {sigma!r} must be a finite number > 0 [m]")
        vol = np.ascontiguousarray(cell_volume, dtype=np.float64)
        own = np.asarray(owner, dtype=np.int64).reshape(-1)
        nb = np.asarray(neighbour, dtype=np.int64).reshape(-1)
        w = np.asarray(weight, dtype=np.float64).reshape(-1)
        k = len(vol)
        if k == 0 or not np.all(vol > 0):
            raise ValueError("cell_volume must be a non-empty array of volumes > 0 [m³]")
        if not (own.shape == nb.shape == w.shape):
            raise ValueError(f"owner, neighbour and weight must have one shape, got {own.shape}, {nb.shape}, "
                             f"{w.shape}")
        if len(w) and (own.min() < 0 or nb.min() < 0 or max(own.max(), nb.max()) >= k):
            raise ValueError(f"owner and neighbour must index the {k} cells")
        if not np.all(np.isfinite(w) & (w > 0)):
            raise ValueError("weight must be finite and > 0 [m]")
        self.sigma = float(sigma)
        self.cell_volume = vol
        self.n_cells = k
        self.time = 0.5 * self.sigma**2
        total = np.bincount(own, w, minlength=k) + np.bincount(nb, w, minlength=k)
        linked = total > 0
        self.bound = float(np.min(vol[linked] / total[linked])) if linked.any() else math.inf
        # (a ratio that is an integer but for rounding takes that many sweeps, not one more)
        self.n_sweeps = 1 if not linked.any() else max(1, math.ceil(self.time / (SAFETY * self.bound) * (1 - 1e-12)))
        self.step = self.time / self.n_sweeps
        # each cell's faces, in face order: (neighbour, delta w_f / V_c)
        cells = np.concatenate([own, nb])
        other = np.concatenate([nb, own])
        face = np.concatenate([np.arange(len(w)), np.arange(len(w))])
        order = np.lexsort((face, cells))
        self.nb_start = np.zeros(k + 1, np.int64)
        np.cumsum(np.bincount(cells, minlength=k), out=self.nb_start[1:])
        self.nb_cell = np.ascontiguousarray(other[order])
        self.nb_coef = np.ascontiguousarray(self.step * np.concatenate([w, w])[order] / vol[cells[order]])

    @classmethod
    def from_mesh(cls, mesh, sigma: float) -> "DiffusionKernel":
        """The kernel of an ``FVMesh``: its internal faces, ``w_f = |S_f| / |x_N - x_P|``."""
        ni = mesh.n_internal_faces
        d = mesh.delta[:ni]
        return cls(mesh.cell_volume, mesh.owner[:ni], mesh.neighbour, mesh.face_mag[:ni] / np.sqrt(np.einsum(
            "ij,ij->i", d, d)), sigma)

    def smooth(self, phi) -> np.ndarray:
        """``S phi`` of an intensive cell field ``phi`` (k,) or (k, m); a new array of the same shape."""
        f = np.array(phi, dtype=np.float64, order="C", copy=True)
        if f.shape[0] != self.n_cells or f.ndim not in (1, 2):
            raise ValueError(f"a cell field must have shape ({self.n_cells},) or ({self.n_cells}, m), got {f.shape}")
        f2 = f.reshape(self.n_cells, -1)
        m = f2.shape[1]
        if m % 4 >= 2:  # columns go four at a time (four chains of sums): pad two or three to four
            f2 = np.concatenate([f2, np.zeros((self.n_cells, 4 - m % 4))], axis=1)
        with threads_for(self.n_cells):
            _dk.smooth(f2, self.nb_start, self.nb_cell, self.nb_coef, self.n_sweeps, np.empty_like(f2))
        if f2.shape[1] != m:
            f[...] = f2[:, :m].reshape(f.shape)
        return f

    def spread(self, cell, values) -> np.ndarray:
        """``M S M^-1 P^T v``: per-grain ``values`` (n,) or (n, m) deposited into the grains' ``cell`` (n,) and
        smoothed as an extensive field, (k,) or (k, m); conserves the column sums (to rounding)."""
        v = np.ascontiguousarray(values, dtype=np.float64)
        n = len(cell)
        if v.shape[0] != n or v.ndim not in (1, 2):
            raise ValueError(f"values must have shape ({n},) or ({n}, m), got {v.shape}")
        v2 = v.reshape(n, v.shape[1] if v.ndim == 2 else 1)
        q = np.empty((self.n_cells, v2.shape[1]))
        _dk.deposit(np.ascontiguousarray(cell, dtype=np.int64), v2, q)
        vol = self.cell_volume[:, None]
        out = vol * self.smooth(q / vol)
        return out[:, 0] if v.ndim == 1 else out

    def gather(self, cell, phi) -> np.ndarray:
        """``(S phi)`` at the grains' ``cell`` (n,): (n,) or (n, m)."""
        return self.smooth(phi)[cell]


class DiffusionWeights:
    """The diffusion kernel's ``W = P S`` (n, k) of grains in cells ``cell`` (n,) int64, applied without being
    formed: ``W @ phi`` gathers, ``W.T @ v`` spreads (``DiffusionKernel.gather`` / ``spread``), as a scipy
    kernel matrix is used by ``exchange.void_fraction``, ``exchange.momentum_split`` and the fluid models."""

    def __init__(self, kernel: DiffusionKernel, cell):
        self.kernel = kernel
        self.cell = np.ascontiguousarray(cell, dtype=np.int64).reshape(-1)
        self.shape = (len(self.cell), kernel.n_cells)

    def __matmul__(self, phi):
        return self.kernel.gather(self.cell, phi)

    @property
    def T(self) -> "_Spread":
        return _Spread(self)

    def toarray(self) -> np.ndarray:
        """The dense (n, k) matrix (for tests): row p is row ``c_p`` of ``S``."""
        return self.kernel.spread(self.cell, np.eye(len(self.cell))).T


class _Spread:
    def __init__(self, w: DiffusionWeights):
        self.w = w
        self.shape = w.shape[::-1]

    def __matmul__(self, values):
        return self.w.kernel.spread(self.w.cell, values)


def anisotropic_weights(face_mag, delta, owner, neighbour, gap_normal, ratio: float) -> np.ndarray:
    """Two-point face weights of the diffusivity ``D = I - (1 - ratio) g g^T``: wide in the fracture plane,
    narrow across the gap (``g`` the local gap normal), for :class:`DiffusionKernel`'s ``weight``.

    ``w_f = (n_f . D_f . n_f) |S_f| / |d_f|`` with ``n_f = d_f / |d_f|`` the owner-to-neighbour direction
    (not the face normal: the direction the two-point flux differences along) and ``D_f`` the mean of the
    owner's and the neighbour's tensors, ``n_f . D_f . n_f = 1 - (1 - ratio) ((n_f . g_P)² + (n_f . g_N)²) / 2``
    (the sign of ``g`` does not matter). Run for the kernel's ``T = sigma² / 2`` the variance is ``sigma²`` in
    the plane and ``ratio sigma²`` across: on a uniform box with ``g`` along an axis the across faces carry
    ``ratio`` times the weight, the sweep's stencil has second moment ``2 ratio delta`` across and ``2 delta``
    along the plane, so ``ratio = (sigma_across / sigma)²`` (the module docstring's argument per axis). On faces
    oblique to ``g`` the two-point flux of a tensor is not consistent (no cross-diffusion term); it stays
    positive, symmetric and conservative, which is what the kernel's sums and positivity need.

    Parameters
    ----------
    face_mag : (n_f,) float64 [m²], ``|S_f|`` of the internal faces
    delta : (n_f, 3) float64 [m], ``d_f = x_N - x_P``
    owner, neighbour : (n_f,) int, the two cells of each face
    gap_normal : (k, 3) float64, the unit gap normal of each cell [-]
    ratio : float, ``(sigma_across / sigma)²`` in (0, 1]; 1 gives the isotropic ``|S_f| / |d_f|``

    Returns
    -------
    (n_f,) float64 [m], > 0
    """
    if not (np.isfinite(ratio) and 0 < ratio <= 1):
        raise ValueError(f"ratio = {ratio!r} must lie in (0, 1] (sigma_across² / sigma²)")
    mag = np.asarray(face_mag, dtype=np.float64).reshape(-1)
    d = np.asarray(delta, dtype=np.float64).reshape(-1, 3)
    g = np.asarray(gap_normal, dtype=np.float64).reshape(-1, 3)
    if not np.allclose(np.einsum("ij,ij->i", g, g), 1.0, atol=1e-9):
        raise ValueError("gap_normal must hold unit vectors")
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    n = d / dist[:, None]
    cos2 = 0.5 * (np.einsum("ij,ij->i", n, g[owner]) ** 2 + np.einsum("ij,ij->i", n, g[neighbour]) ** 2)
    return (1.0 - (1.0 - ratio) * cos2) * mag / dist
