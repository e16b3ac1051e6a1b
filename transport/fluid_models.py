"""The fluid as the coupled run sees it: one small interface, two models behind it.

What the run needs of a fluid model (DESIGN.md: "keep the fluid behind a small
interface")::

    locate(x)              -> a location of the grains (GapLocation / KernelLocation): what the
                              calls below take, so nothing is carried between them in hiding
    cell_volume            -> (k,) fluid-cell volumes [m³] (for the void fraction)
    spread(loc, v)         -> per-cell sums of per-grain values (volumes, forces): the gap model
                              puts each in the grain's cell; the volume model spreads it with the
                              Gaussian kernel matrix W of ``transport.coupling.exchange`` (W.T v), or
                              with the diffusion kernel of ``transport.coupling.diffusion`` (``spread =
                              "diffusion"``: W = P S, into the grain's cell and smoothed on the mesh)
    gather(loc, phi)       -> (n,) a cell field at the grains (gap: the grain's cell; volume: W phi)
    velocity_at(loc)       -> (n, 3) fluid velocity at the grains [m/s] (gap: the closure's profile
                              across the local aperture, parabolic or Brinkman; volume: W U, the
                              adjoint of the spread)
    vorticity_at(loc)      -> (n, 3) curl u at the grains [1/s] (gap: of the parabolic profile;
                              volume: W curl U, from the cell velocity gradient)
    implicit_drag          -> bool: the fluid takes the drag coefficient implicitly
    set_void_fraction(a)   -> per cell, (0, 1]
    set_particle_force(f)  -> (k, 3) force of the grains on the fluid per cell [N] (explicit)
    set_grain_drag(loc, K) (the gap model) -> the grains' drag coefficients, spread
                              like the force, for the Brinkman closure's β = spread(K) / V (nothing
                              to do for the parabolic closure)
    set_drag_exchange(loc, K, u_p, other)   (implicit_drag models only) -> the source
                              S_exp - K_imp U of exchange.momentum_split (seed 004 eqs. 4–5)
    cell_exchange(x, u_p, r, ...)  (GapModel without a kernel only) -> the calls above fused for free
                              spheres: locate, void fraction, Di Felice drag, cell source (CellExchange)
    kernel_exchange(x, u_p, r, ...), kernel_forces(ex, u_p, ...)  (VolumeModel only) -> the same fused for
                              free spheres with the kernel: W, void fraction, Di Felice drag, K_imp and
                              S_exp (KernelExchange, or DiffusionExchange with the diffusion kernel); after
                              the step the drag at W U and the buoyancy
    step(dt)               -> one fluid step
    flow_rates(), pressure_drop(), write_vtu(path), state(), restore(state)

``GapModel`` wraps :class:`transport.gap.flow.GapFlow` (gap-averaged, on the
mid-surfaces: the grain's velocity is the parabolic profile across the local
aperture); ``VolumeModel`` wraps :class:`transport.fluid.solver.FluidSolver`
(3-D, volume-averaged, model A, on a tetrahedral mesh of the fracture: the
grain's velocity is the kernel mean ``W U``, so that the fluid's implicit drag source and the
grains' drag balance to rounding; see ``transport.coupling.exchange``). Neither
model's pressure carries a hydrostatic head, so the run applies buoyancy
explicitly, once.
"""

from __future__ import annotations

import math

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .coupling import _kernel_exchange as _kx
from .coupling.diffusion import DiffusionKernel, DiffusionWeights
from .coupling.gap_normal import mesh_gap_normals
from .coupling.exchange import (KERNELS, KernelCandidates, _kernel_slots, kernel_balance, kernel_candidates,
                                kernel_grid, kernel_locate, kernel_weights, momentum_split, packed_rows)
from .dem.engine import threads_for as _threads_for
from .gap import _coupling as _cell
from .coupling.centres import CentreGrid, NearestTrack

__all__ = ["GapModel", "VolumeModel", "GapLocation", "KernelLocation", "CellExchange", "KernelExchange",
           "DiffusionExchange", "VOLUME_SPREADS"]

VOLUME_SPREADS = ("gaussian", "diffusion")
"""How ``VolumeModel`` spreads and gathers: ``"gaussian"`` (the kernel matrix of ``coupling.exchange``) or
``"diffusion"`` (each grain into its cell, the cell fields smoothed by diffusion, ``coupling.diffusion``)."""


@dataclass(frozen=True)
class GapLocation:
    """Grains on the mid-surfaces: ``cell`` (n,) int64, the nearest mid-surface cell; ``y_hat`` (n,) [m], the
    signed distance from the mid-surface along the cell normal; ``weights``: the kernel matrix ``W``
    (n, n_cells) when the model spreads with a Gaussian, else None (each grain in its own cell)."""

    cell: np.ndarray
    y_hat: np.ndarray
    weights: sp.csr_matrix | None = None


@dataclass(frozen=True)
class KernelLocation:
    """Grains in the 3-D mesh: ``cell`` (n,) int64, the nearest cell centre; ``weights`` the kernel matrix
    ``W`` (n, n_cells), rows summing to 1: a scipy CSR matrix (the Gaussian,
    ``transport.coupling.exchange.kernel_weights``) or a ``coupling.diffusion.DiffusionWeights`` (the
    diffusion kernel ``P S``, applied without being formed; ``W @ phi`` and ``W.T @ v`` as for the matrix)."""

    cell: np.ndarray
    weights: sp.csr_matrix


