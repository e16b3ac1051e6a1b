"""Grains <-> cells: the Gaussian kernel, the void fraction, and the momentum source with its implicit/explicit split.

Everything a two-way coupling step moves between the grains and the fluid cells goes through one
sparse matrix of kernel weights ``W`` (n_grains, n_cells), each row summing to 1::

    W[p, c] = V_c a_c exp(-|x_c - x_p|² / 2 sigma²) / sum_c' (same)    (cells within 3 sigma of x_p;
                                                                       the grain's own cell if none is;
                                                                       a_c the wall balance, below, or 1)

- spread (grain -> cells), a per-cell sum:   ``s_c = sum_p W[p, c] q_p``   (``W.T @ q``: conserves sum q)
- gather (cells -> grain), the adjoint:      ``phi_p = sum_c W[p, c] phi_c`` (``W @ phi``: a kernel mean)

Momentum split (seed 004 eqs. 4–5; Zhou et al. 2010): the drag on grain p is ``K_p (u_f,p - u_p)``.
The fluid takes ``K`` implicitly: per cell ``K_imp,c = sum_p W[p, c] K_p / V_c`` [kg/(m³ s)] on its own
velocity, and the rest explicitly, ``S_exp,c = sum_p W[p, c] (K_p u_p - L_p) / V_c`` [N/m³] (``L_p``
the non-drag exchange: lifts). The fluid's source integrates to
``sum_c V_c (S_exp,c - K_imp,c U_c) = -sum_p [K_p (sum_c W[p, c] U_c - u_p) + L_p]``: exactly minus the
force on the grains when each grain sees the *gathered* velocity ``W @ U`` (the adjoint of the spread)
of the same ``U``, the one the fluid step ends with. That is why the coupling gathers with the kernel
rather than sampling the cell field at the centre: the balance holds to rounding for any ``U``.

The implicit part is lumped per cell (``K_imp,c U_c``, CFDEM's form), not the full ``W.T K W U``: the
totals agree exactly, the distribution of the force within a kernel's reach differs at second order.

Walls: the balanced kernel (``kernel_balance``, the default of the coupled models). Cut at the domain's
boundary and renormalised per grain, the plain kernel conserves each grain's volume but does not spread a
uniform suspension uniformly: a cell at a flat wall receives only ``ln 2 = 0.69`` of the bulk solid
fraction (``int_0^inf phi(s) / Phi(s) ds`` for a Gaussian ``phi`` cut at the wall, ``Phi`` the part of a
grain's kernel inside), and cells about one sigma in receive more. Each cell therefore carries a factor
``a_c``, fixed by the mesh alone, with::

    W[p, c] = V_c a_c g(x_c - x_p) / sum_c' (same),       a_c sum_c' g(x_c - x_c') V_c' a_c' = const

(Sinkhorn's symmetric scaling of the cell-to-cell kernel: ``a(x) g(x - y) a(y)`` integrates to the same
value over the domain for every ``x``). Rows still sum to 1 (conservation, the momentum balance), and a
uniform grain density now gives a uniform column sum, at walls and corners of any shape, without knowing
where the walls are: ``sum_p W[p, c] V_p / V_c = n V_p V_c a_c (M a)_c / (V_c const) = n V_p``. In the bulk
``a_c`` is constant and the kernel is the plain one (to rounding). For a uniform suspension it does what
mirroring the kernel at a plane wall does (both keep it uniform), but it needs no wall planes, so it also
holds at rough walls, corners, the fracture's edges and junctions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..dem.engine import threads_for
from . import _kernel_rows as _rows
from .centres import CentreGrid

__all__ = ["kernel_grid", "kernel_locate", "kernel_weights", "kernel_balance", "kernel_candidates", "KernelCandidates",
           "packed_rows", "void_fraction", "momentum_split", "KERNEL_REACH", "KERNELS"]

KERNEL_REACH = 3.0  # cells within this many kernel widths of a grain share its volume and force
KERNELS = ("balanced", "truncated")
"""``"balanced"``: cell factors of :func:`kernel_balance` (uniform at walls); ``"truncated"``: the plain kernel
cut at the boundary (each grain renormalised over the cells it reaches; ``a_c = 1``)."""


def _cell_kernel_matrix(cc: np.ndarray, vol: np.ndarray, sigma: float, tree: cKDTree, block: int) -> sp.csr_matrix:
    """``M[c, c'] = exp(-|x_c - x_c'|² / 2 sigma²) V_c'`` within ``KERNEL_REACH sigma``, built ``block`` rows at a
    time (CSR, int32 indices where they fit): the peak is one block's pairs, not the whole mesh's."""
    k = len(cc)
    rows = []
    for b0 in range(0, k, block):
        part = cc[b0 : b0 + block]
        pairs = cKDTree(part).sparse_distance_matrix(tree, KERNEL_REACH * sigma, output_type="ndarray")
        i, j, r = pairs["i"], pairs["j"], pairs["v"]
        rows.append(sp.csr_matrix((np.exp(-0.5 * (r / sigma) ** 2) * vol[j], (i, j)), shape=(len(part), k)))
        del pairs, i, j, r
    m = sp.vstack(rows, format="csr")
    m.sort_indices()
    return m


def kernel_balance(cell_centre, cell_volume, sigma: float, *, cell_tree: cKDTree | None = None,
                   rtol: float = 1e-10, max_iter: int = 2000, block: int = 8192) -> np.ndarray:
    """Cell factors ``a_c`` (k,) [-] of the balanced kernel (module docstring): ``a_c (M a)_c`` the same for
    every cell, ``M[c, c'] = exp(-|x_c - x_c'|² / 2 sigma²) V_c'`` over the pairs within ``KERNEL_REACH sigma``.

    Symmetric Sinkhorn iteration ``a <- sqrt(a / (M a))`` (the fixed point has ``a (M a) = 1``), stopped when
    ``max |a (M a) / mean - 1| <= rtol``; scaled so that the smallest factor (the bulk's) is 1. A mesh with no
    boundary within the kernel's reach of some cells keeps ``a = 1`` there.

    ``M`` is built ``block`` cells at a time; any block size gives the same matrix.

    Raises ValueError if the iteration has not met ``rtol`` in ``max_iter`` steps.
    """
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma = {sigma!r} must be a finite number > 0 [m]")
    cc = np.asarray(cell_centre, dtype=np.float64)
    vol = np.asarray(cell_volume, dtype=np.float64)
    if cc.ndim != 2 or cc.shape[1] != 3 or vol.shape != (len(cc),):
        raise ValueError(f"cell_centre (k, 3) and cell_volume (k,) expected, got {cc.shape} and {vol.shape}")
    if not np.all(vol > 0):
        raise ValueError("cell_volume must be > 0 [m³]")
    if not (isinstance(block, (int, np.integer)) and block >= 1):
        raise ValueError(f"block = {block!r} must be an integer >= 1 [cells]")
    tree = cKDTree(cc) if cell_tree is None else cell_tree
    k = len(cc)
    M = _cell_kernel_matrix(cc, vol, float(sigma), tree, int(block))  # the diagonal included
    a = np.ones(k)
    for _ in range(max_iter):
        ma = M @ a
        e = a * ma
        if np.max(np.abs(e / e.mean() - 1.0)) <= rtol:
            return a / a.min()
        a = np.sqrt(a / ma)
    raise ValueError(f"kernel_balance: no convergence to rtol = {rtol:g} in {max_iter} iterations "
                     f"(max deviation {np.max(np.abs(e / e.mean() - 1.0)):.3g})")


def kernel_grid(cell_centre, sigma: float) -> CentreGrid:
    """The bins :func:`kernel_weights` searches: the cell centres in bins of the kernel's reach (``KERNEL_REACH
    sigma``, or larger where that would make more bins than about four per cell), so a grain's cells lie in
    the 27 bins around its own. Built once per mesh and width; its
    :meth:`~transport.coupling.centres.CentreGrid.nearest` also gives each grain's own (nearest) cell."""
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma = {sigma!r} must be a finite number > 0 [m]")
    c = np.asarray(cell_centre, dtype=np.float64).reshape(-1, 3)
    extent = c.max(axis=0) - c.min(axis=0) if len(c) else np.zeros(3)
    h = KERNEL_REACH * float(sigma)
    while np.prod(np.floor(extent / h) + 1) > 4 * len(c) + 64:  # a kernel narrow against the cells: fewer,
        h *= 2.0                                                  # larger bins (any h >= the reach is exact)
    return CentreGrid(c, h)


