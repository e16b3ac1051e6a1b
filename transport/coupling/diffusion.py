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

SPLIT_SAFETY = 0.5
"""The split schedule's explicit sweeps: ``delta sum_f w_f / V_c <= 1/2`` over the faces they take, so each
sweep's diagonal is at least 1/2 and its symbol non-negative: the cell-to-cell mode is damped, never flipped
(at 3/4 a sweep flips it with a factor -1/2; with the few sweeps of the split that sign-alternating rest is
left in the fields, 1/8 after three, and a SIMPLEC steady solve of a packed bed stalled on it)."""

MIN_SWEEPS = 3
"""The fewest explicit sweeps of the split schedule (its kernel is a product of that many stencils)."""

BLOCK_MAX = 16
"""The most cells the stiff faces may join into one implicit block (dense ``s x s``)."""


class DiffusionKernel:
    """The smoothing operator ``S = (I - delta M^-1 A)^m`` of a mesh (module docstring), or, where it takes
    fewer sweeps, the split ``S = X (Z X)^(m-1)``: ``X = I - delta M^-1 A_l`` over all but the stiff faces,
    ``Z = exp(-T/(m-1) M^-1 A_s)`` the exact diffusion along the stiff ones, block by block
    (:func:`split_schedule`, :class:`_Blocks`; docs/physics.md "The diffusion kernel").

    Parameters
    ----------
    cell_volume : (k,) float64 [m³], > 0
    owner, neighbour : (n_f,) int, the two cells of each internal face
    weight : (n_f,) float64 [m], > 0, the face weights ``|S_f| / |x_N - x_P|``
    sigma : float [m], > 0, the width: diffusion for ``T = sigma² / 2`` at unit diffusivity
    split : bool, take the stiff faces implicitly where that needs fewer sweeps (default False: measured, it
        makes the coupling cheaper and the fluid step dearer; docs/performance.md, session 9)

    Attributes: ``n_sweeps`` (m), ``step`` (delta [m²]), ``bound`` (delta_+ [m²], of all the faces), ``time``
    (T [m²]), ``n_stiff`` (faces taken implicitly), ``blocks`` (their :class:`_Blocks`, or None).
    """

    def __init__(self, cell_volume, owner, neighbour, weight, sigma: float, split: bool = False):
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
        self.n_stiff = 0
        self.blocks = None
        self._scratch = {}
        stiff = None
        if split:
            found = split_schedule(vol, own, nb, w, self.time, self.n_sweeps)
            if found is not None:
                self.n_sweeps, stiff = found
                self.n_stiff = int(stiff.sum())
        self.step = self.time / self.n_sweeps
        loose = slice(None) if stiff is None else ~stiff
        # each cell's explicit faces, in face order: (neighbour, delta w_f / V_c)
        self.nb_start, self.nb_cell, self.nb_coef = _face_lists(vol, own[loose], nb[loose], w[loose], self.step)
        if stiff is not None:  # m - 1 block steps between the m sweeps carry the stiff faces' time T
            self.blocks = _Blocks(vol, own[stiff], nb[stiff], w[stiff], self.time / (self.n_sweeps - 1))

    @classmethod
    def from_mesh(cls, mesh, sigma: float, *, gap_normal=None, ratio: float = 1.0) -> "DiffusionKernel":
        """The kernel of an ``FVMesh``: its internal faces, ``w_f = |S_f| / |x_N - x_P|``; with ``gap_normal``
        (k, 3) the anisotropic weights of :func:`anisotropic_weights` at ``ratio = (sigma_across / sigma)²``."""
        ni = mesh.n_internal_faces
        d = mesh.delta[:ni]
        if gap_normal is None:
            w = mesh.face_mag[:ni] / np.sqrt(np.einsum("ij,ij->i", d, d))
        else:
            w = anisotropic_weights(mesh.face_mag[:ni], d, mesh.owner[:ni], mesh.neighbour, gap_normal, ratio)
        return cls(mesh.cell_volume, mesh.owner[:ni], mesh.neighbour, w, sigma)

    def smooth(self, phi, padded: bool = False) -> np.ndarray:
        """``S phi`` of an intensive cell field ``phi`` (k,) or (k, m); a new array of the same shape, or with
        ``padded`` (k, m') as the sweeps ran it, ``m' >= m`` (:meth:`_buffer`), the columns past ``m`` zero."""
        f = np.asarray(phi, dtype=np.float64)
        if f.shape[0] != self.n_cells or f.ndim not in (1, 2):
            raise ValueError(f"a cell field must have shape ({self.n_cells},) or ({self.n_cells}, m), got {f.shape}")
        m = 1 if f.ndim == 1 else f.shape[1]
        buf = self._buffer(m)
        buf[:, :m] = f.reshape(self.n_cells, m)
        return self._sweeps(buf) if padded else self._finish(self._sweeps(buf), m, f.ndim)

    def spread(self, cell, values) -> np.ndarray:
        """``M S M^-1 P^T v``: per-grain ``values`` (n,) or (n, m) deposited into the grains' ``cell`` (n,) and
        smoothed as an extensive field, (k,) or (k, m); conserves the column sums (to rounding)."""
        v = np.ascontiguousarray(values, dtype=np.float64)
        n = len(cell)
        if v.shape[0] != n or v.ndim not in (1, 2):
            raise ValueError(f"values must have shape ({n},) or ({n}, m), got {v.shape}")
        m = 1 if v.ndim == 1 else v.shape[1]
        buf = self._buffer(m)
        _dk.deposit_intensive(np.ascontiguousarray(cell, dtype=np.int64), v.reshape(n, m), self.cell_volume, buf)
        _dk.times_volume(self._sweeps(buf), self.cell_volume)
        return self._finish(buf, m, v.ndim)

    def _buffer(self, m):
        """A new (k, m') field of zeros: ``m' = m``, or the next multiple of four when two or three columns would
        be left over (the sweeps take columns four at a time, in four chains of sums; zero padding stays zero)."""
        return np.zeros((self.n_cells, m + 4 - m % 4 if m % 4 >= 2 else m))

    def _sweeps(self, f2):
        """``f2 <- S f2`` in place (k, m'); the scratch kept between calls of the same width."""
        scratch = self._scratch.get(f2.shape[1])
        if scratch is None:
            scratch = self._scratch[f2.shape[1]] = np.empty_like(f2)
        with threads_for(self.n_cells):
            if self.blocks is None:
                _dk.smooth(f2, self.nb_start, self.nb_cell, self.nb_coef, self.n_sweeps, scratch)
            else:
                b = self.blocks
                tmp = self._scratch.get(-f2.shape[1])
                if tmp is None:
                    tmp = self._scratch[-f2.shape[1]] = np.empty_like(f2)
                _dk.smooth_split(f2, b.grp_start, b.grp_cells, b.mat_start, b.mat, self.nb_start, self.nb_cell,
                                 self.nb_coef, self.n_sweeps, scratch, tmp)
        return f2

    def _finish(self, buf, m, ndim):
        if ndim == 1:
            return buf[:, 0].copy()
        return buf if buf.shape[1] == m else np.ascontiguousarray(buf[:, :m])

    def gather(self, cell, phi) -> np.ndarray:
        """``(S phi)`` at the grains' ``cell`` (n,): (n,) or (n, m)."""
        return self.smooth(phi)[cell]