@dataclass(frozen=True)
class CellExchange:
    """What ``GapModel.cell_exchange`` hands the run: ``loc`` the grains' GapLocation; ``alpha`` (k,) the cell
    void fraction [-]; ``k`` (n,) the Di Felice drag coefficients [kg/s]; ``exchange`` (n, 3) [N], the drag on
    the grains ``K (u_f - u_p)``; ``force`` (n, 3) [N], the drag and the buoyancy ``-rho_f V_p g``; ``source``
    (k, 3) [N], the drag's reaction on the cells (minus its per-cell sum); ``volume`` (n,) [m³], the grains'."""

    loc: GapLocation
    alpha: np.ndarray
    k: np.ndarray
    exchange: np.ndarray
    force: np.ndarray
    source: np.ndarray
    volume: np.ndarray


def _unit_rows(cell):
    """Kernel rows ``(start, used, cols, w)`` of one entry of weight 1 at each grain's ``cell`` (n,): the diffusion
    kernel's ``W = P S`` applied to an already smoothed field, through the Gaussian path's passes."""
    n = len(cell)
    return np.arange(n), np.ones(n, np.int64), cell, np.ones(n)


def _kept(last, key, make):
    """``(key, value)``: ``last`` while its key is ``key`` to the bit (same shape, same values), else a copy of
    ``key`` and ``make()``."""
    if last is not None and last[0].shape == key.shape and np.array_equal(last[0], key):
        return last
    return np.array(key, dtype=np.float64), make()


@dataclass(frozen=True)
class _Exchange:
    """What ``VolumeModel.kernel_exchange`` hands the run with either kernel: ``own`` (n,) int64, each grain's
    nearest cell; ``alpha`` (k,) the cell void fraction [-]; ``k`` (n,) the Di Felice drag coefficients [kg/s];
    ``implicit`` (k,) [kg/(m³ s)] and ``explicit`` (k, 3) [N/m³], the fluid's ``K_imp`` and ``S_exp``
    (``exchange.momentum_split``); ``volume`` (n,) [m³], the grains'; ``rows`` ``(start, used, cols, w)``, what
    ``kernel_forces`` gathers with (the kernel's rows; the diffusion kernel's one entry at each grain's cell)."""

    own: np.ndarray
    alpha: np.ndarray
    k: np.ndarray
    implicit: np.ndarray
    explicit: np.ndarray
    volume: np.ndarray
    rows: tuple


@dataclass(frozen=True)
class KernelExchange(_Exchange):
    """What ``VolumeModel.kernel_exchange`` hands the run with the Gaussian kernel: the fields of
    :class:`_Exchange`, ``rows`` the kernel matrix's rows, row ``p`` in ``[start[p], start[p] + used[p])``
    (not packed); ``candidates`` the grains' kernel candidate lists, for the next call
    (``exchange.KernelCandidates``). ``loc``: the grains' KernelLocation, its CSR packed when asked for."""

    candidates: KernelCandidates

    @property
    def loc(self) -> KernelLocation:
        ptr, cols, w = packed_rows(*self.rows)
        return KernelLocation(self.own, sp.csr_matrix((w, cols, ptr), shape=(len(self.own), len(self.alpha))))


@dataclass(frozen=True)
class DiffusionExchange(_Exchange):
    """What ``VolumeModel.kernel_exchange`` hands the run with the diffusion kernel: the fields of
    :class:`_Exchange`, ``rows`` one entry of weight 1 at each grain's cell (its row of ``W`` is its cell's row of
    the smoothing operator, applied by smoothing first); ``weights`` that ``W``
    (``coupling.diffusion.DiffusionWeights``); ``candidates`` the grains' cells certified for the next call
    (``coupling.centres.NearestTrack``: a grain within a margin of where its cell was found keeps it; only a
    shortcut)."""

    weights: DiffusionWeights
    candidates: NearestTrack | None = None

    @property
    def loc(self) -> KernelLocation:
        return KernelLocation(self.own, self.weights)


GAP_DRAGS = ("explicit", "implicit")
"""How the gap model takes the grains' drag (:class:`GapModel`'s ``drag``)."""