def kernel_weights(position, cell_centre, cell_volume, sigma: float, own_cell, *, grid: CentreGrid | None = None,
                   cell_factor=None) -> sp.csr_matrix:
    """The kernel matrix ``W`` (n_grains, n_cells) of the module docstring.

    Parameters
    ----------
    position : (n, 3) float64 [m], grain centres
    cell_centre : (k, 3) float64 [m]; cell_volume : (k,) float64 [m³], > 0
    sigma : float [m], > 0, the Gaussian's standard deviation
    own_cell : (n,) int, the cell holding each grain (used when no centre lies within 3 sigma)
    grid : optional :func:`kernel_grid` of ``cell_centre`` and ``sigma`` (built if not given)
    cell_factor : optional (k,) float64 [-], > 0, the balanced kernel's ``a_c`` (:func:`kernel_balance`);
        None: the truncated kernel (``a_c = 1``)

    Returns
    -------
    scipy.sparse.csr_matrix, rows summing to 1 (to rounding); each row lists its cells bin by bin
    (``_kernel_rows``), the same at any thread count
    """
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma = {sigma!r} must be a finite number > 0 [m]")
    x = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
    cc = np.asarray(cell_centre, dtype=np.float64)
    vol = np.asarray(cell_volume, dtype=np.float64)
    own = np.ascontiguousarray(own_cell, dtype=np.int64).reshape(-1)
    n, k = len(x), len(cc)
    if own.shape != (n,):
        raise ValueError(f"own_cell must have shape ({n},), got {own.shape}")
    if n and (own.min() < 0 or own.max() >= k):
        raise ValueError(f"own_cell must index the {k} cells; got values in [{own.min()}, {own.max()}]")
    if not np.all(np.isfinite(x)):
        raise ValueError("position contains NaN or infinite values")
    if n == 0:
        return sp.csr_matrix((0, k))
    g = kernel_grid(cc, sigma) if grid is None else grid
    return _kernel_matrix(x, g, vol, float(sigma), cell_factor, own)[1]