def _face_lists(vol, own, nb, w, step):
    """Each cell's faces in face order, CSR: ``(start (k+1,), neighbour, step w_f / V_c)``."""
    k = len(vol)
    cells = np.concatenate([own, nb])
    other = np.concatenate([nb, own])
    face = np.concatenate([np.arange(len(w)), np.arange(len(w))])
    order = np.lexsort((face, cells))
    start = np.zeros(k + 1, np.int64)
    np.cumsum(np.bincount(cells, minlength=k), out=start[1:])
    return (start, np.ascontiguousarray(other[order]),
            np.ascontiguousarray(step * np.concatenate([w, w])[order] / vol[cells[order]]))


def _stiffness(vol, own, nb, w):
    """A face's stiffness ``w_f / min(V_o, V_n)`` [1/m²]: the larger of its two cells' diagonal terms."""
    return w / np.minimum(vol[own], vol[nb])


def split_schedule(vol, own, nb, w, time, n_explicit):
    """The fewest sweeps ``m`` (``MIN_SWEEPS <= m < n_explicit``) for which the faces stiffer than some
    threshold, taken implicitly, leave the other faces under the positivity bound of ``delta = time / m``
    and join the cells in groups of at most ``BLOCK_MAX``: ``(m, stiff (n_f,) bool)``, or None (no such m:
    the explicit schedule of ``n_explicit`` sweeps)."""
    k = len(vol)
    if len(w) == 0 or n_explicit <= MIN_SWEEPS:
        return None
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    stiffness = _stiffness(vol, own, nb, w)
    order = np.argsort(-stiffness, kind="stable")
    for m in range(MIN_SWEEPS, n_explicit):
        cap = SPLIT_SAFETY * vol * m / time  # sum_f w_f over a cell's explicit faces may reach this
        # the fewest stiffest faces: the explicit sums fall as the threshold does (bisection on the count)
        lo, hi = 0, len(w)
        while lo < hi:
            mid = (lo + hi) // 2
            loose = np.ones(len(w), bool)
            loose[order[:mid]] = False
            tot = np.bincount(own[loose], w[loose], minlength=k) + np.bincount(nb[loose], w[loose], minlength=k)
            if np.all(tot <= cap * (1 - 1e-12)):
                hi = mid
            else:
                lo = mid + 1
        stiff = np.zeros(len(w), bool)
        stiff[order[:lo]] = True
        # ties: a face as stiff as the last one taken is taken too (the set depends on the values, not the order)
        if lo:
            stiff |= stiffness >= stiffness[order[lo - 1]]
        graph = coo_matrix((np.ones(int(stiff.sum())), (own[stiff], nb[stiff])), shape=(k, k))
        _, label = connected_components(graph, directed=False)
        if np.bincount(label).max() <= BLOCK_MAX:
            return m, stiff
    return None