class GapModel:
    """The gap-averaged flow behind the run's fluid interface (see the module docstring)."""

    name = "gap"

    @property
    def closure(self) -> str:
        """The flow's profile across the gap, ``"parabolic"`` or ``"brinkman"`` (``GapFlow.closure``)."""
        return self.flow.closure

    def __init__(self, flow, *, kernel_width: float | None = None, kernel: str = "balanced", drag: str = "explicit"):
        """``drag``: ``"explicit"`` (default: the grains' drag on the fluid is the force ``W^T K (u_p - u_seen)``
        of the last velocity, a source of the next solve) or ``"implicit"`` (as the volume model takes it: the
        next solve carries ``K_imp = W^T (K c) / V`` on each cell's own ū, ``c`` the profile's factor at the
        grain, so that it sees ``c W ū``, and ``W^T K u_p`` explicitly; the grains then get ``K (c W ū - u_p)``
        of the velocity the step ended with, :meth:`set_drag_exchange`). With the kernel, the explicit form
        couples each cell to its neighbours' velocities (``W^T K W``, positive off-diagonals) and can drive the
        flow backward at a bed's top; the implicit one keeps the coupling on each cell's own velocity
        (docs/gap_model.md, "The gap model's flow through a bed").
        ``kernel_width`` [m]: None (each grain's volume and force into its own mid-surface cell, and the
        fluid taken from that cell) or the standard deviation of the Gaussian that spreads them over the cells
        near the grain and gathers the gap-averaged velocity back with the same weights, as the volume model
        does (``transport.coupling.exchange.kernel_weights``, distances in 3-D to the cell centres).
        ``kernel``: "balanced" (cell factors that keep a uniform suspension uniform at the fracture's edges,
        ``exchange.kernel_balance``) or "truncated" (the plain kernel cut there)."""
        if kernel_width is not None and not kernel_width > 0:
            raise ValueError(f"kernel_width = {kernel_width!r} must be > 0 [m] (or None: each grain in its cell)")
        if kernel not in KERNELS:
            raise ValueError(f"kernel = {kernel!r} must be one of {KERNELS}")
        if drag not in GAP_DRAGS:
            raise ValueError(f"drag = {drag!r} must be one of {GAP_DRAGS}")
        self.implicit_drag = drag == "implicit"  # the run's switch (Simulation.couple), as VolumeModel's True
        self.flow = flow
        m = flow.mesh
        self._tree = cKDTree(m.centre)
        self._grid = CentreGrid(m.centre, float(np.sqrt(m.area.mean())))  # nearest cell: ~3x a k-d tree query
        # locate's test of a hint (transport.gap._coupling): the distance from each centre to its nearest
        # neighbour (squared, shrunk a hair to keep rounding on the safe side) and the centres within twice it
        gap = self._tree.query(m.centre, k=2)[0][:, 1] if m.n_cells > 1 else np.zeros(1)
        self._gap2 = gap**2 * (1.0 - 1e-9)
        near = self._tree.query_ball_point(m.centre, 2.0 * gap * (1.0 + 1e-9))
        self._near_start = np.concatenate([[0], np.cumsum([len(v) for v in near])]).astype(np.int64)
        self._near = np.concatenate([np.sort(np.asarray(v, np.int64)) for v in near]).astype(np.int64)
        self.cell_volume = m.area * m.aperture
        self.n_cells = m.n_cells
        self.kernel_width = None if kernel_width is None else float(kernel_width)
        self.kernel = kernel
        self._factor = (kernel_balance(m.centre, self.cell_volume, self.kernel_width, cell_tree=self._tree)
                        if kernel_width is not None and kernel == "balanced" else None)
        self._kernel_grid = None if kernel_width is None else kernel_grid(m.centre, self.kernel_width)

    def _cells(self, pos, hint):
        p = np.ascontiguousarray(pos, dtype=np.float64).reshape(-1, 3)
        n = len(p)
        h = np.full(n, -1, np.int64)
        if hint is not None:
            hint = np.asarray(hint, dtype=np.int64).reshape(-1)[:n]
            h[:len(hint)] = np.where((hint >= 0) & (hint < self.n_cells), hint, -1)
        g, m = self._grid, self.flow.mesh
        cell, y_hat = np.empty(n, np.int64), np.empty(n)
        with _threads_for(n):
            _cell.locate_cells(p, h, g.centres, self._gap2, self._near_start, self._near, g.lo, g.h, g.dims,
                               g.start, g.order, m.normal, m.mid_offset, cell, y_hat)
        return p, cell, y_hat

    def locate(self, pos, *, hint=None) -> GapLocation:
        """The nearest mid-surface cell of each grain centre ``pos`` (n, 3) [m], its distance from the mid-surface
        (and the kernel weights when the model has a kernel).

        ``hint`` : optional (n,) int, a guess of each grain's cell (last step's; -1 or out of range: none). A
        guess is only a shortcut: a grain near the guessed centre (within the distance to that centre's
        nearest neighbour) is settled among the centres near it, any other by the bin grid
        (``transport.gap._coupling``). The result is the nearest centre whatever the hint."""
        p, cell, y_hat = self._cells(pos, hint)
        weights = None
        if self.kernel_width is not None:
            m = self.flow.mesh
            weights = kernel_weights(p, m.centre, self.cell_volume, self.kernel_width, cell, grid=self._kernel_grid,
                                     cell_factor=self._factor)
        return GapLocation(cell, y_hat, weights)

    def cell_exchange(self, pos, u_p, radius, *, rho_f: float, mu_f: float, floor: float, gravity,
                      hint=None) -> CellExchange:
        """Free spheres in their own cells (``kernel_width`` None), fused: locate, void fraction, Di Felice drag
        at the cell's void fraction and the parabolic profile, and the cells' momentum source, in three passes
        over arrays (``transport.gap._coupling``). The same numbers as ``locate``, ``spread``, ``gather``,
        ``velocity_at`` and ``coupling.drag.drag_coefficients`` in turn.

        Parameters
        ----------
        pos, u_p : (n, 3) float64 [m], [m/s]; radius : (n,) float64 [m], > 0
        rho_f : [kg/m³]; mu_f : [Pa s]; floor : (0, 1], the smallest cell void fraction
        gravity : (3,) [m/s²], for the buoyancy ``-rho_f V_p g`` in ``force``
        hint : as for :meth:`locate`
        """
        if self.kernel_width is not None:
            raise ValueError("cell_exchange is the per-cell coupling; this model spreads with a kernel")
        if self.flow.closure != "parabolic":
            raise ValueError(f"cell_exchange has the parabolic profile built in; this flow's closure is "
                             f"{self.flow.closure!r} (use the general path: locate, spread, velocity_at)")
        if not (0 < floor <= 1):
            raise ValueError(f"floor = {floor!r} must lie in (0, 1]")
        if not (rho_f > 0 and mu_f > 0):
            raise ValueError(f"rho_f = {rho_f!r} and mu_f = {mu_f!r} must be > 0")
        p, cell, y_hat = self._cells(pos, hint)
        n = len(p)
        u_p = np.ascontiguousarray(u_p, dtype=np.float64).reshape(n, 3)
        radius = np.ascontiguousarray(radius, dtype=np.float64).reshape(n)
        if n and not np.all(radius > 0):
            raise ValueError("radius must be > 0 [m]")
        m = self.flow.mesh
        g = np.ascontiguousarray(gravity, dtype=np.float64).reshape(3)
        alpha, solid = np.empty(self.n_cells), np.empty(self.n_cells)
        # numpy's r ** 3, as the general path's: numba's (libm's pow) differs in the last bit for some r
        volume = 4.0 / 3.0 * np.pi * radius ** 3
        _cell.cell_void_fraction(cell, volume, self.cell_volume, float(floor), solid, alpha)
        k, exchange, force, source = np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((self.n_cells, 3))
        with _threads_for(n):
            _cell.cell_drag(cell, y_hat, np.ascontiguousarray(self.flow.velocity), m.aperture, alpha, u_p, radius,
                            volume, float(rho_f), float(mu_f), g, k, exchange, force)
        _cell.cell_source(cell, exchange, source)
        return CellExchange(GapLocation(cell, y_hat), alpha, k, exchange, force, source, volume)

    def _mean_velocity(self, loc: GapLocation) -> np.ndarray:
        u = self.flow.velocity
        return u[loc.cell] if loc.weights is None else loc.weights @ u

    def velocity_at(self, loc: GapLocation) -> np.ndarray:
        """The closure's profile across the local aperture at the grains, (n, 3) [m/s], of the gap-averaged
        velocity of the grain's cell (or its kernel mean): the parabola, or the Brinkman profile at the λ of
        the grain's cell (``GapFlow.profile``)."""
        return self.flow.profile(self._mean_velocity(loc), loc.y_hat, loc.cell)

    def vorticity_at(self, loc: GapLocation) -> np.ndarray:
        """The profile's vorticity at the grains, (n, 3) [1/s]: ``-12 (ŷ/b²) (n × ū)`` for the parabola
        (``GapFlow.profile_vorticity``)."""
        return self.flow.profile_vorticity(self._mean_velocity(loc), loc.y_hat, loc.cell)

    def pressure_gradient_at(self, loc: GapLocation) -> np.ndarray:
        """The pressure gradient at the grains, (n, 3) [Pa/m]: their cell's (``GapFlow.pressure_gradient``, in
        the cell's plane; uniform across the gap), or its kernel mean."""
        g = self.flow.pressure_gradient()
        return g[loc.cell] if loc.weights is None else loc.weights @ g

    def set_grain_drag(self, loc: GapLocation | None, k) -> None:
        """The grains' drag coefficients ``k`` (n,) [kg/s] for the Brinkman closure: ``β = spread(loc, k) / V``
        per cell [kg/(m³ s)], spread as the momentum source is (own cell or the kernel), into
        ``GapFlow.set_drag_density`` for the next solve. ``loc`` None: no grains, β = 0. With the parabolic
        closure the flow has no use for it and nothing is done."""
        if self.flow.closure != "brinkman":
            return
        if loc is None:
            self.flow.set_drag_density(np.zeros(self.n_cells))
            return
        self.flow.set_drag_density(self.spread(loc, np.asarray(k, dtype=np.float64)) / self.cell_volume)

    def gather(self, loc: GapLocation, field) -> np.ndarray:
        """A cell field (k,) at the grains: the value of each grain's cell (or its kernel mean)."""
        f = np.asarray(field)
        return f[loc.cell] if loc.weights is None else loc.weights @ f

    def spread(self, loc: GapLocation, values):
        """Per-cell sums of per-grain ``values`` ((n,) or (n, 3)): each into the grain's own cell, or over the
        cells near it with the kernel weights (``W.T v``; the sums are kept exactly, the rows of W summing to 1)."""
        v = np.asarray(values, float)
        if loc.weights is not None:
            return np.asarray(loc.weights.T @ v)
        cells = loc.cell
        if v.ndim == 1:
            return np.bincount(cells, weights=v, minlength=self.n_cells)
        return np.stack([np.bincount(cells, weights=v[:, c], minlength=self.n_cells) for c in range(v.shape[1])], 1)

    def set_void_fraction(self, alpha):
        self.flow.set_void_fraction(alpha)

    def set_particle_force(self, force):
        """An explicit source only: ``force`` (k, 3) [N] per cell (an implicit drag set before set to zero)."""
        self.flow.set_particle_force(force)
        if np.any(self.flow.implicit_drag):
            self.flow.set_implicit_drag(np.zeros(self.n_cells))

    def set_drag_exchange(self, loc: GapLocation, k, u_p, other) -> None:
        """The fluid's source for grain drag ``K (u_seen - u_p)`` and other exchange forces ``other`` (n, 3) [N],
        taken implicitly (``drag = "implicit"``): ``K_imp = W^T (K c) / V`` on each cell's own ū into
        ``GapFlow.set_implicit_drag``, and ``W^T (K u_p - other)`` [N] explicitly, with ``c`` the profile's factor
        at each grain (``u_seen = c W ū``: ``GapFlow.profile`` of a unit mean; for the Brinkman closure at the
        λ of the last solve); and β for the Brinkman closure (:meth:`set_grain_drag`). ``k`` (n,) [kg/s],
        ``u_p`` (n, 3) [m/s]."""
        k = np.asarray(k, dtype=np.float64)
        c = self.flow.profile(np.ones((len(k), 3)), loc.y_hat, loc.cell)[:, 0]
        self.flow.set_particle_force(self.spread(loc, k[:, None] * np.asarray(u_p, dtype=np.float64)
                                                 - np.asarray(other, dtype=np.float64)))
        self.flow.set_implicit_drag(self.spread(loc, k * c) / self.cell_volume)
        self.set_grain_drag(loc, k)

    def courant_rate(self) -> float:
        """The flow's advective Courant number per second of step [1/s] (``GapFlow.courant_rate``, with no-slip
        edges the explicit viscous rate where it is larger)."""
        return self.flow.courant_rate()

    def drag_relaxation_time(self, loc: GapLocation, k, rho_f: float) -> float:
        """The shortest time [s] in which the explicit drag relaxes a cell's flow to its grains',
        ``rho_f alpha V / sum K`` over the cells that hold grains (``transport.substeps``; inf: none)."""
        total = self.spread(loc, np.asarray(k, dtype=np.float64))
        held = total > 0
        if not held.any():
            return math.inf
        return float(np.min(rho_f * self.flow.alpha[held] * self.cell_volume[held] / total[held]))

    def step(self, dt):
        return self.flow.step(dt)

    def flow_rates(self) -> dict:
        return self.flow.flow_rates()

    def pressure_drop(self) -> float:
        """Mean inlet pressure [Pa] (outlets at 0)."""
        return float(np.mean(self.flow.boundary_pressure("inlet")))

    def write_vtu(self, path):
        self.flow.write_vtu(path)

    def state(self) -> dict:
        return self.flow.state()

    def restore(self, state: dict) -> None:
        self.flow.restore(state)

    def refactor(self) -> None:
        """Drop the cached factorisation: the next solve factorises afresh (done at every checkpoint,
        so a resumed run and an uninterrupted one solve alike)."""
        self.flow.drop_factorisation()