def kernel_locate(position, cell_volume, sigma: float, grid: CentreGrid, *, cell_factor=None):
    """Each grain's own cell (the nearest centre) and the kernel matrix, in one search of ``grid``
    (:func:`kernel_grid`): ``(own (n,) int64, W)``, the same as ``grid.nearest`` and :func:`kernel_weights`."""
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma = {sigma!r} must be a finite number > 0 [m]")
    x = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(x)):
        raise ValueError("position contains NaN or infinite values")
    if len(x) == 0:
        return np.zeros(0, np.int64), sp.csr_matrix((0, len(grid.centres)))
    return _kernel_matrix(x, grid, np.asarray(cell_volume, dtype=np.float64), float(sigma), cell_factor, None)


@dataclass(frozen=True)
class KernelCandidates:
    """Each grain's candidate cells for the kernel rows, kept across calls as a DEM keeps a neighbour list: the
    centres within the kernel's reach plus ``skin`` [m] of the point ``ref[q]`` (n, 3) [m] slot ``q`` had when
    they were listed, so they hold every centre within reach of any point within ``skin`` of it. ``start``
    (n + 1,) int64, ``count`` (n,) int64: slot ``q``'s list ``cand[start[q]:start[q] + count[q]]``, indices into
    the grid's bin-ordered centres in the order its bins are scanned (``_kernel_rows``); ``stale``: how many
    slots the last :func:`kernel_candidates` listed afresh. Made for one ``grid`` and ``sigma``."""

    ref: np.ndarray
    start: np.ndarray
    count: np.ndarray
    cand: np.ndarray
    skin: float
    sigma: float
    grid: CentreGrid
    stale: int

    def permuted(self, slot) -> "KernelCandidates":
        """The lists of grains that moved slots: new slot ``q`` takes old slot ``slot[q]``'s list (n,) int64, or
        none where ``slot[q] < 0`` (a new grain: listed afresh at the next call), packed as the calls pack them."""
        slot = np.asarray(slot, dtype=np.int64)
        keep = (slot >= 0) & (slot < len(self.count))  # all False when there were no lists
        count = np.zeros(len(slot), np.int64)
        count[keep] = self.count[slot[keep]]
        ref = np.full((len(slot), 3), np.inf)
        ref[keep] = self.ref[slot[keep]]
        at = np.where(keep, slot, 0)
        start = np.zeros(len(slot) + 1, np.int64)
        np.cumsum(np.maximum(count, 1), out=start[1:])
        total = int(count.sum())
        within = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
        cand = np.zeros(start[-1], np.int64)
        if total:
            cand[np.repeat(start[:-1], count) + within] = self.cand[np.repeat(self.start[at], count) + within]
        return KernelCandidates(ref, start, count, cand, self.skin, self.sigma, self.grid, self.stale)