class _Blocks:
    """The exact diffusion ``Z = exp(-tau M^-1 A_s)`` along the stiff faces (``A_s`` their Laplacian) for a
    pseudo-time ``tau``, block by block (the groups of cells the stiff faces join), from the eigenvectors of
    ``M^-1/2 A_s M^-1/2``; ``M Z`` symmetrised, so each block is M-self-adjoint to rounding.
    ``grp_start``/``grp_cells``: every cell in one group (single cells too), the groups in the order of their
    first cell; ``mat``: each group's ``s x s`` block row-major at ``mat_start`` (a single cell's is 1, never
    read)."""

    def __init__(self, vol, own, nb, w, tau):
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        k = len(vol)
        graph = coo_matrix((np.ones(len(w)), (own, nb)), shape=(k, k))
        n, label = connected_components(graph, directed=False)
        first = np.full(n, k)
        np.minimum.at(first, label, np.arange(k))
        rank = np.empty(n, np.int64)
        rank[np.argsort(first, kind="stable")] = np.arange(n)
        label = rank[label]  # groups in the order of their first cell
        self.grp_cells = np.ascontiguousarray(np.argsort(label, kind="stable"))
        size = np.bincount(label, minlength=n)
        self.grp_start = np.zeros(n + 1, np.int64)
        np.cumsum(size, out=self.grp_start[1:])
        self.mat_start = np.zeros(n, np.int64)
        np.cumsum((size * size)[:-1], out=self.mat_start[1:])
        mat = np.ones(int((size * size).sum()))
        local = np.empty(k, np.int64)
        face_grp = label[own]
        face_order = np.argsort(face_grp, kind="stable")
        face_at = np.searchsorted(face_grp[face_order], np.arange(n + 1))
        for g in np.flatnonzero(size > 1):
            cells = self.grp_cells[self.grp_start[g]:self.grp_start[g + 1]]
            s = len(cells)
            local[cells] = np.arange(s)
            f = face_order[face_at[g]:face_at[g + 1]]
            a = np.zeros((s, s))
            i, j = local[own[f]], local[nb[f]]
            np.add.at(a, (i, j), -w[f])
            np.add.at(a, (j, i), -w[f])
            np.add.at(a, (i, i), w[f])
            np.add.at(a, (j, j), w[f])
            v = vol[cells]
            r = np.sqrt(v)
            lam, vec = np.linalg.eigh(a / r[:, None] / r[None, :])  # M^-1/2 A M^-1/2, symmetric
            lam = np.maximum(lam, 0.0)
            mz = (r[:, None] * vec) @ (np.exp(-tau * lam)[:, None] * (r[:, None] * vec).T)  # M exp(-tau M^-1 A)
            mz = np.maximum(0.5 * (mz + mz.T), 0.0)  # symmetric; rounding's -1e-18 to 0 (an exact kernel is >= 0)
            mat[self.mat_start[g]:self.mat_start[g] + s * s] = (mz / v[:, None]).ravel()
        self.mat = mat
        self.n_blocks = int(np.sum(size > 1))
        self.largest = int(size.max())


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