KERNEL_SKIN = 0.25
"""``VolumeModel``'s default skin of the kernel candidate lists, in kernel widths."""


class VolumeModel:
    """The 3-D volume-averaged solver behind the run's fluid interface (see the module docstring)."""

    name = "volume"
    implicit_drag = True

    def __init__(self, solver, *, kernel_width: float, kernel: str = "balanced", skin: float | None = None,
                 spread: str = "gaussian", kernel_width_across: float | None = None):
        """``kernel_width`` [m]: the standard deviation sigma of the Gaussian that spreads each grain's volume
        and force over the cells near it and gathers the fluid at the grain (a few grain radii, so cells may
        be smaller than a grain); the kernel of ``transport.coupling.exchange``, as ``TwoWayCoupling``'s.
        ``kernel``: "balanced" (cell factors that keep a uniform suspension uniform at walls,
        ``exchange.kernel_balance``) or "truncated" (the plain kernel cut at the boundary).
        ``skin`` [m] > 0: how far a grain may move before :meth:`kernel_exchange` lists its candidate cells
        afresh (``exchange.kernel_candidates``; default ``KERNEL_SKIN`` kernel widths). Time only, not numbers.
        ``spread``: ``"gaussian"`` (the above) or ``"diffusion"``: each grain into its cell (the nearest
        centre), the cell fields smoothed by diffusion for ``T = kernel_width² / 2``, zero flux at every
        boundary (``transport.coupling.diffusion``; ``kernel`` and ``skin`` are the Gaussian's: a uniform
        field stays uniform at walls by construction, and there are no candidate lists).
        ``kernel_width_across`` [m] (diffusion only; None: isotropic): the kernel's standard deviation across
        the gap, in (0, kernel_width]; the diffusivity ``I - (1 - ε) g g^T``, ``ε = (across / width)²``, with
        ``g`` each cell's gap normal (``coupling.gap_normal``, ``coupling.diffusion.anisotropic_weights``)."""
        if spread not in VOLUME_SPREADS:
            raise ValueError(f"spread = {spread!r} must be one of {VOLUME_SPREADS}")
        if not (np.isfinite(kernel_width) and kernel_width > 0):
            raise ValueError(f"kernel_width = {kernel_width!r} must be a finite number > 0 [m]")
        skin = KERNEL_SKIN * kernel_width if skin is None else skin
        if not (np.isfinite(skin) and skin > 0):
            raise ValueError(f"skin = {skin!r} must be a finite number > 0 [m]")
        self.skin = float(skin)
        if kernel not in KERNELS:
            raise ValueError(f"kernel = {kernel!r} must be one of {KERNELS}")
        if kernel_width_across is not None:
            if spread != "diffusion":
                raise ValueError(f"kernel_width_across = {kernel_width_across!r} is for spread = 'diffusion', not "
                                 f"{spread!r}")
            if not (np.isfinite(kernel_width_across) and 0 < kernel_width_across <= kernel_width):
                raise ValueError(f"kernel_width_across = {kernel_width_across!r} must lie in (0, kernel_width = "
                                 f"{kernel_width!r}] [m]")
        if spread == "diffusion" and kernel != "balanced":
            raise ValueError(f"kernel = {kernel!r} is for spread = 'gaussian' (the diffusion kernel keeps a uniform "
                             "field uniform at walls by construction)")
        self.solver = solver
        self.cell_volume = solver.mesh.cell_volume
        self.n_cells = solver.mesh.n_cells
        self.kernel_width = float(kernel_width)
        self.kernel = kernel
        self.spread_kind = spread
        self.kernel_width_across = None if kernel_width_across is None else float(kernel_width_across)
        self.diffusion = None
        self._su = None  # (U, S U) of the last smoothing of the solver's velocity (diffusion kernel)
        self._volumes = None  # (radius, 4/3 pi r³) of the last call (diffusion kernel)
        if spread == "diffusion":
            m = solver.mesh
            across = self.kernel_width_across
            self.diffusion = DiffusionKernel.from_mesh(
                m, self.kernel_width, gap_normal=None if across is None else mesh_gap_normals(m),
                ratio=1.0 if across is None else (across / self.kernel_width) ** 2)
            # the grains' cells: bins of about a cell (the ring search stops after one or two rings)
            self._cells = CentreGrid(m.cell_centre, float(np.cbrt(np.mean(m.cell_volume))))
            return
        self._centres = cKDTree(solver.mesh.cell_centre)
        self._grid = kernel_grid(solver.mesh.cell_centre, self.kernel_width)
        self._factor = (kernel_balance(solver.mesh.cell_centre, self.cell_volume, self.kernel_width,
                                       cell_tree=self._centres) if kernel == "balanced" else None)

    def locate(self, pos) -> KernelLocation:
        """The kernel matrix of grain centres ``pos`` (n, 3) [m] (a grain a hair outside the cells at a rough
        wall still has a nearest cell centre, its own cell when no centre lies within the kernel's reach)."""
        pos = np.ascontiguousarray(pos, dtype=np.float64).reshape(-1, 3)
        if self.diffusion is not None:
            if not np.all(np.isfinite(pos)):
                raise ValueError("position contains NaN or infinite values")
            own = self._own_cells(pos)[0]
            return KernelLocation(own, DiffusionWeights(self.diffusion, own))
        return KernelLocation(*kernel_locate(pos, self.cell_volume, self.kernel_width, self._grid,
                                             cell_factor=self._factor))

    def _own_cells(self, x, track=None):
        """The nearest cell centre of each grain and the track for the next call (``CentreGrid.nearest_tracked``;
        ``track`` only a shortcut)."""
        with _threads_for(len(x)):
            return self._cells.nearest_tracked(x, track)

    def kernel_exchange(self, pos, u_p, radius, *, rho_f: float, mu_f: float, floor: float,
                        candidates: KernelCandidates | None = None) -> KernelExchange | DiffusionExchange:
        """Free spheres, fused: the kernel matrix, the void fraction, Di Felice's drag at the kernel means of the
        void fraction and the velocity, and the fluid's implicit and explicit sources, in passes over arrays
        (``transport.coupling._kernel_exchange``). The same numbers, to the bit, as ``locate``, ``spread``,
        ``gather``, ``velocity_at``, ``coupling.drag.drag_coefficients`` and ``exchange.momentum_split`` in turn
        (scipy's sparse products sum in the order these passes do).

        Parameters
        ----------
        pos, u_p : (n, 3) float64 [m], [m/s], n >= 1; radius : (n,) float64 [m], > 0
        rho_f : [kg/m³]; mu_f : [Pa s]; floor : (0, 1], the smallest cell void fraction
        candidates : the last call's ``KernelExchange.candidates`` (or None): the kernel's candidate cells of
            each grain slot, kept while the grain there stays within the model's ``skin`` of where they were
            listed (``exchange.kernel_candidates``). Only a shortcut: the numbers do not depend on it.

        With the diffusion kernel (``spread = "diffusion"``): the grains' cells, the void fraction, Di Felice's
        drag at ``S alpha`` and ``S U`` at the grain's cell, the sources (one smoothing of ``K`` and ``K u_p``),
        as a :class:`DiffusionExchange`; ``candidates`` is then the last call's ``DiffusionExchange.candidates``
        (a ``NearestTrack`` of its grains' cells: only a shortcut, the cells are the nearest centres whatever
        it holds). ``S U`` is taken from the last
        :meth:`kernel_forces` when the solver's velocity is still the one it smoothed (compared to the bit).
        The same numbers, to the bit, as the general path through ``DiffusionWeights``.
        """
        if not (0 < floor <= 1):
            raise ValueError(f"floor = {floor!r} must lie in (0, 1]")
        if not (rho_f > 0 and mu_f > 0):
            raise ValueError(f"rho_f = {rho_f!r} and mu_f = {mu_f!r} must be > 0")
        x = np.ascontiguousarray(pos, dtype=np.float64).reshape(-1, 3)
        n, kc = len(x), self.n_cells
        if n == 0:
            raise ValueError("kernel_exchange needs at least one grain")
        if not np.all(np.isfinite(x)):
            raise ValueError("pos contains NaN or infinite values")
        u_p = np.ascontiguousarray(u_p, dtype=np.float64).reshape(n, 3)
        radius = np.ascontiguousarray(radius, dtype=np.float64).reshape(n)
        if not np.all(radius > 0):
            raise ValueError("radius must be > 0 [m]")
        if self.diffusion is not None:
            return self._diffusion_exchange(x, u_p, radius, float(rho_f), float(mu_f), float(floor),
                                            candidates if isinstance(candidates, NearestTrack) else None)
        cand = kernel_candidates(x, self.kernel_width, self._grid, self.skin, candidates)
        own, start, used, cols, w = _kernel_slots(x, self._grid, self.cell_volume, self.kernel_width, self._factor,
                                                  None, cand)
        alpha, solid = np.empty(kc), np.empty(kc)
        volume = 4.0 / 3.0 * np.pi * radius ** 3  # numpy's, as the general path's (numba's pow may differ by an ulp)
        k, ku = np.empty(n), np.empty((n, 3))
        implicit, explicit = np.empty(kc), np.empty((kc, 3))
        u = np.ascontiguousarray(self.solver.U, dtype=np.float64)
        with _threads_for(n):
            parts = numba.get_num_threads()  # cell ranges of the per-cell sums: any number gives the same bits
            _kx.kernel_void_fraction(start, used, cols, w, volume, self.cell_volume, float(floor), parts, solid,
                                     alpha)
            _kx.kernel_drag(start, used, cols, w, alpha, u, u_p, radius, float(rho_f), float(mu_f), k, ku)
            _kx.kernel_source(start, used, cols, w, k, ku, self.cell_volume, parts, implicit, explicit)
        return KernelExchange(own, alpha, k, implicit, explicit, volume, (start, used, cols, w), cand)

    def _smoothed_velocity(self):
        """``S U`` of the solver's velocity now, from the last call's if ``U`` is the same to the bit: (k, 4), the
        fourth column zero (the sweeps' padding; the passes over grains read the first three)."""
        u = np.ascontiguousarray(self.solver.U, dtype=np.float64)
        self._su = _kept(self._su, u, lambda: self.diffusion.smooth(u, padded=True))  # (k, 4): S U, a zero column
        return self._su[1]

    def _diffusion_exchange(self, x, u_p, radius, rho_f, mu_f, floor, track) -> DiffusionExchange:
        n, kern, vc = len(x), self.diffusion, self.cell_volume
        own, track = self._own_cells(x, track)
        volume = self._grain_volumes(radius)
        # each operation as the general path does it (Simulation.couple through DiffusionWeights); the smoothing
        # is column by column and deterministic, so columns together or apart, or S U kept from the last
        # kernel_forces, give the same bits
        solid = kern.spread(own, volume)
        alpha = np.clip(1.0 - solid / vc, floor, 1.0)
        seen_alpha = kern.smooth(alpha)
        seen_u = self._smoothed_velocity()
        kq = np.empty((n, 4))  # K and K u_p side by side: the four columns of one spread
        rows = _unit_rows(own)
        with _threads_for(n):  # W alpha = (S alpha)[own] exactly
            _kx.kernel_drag(*rows, seen_alpha, seen_u, u_p, radius, rho_f, mu_f, kq[:, 0], kq[:, 1:])
        src = kern.spread(own, kq)
        return DiffusionExchange(own, alpha, kq[:, 0].copy(), src[:, 0] / vc, src[:, 1:] / vc[:, None], volume,
                                 rows, DiffusionWeights(kern, own), track)

    def _grain_volumes(self, radius):
        """``4/3 pi r³`` (numpy's, as the general path's), kept while the radii are the same to the bit."""
        def make():
            volume = 4.0 / 3.0 * np.pi * radius ** 3
            volume.flags.writeable = False  # handed out again next call
            return volume

        self._volumes = _kept(self._volumes, radius, make)
        return self._volumes[1]

    def kernel_forces(self, ex: KernelExchange | DiffusionExchange, u_p, *, rho_f: float, gravity):
        """After the fluid step: the drag ``K (W U - u_p)`` (n, 3) [N] at the solver's velocity now and the force
        on the grains with buoyancy ``-rho_f V_p g`` (n, 3) [N] (``gravity`` (3,) [m/s²]), as ``exchange, force``;
        ``ex`` from :meth:`kernel_exchange`, ``u_p`` the velocities it was given."""
        start, used, cols, w = ex.rows
        if isinstance(ex, DiffusionExchange):  # at the grains' cells of the smoothed S U
            u = self._smoothed_velocity()
        else:
            u = np.ascontiguousarray(self.solver.U, dtype=np.float64)
        n = len(used)
        u_p = np.ascontiguousarray(u_p, dtype=np.float64).reshape(n, 3)
        g = np.ascontiguousarray(gravity, dtype=np.float64).reshape(3)
        exchange, force = np.empty((n, 3)), np.empty((n, 3))
        with _threads_for(n):
            _kx.kernel_forces(start, used, cols, w, u, u_p, ex.k, ex.volume, float(rho_f), g, exchange, force)
        return exchange, force

    def set_momentum_source(self, implicit, explicit) -> None:
        """The fluid's particle source ``S_exp - K_imp U``: ``implicit`` (k,) [kg/(m³ s)], ``explicit`` (k, 3) [N/m³]."""
        self.solver.set_momentum_source(explicit=explicit, implicit=implicit)

    def velocity_at(self, loc: KernelLocation) -> np.ndarray:
        """``W U``, (n, 3) [m/s]: the adjoint of the spread, of the solver's current velocity."""
        return loc.weights @ self.solver.U

    def vorticity_at(self, loc: KernelLocation) -> np.ndarray:
        """``W curl U``, (n, 3) [1/s], from the least-squares cell velocity gradient."""
        return loc.weights @ self.solver.vorticity()

    def pressure_gradient_at(self, loc: KernelLocation) -> np.ndarray:
        """``W grad p``, (n, 3) [Pa/m], from the least-squares cell pressure gradient."""
        return loc.weights @ self.solver.pressure_gradient()

    def kernel_pressure_gradient(self, ex: KernelExchange | DiffusionExchange) -> np.ndarray:
        """``W grad p`` (n, 3) [Pa/m] at the grains of :meth:`kernel_exchange`'s ``ex``, of the solver's pressure now:
        the same bits as :meth:`pressure_gradient_at` (the Gaussian's rows in scipy's order; the diffusion
        kernel's ``(S grad p)`` at the grains' cells)."""
        gp = self.solver.pressure_gradient()
        field = self.diffusion.smooth(gp) if isinstance(ex, DiffusionExchange) else np.ascontiguousarray(gp)
        out = np.empty((len(ex.rows[1]), 3))
        with _threads_for(len(out)):
            _kx.kernel_gather(*ex.rows, field, out)
        return out

    def gather(self, loc: KernelLocation, field) -> np.ndarray:
        """A cell field (k,) at the grains, ``W phi`` (for the void fraction: capped at 1, which a kernel mean
        of values <= 1 may exceed by rounding)."""
        return np.minimum(loc.weights @ np.asarray(field, dtype=np.float64), 1.0)

    def spread(self, loc: KernelLocation, values):
        """Per-cell sums ``W.T v`` of per-grain ``values`` ((n,) or (n, 3)); conserves ``sum v``."""
        return loc.weights.T @ np.asarray(values, dtype=np.float64)

    def set_drag_exchange(self, loc: KernelLocation, k, u_p, other) -> None:
        """The fluid's source for grain drag ``K (u_f - u_p)`` and other exchange forces ``other`` (n, 3) [N]:
        ``K_imp = W.T K / V`` on the fluid's own velocity, ``S_exp = W.T (K u_p - other) / V``
        (``exchange.momentum_split``; ``k`` (n,) [kg/s], ``u_p`` (n, 3) [m/s])."""
        implicit, explicit = momentum_split(loc.weights, k, u_p, other, self.cell_volume)
        self.solver.set_momentum_source(explicit=explicit, implicit=implicit)

    def set_void_fraction(self, alpha):
        self.solver.set_void_fraction(alpha)

    def set_particle_force(self, force):
        """An explicit source only: ``force`` (k, 3) [N] per cell (the implicit part set to zero)."""
        self.solver.set_momentum_source(explicit=np.asarray(force) / self.cell_volume[:, None],
                                        implicit=np.zeros(self.n_cells))

    def courant_rate(self) -> float:
        """The largest cell Courant number per second of step of the current fluxes [1/s] (``FluidSolver.courant``)."""
        return self.solver.courant(1.0)

    def step(self, dt):
        return self.solver.step(dt)

    def flow_rates(self) -> dict:
        return {k: float(v) for k, v in self.solver.flow_rates().items()}

    def pressure_drop(self) -> float:
        """Area-weighted mean inlet pressure [Pa] (outlets at 0)."""
        m = self.solver.mesh
        p_b = self.solver.boundary_pressure()
        sl = m.patch_faces(m.patches_of_kind("inlet")[0])
        ni = m.n_internal_faces
        area = np.linalg.norm(m.face_area[sl], axis=1)
        return float(np.sum(p_b[sl.start - ni:sl.stop - ni] * area) / area.sum())

    def write_vtu(self, path):
        self.solver.write_vtu(path)

    def state(self) -> dict:
        return {"solver": self.solver.state()}

    def restore(self, state: dict) -> None:
        self.solver.restore(state["solver"])

    def refactor(self) -> None:
        pass