def kernel_candidates(position, sigma: float, grid: CentreGrid, skin: float,
                      previous: KernelCandidates | None = None) -> KernelCandidates:
    """The candidate lists of grains at ``position`` (n, 3) [m] for :func:`kernel_locate` (``skin`` [m] > 0):
    ``previous``'s list of each slot where the grain there lies within ``skin`` of the point it was listed at,
    the bins' centres within reach + skin listed afresh for every other slot (a grain that moved, a new
    slot, or every slot when ``previous`` is None or was made for another grid or sigma).

    Which slots are listed afresh changes the time only, never the rows: a slot's list holds every centre
    within reach of its grain either way, in the order the bins are scanned."""
    if not (np.isfinite(skin) and skin > 0):
        raise ValueError(f"skin = {skin!r} must be a finite number > 0 [m]")
    x = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
    n = len(x)
    g = grid
    reach = KERNEL_REACH * float(sigma)
    if g.h < reach * (1.0 - 1e-12):
        raise ValueError(f"grid: bins of {g.h:g} m; this kernel needs bins of at least its reach {reach:g} m")
    far = (reach + skin) * (1.0 + 1e-9)  # margins far above rounding: a listed slot misses no centre within reach
    skin2 = (skin * (1.0 - 1e-9)) ** 2
    p = previous
    if p is None or p.grid is not g or p.sigma != float(sigma) or p.skin != float(skin):
        p = KernelCandidates(np.zeros((0, 3)), np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64),
                             float(skin), float(sigma), g, 0)
    stale = np.empty(n, np.bool_)
    bound = np.empty(n, np.int64)
    old_count = p.count[:n] if len(p.count) >= n else np.concatenate([p.count, np.zeros(n - len(p.count), np.int64)])
    with threads_for(n):
        m = _rows.stale_points(x, p.ref, skin2, stale)
        if m == 0 and len(p.count) == n:
            return p if p.stale == 0 else KernelCandidates(p.ref, p.start, p.count, p.cand, p.skin, p.sigma, g, 0)
        _rows.candidate_bounds(x, stale, old_count, g.lo, g.h, g.dims, g.start, bound)
        start = np.zeros(n + 1, np.int64)
        np.cumsum(bound, out=start[1:])
        count, cand, ref = np.empty(n, np.int64), np.empty(start[-1], np.int64), np.empty((n, 3))
        old_start = p.start[:n] if len(p.start) > n else np.concatenate([p.start[:-1], np.zeros(n - len(p.start) + 1,
                                                                                                  np.int64)])
        _rows.refresh_candidates(x, stale, p.ref, g.binned, g.lo, g.h, g.dims, g.start, far * far, old_start,
                                 old_count, p.cand, start, count, cand, ref)
        # packed (room for at least one entry each): the rows are filled in this layout, and a stale slot's
        # room (its 27 bins) is about three times its list
        packed = np.zeros(n + 1, np.int64)
        np.cumsum(np.maximum(count, 1), out=packed[1:])
        out = np.empty(packed[-1], np.int64)
        _rows.pack_lists(start, count, packed, cand, out)
    return KernelCandidates(ref, packed, count, out, float(skin), float(sigma), g, int(m))


def _kernel_matrix(x, g, vol, sigma, cell_factor, own):
    """``(own, W)``: :func:`_kernel_csr`'s arrays as a scipy CSR matrix (n, k)."""
    own, ptr, cols, w = _kernel_csr(x, g, vol, sigma, cell_factor, own)
    return own, sp.csr_matrix((w, cols, ptr), shape=(len(x), len(vol)))


def _kernel_csr(x, g, vol, sigma, cell_factor, own, candidates=None):
    """``(own, ptr, cols, w)``, the kernel matrix's CSR arrays: :func:`_kernel_slots`' rows packed."""
    own, slot, used, cols, w = _kernel_slots(x, g, vol, sigma, cell_factor, own, candidates)
    return (own,) + packed_rows(slot, used, cols, w)


def packed_rows(slot, used, cols, w):
    """``(ptr, cols, w)``, CSR, of the rows ``cols``/``w[slot[q]:slot[q] + used[q]]`` (:func:`_kernel_slots`)."""
    n = len(used)
    with threads_for(n):
        ptr = np.zeros(n + 1, np.int64)
        np.cumsum(used, out=ptr[1:])
        out_cols, out_w = np.empty(ptr[-1], np.int64), np.empty(ptr[-1])
        _rows.compact_rows(slot, used, ptr, cols, w, out_cols, out_w)
    return ptr, out_cols, out_w


def _kernel_slots(x, g, vol, sigma, cell_factor, own, candidates=None):
    """``(own, slot, used, cols, w)``: row ``q`` of the kernel matrix is ``cols``/``w[slot[q]:slot[q] + used[q]]``,
    by the compiled passes (``_kernel_rows``), for grains ``x`` (n >= 1, finite) on grid ``g`` of the
    ``len(vol)`` cells; ``own`` None: the nearest centre, from the same search (the bin grid's ring search for
    a grain with no centre within reach). A grain with no centre within reach takes its own cell with weight
    1. ``candidates``: None (each grain's 27 bins are searched) or :func:`kernel_candidates` of ``x`` on ``g``
    (only each grain's list is): the same rows."""
    n, k = len(x), len(vol)
    reach = KERNEL_REACH * sigma
    if len(g.centres) != k or g.h < reach * (1.0 - 1e-12):
        raise ValueError(f"grid: {len(g.centres)} centres in bins of {g.h:g} m; this kernel needs the {k} cell "
                         f"centres in bins of at least its reach {reach:g} m (kernel_grid)")
    cw = vol if cell_factor is None else vol * _checked_factor(cell_factor, k)
    used, near = np.empty(n, np.int64), np.empty(n, np.int64)
    with threads_for(n):
        if candidates is None:
            cap = np.empty(n, np.int64)
            _rows.capacity_rows(x, g.lo, g.h, g.dims, g.start, cap)
            slot = np.zeros(n + 1, np.int64)
            np.cumsum(cap, out=slot[1:])
            cols, w = np.empty(slot[-1], np.int64), np.empty(slot[-1])
            _rows.fill_rows(x, g.binned, np.ascontiguousarray(cw), g.lo, g.h, g.dims, g.start, g.order,
                            reach * reach, sigma, slot, cols, w, used, near)
        else:
            c = candidates
            if c.grid is not g or c.sigma != sigma or len(c.count) != n:
                raise ValueError("candidates: made for another grid, kernel width or number of grains")
            slot = c.start
            cols, w = np.empty(slot[-1], np.int64), np.empty(slot[-1])
            _rows.fill_rows_from(x, g.binned, np.ascontiguousarray(cw), g.order, reach * reach, sigma, slot, c.count,
                                 c.cand, cols, w, used, near)
        lonely = np.nonzero(used == 0)[0]
        if own is None:
            own = near
            if len(lonely):
                own[lonely] = g.nearest(x[lonely])
        if len(lonely):
            cols[slot[lonely]] = own[lonely]
            w[slot[lonely]] = 1.0
            used[lonely] = 1
    return own, slot, used, cols, w


def _checked_factor(cell_factor, k):
    a = np.asarray(cell_factor, dtype=np.float64)
    if a.shape != (k,) or not np.all(a > 0):
        raise ValueError(f"cell_factor must be ({k},) and > 0, got shape {a.shape}")
    return a


def void_fraction(W: sp.csr_matrix, grain_volume, cell_volume, *, floor: float) -> np.ndarray:
    """Fluid volume fraction per cell, ``max(1 - (W.T V_p)_c / V_c, floor)`` [-].

    ``floor`` in (0, 1]: the smallest value handed to the fluid (a packed bed's ~0.35).
    """
    if not (0 < floor <= 1):
        raise ValueError(f"floor = {floor!r} must lie in (0, 1]")
    solid = W.T @ np.asarray(grain_volume, dtype=np.float64)
    return np.maximum(1.0 - solid / np.asarray(cell_volume, dtype=np.float64), floor)


def momentum_split(W: sp.csr_matrix, k, u_p, other, cell_volume) -> tuple[np.ndarray, np.ndarray]:
    """The fluid's source ``S_exp - K_imp U`` for drag ``K_p (u_f - u_p)`` and other exchange forces ``other``.

    Parameters
    ----------
    W : kernel matrix (n, k_cells); k : (n,) [kg/s], the drag coefficients, >= 0
    u_p : (n, 3) [m/s]; other : (n, 3) [N], the exchange force besides drag (lifts)
    cell_volume : (k_cells,) [m³]

    Returns
    -------
    implicit : (k_cells,) [kg/(m³ s)], ``K_imp``; explicit : (k_cells, 3) [N/m³], ``S_exp``
    """
    k = np.asarray(k, dtype=np.float64)
    if np.any(k < 0):
        raise ValueError(f"drag coefficient k = {k[k < 0][0]!r} must be >= 0 [kg/s]")
    v = np.asarray(cell_volume, dtype=np.float64)
    implicit = (W.T @ k) / v
    explicit = (W.T @ (k[:, None] * np.asarray(u_p, float) - np.asarray(other, float))) / v[:, None]
    return implicit, explicit
