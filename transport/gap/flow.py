"""Gap-averaged flow on a mid-surface network: steady local cubic law and transient momentum with inertia.

Equations (per unit area of mid-surface; ``ū`` the gap-averaged fluid velocity
in the plane of the surface, ``b`` the local aperture, ``α`` the fluid volume
fraction, ``f_p`` the momentum source from the particles per unit gap volume):

    ∂(α b)/∂t + ∇·(α b ū) = 0                                                   (continuity)
    ρ [∂ū/∂t + (6/5) ū·∇ū] = -∇p - 12 μ ū / b² + f_p / α                         (momentum)

the second being the conservative gap-averaged momentum
``ρ [∂(α b ū)/∂t + (6/5) ∇·(α b ū ū)] = -α b ∇p - α 12 μ ū / b + b f_p`` divided
by ``α b`` with continuity (Gondret & Rabaud 1997, Phys. Fluids 9, 3267, for the
6/5 factor and the friction; the wall friction acts on the fluid fraction of
the gap). Steady and without inertia it is the local cubic law (Reynolds
equation) ``∇·(α T ∇p) = 0``, ``T = b³ / (12 μ)`` (Zimmerman & Bodvarsson 1996).
``p`` is the pressure less the hydrostatic part (gravity does not appear).
Options: ``closure = "brinkman"`` replaces the parabola's friction and profile by those of a Brinkman
slot with the grains' drag per unit volume (friction ``(12 μ / b²) φ(λ)``, :mod:`transport.gap.laws`);
``edges = "no_slip"`` adds the in-plane viscous stress ``μ ∇²ū`` with no-slip wall edges.

Discretisation (:mod:`transport.gap.mesh` builds the graph): the unknowns are
the normal velocity ``u_k`` of every link (a C-grid, as in the semi-implicit
unstructured shallow-water schemes of Casulli & Walters 2000, Int. J. Numer.
Meth. Fluids 32, 331) and the pressure of every cell and junction node. A
link's steady conductance is the series cubic-law resistance of its two
half-cells, ``G = l / (d_a / T_a + d_b / T_b)``, and its friction coefficient
``κ = b l / (d G)`` (``= 12 μ / b²`` for a uniform aperture), so the steady
state of the momentum equation is exactly the two-point cubic law. Friction
and pressure are implicit, advection (first-order upwind, advective form, the
6/5 factor) and the particle source explicit. Continuity is solved exactly
(sparse direct solver) at every cell and junction node: a junction node has
no storage, so the fluxes of the 3 or 4 cells that meet there sum to zero.

Valid for: laminar flow with a parabolic profile across the gap (gap Reynolds
number ``ρ ū b / μ`` up to O(10³) is fine for the profile in a smooth slot; the
in-plane inertia is the 6/5-weighted convection), walls that vary slowly over a
few apertures (the local cubic law overpredicts the flow of rough walls whose
aperture changes over lengths comparable to the aperture), cells much larger
than the aperture and orthogonal two-point geometry (rectangles, the quads of
the mid-surface export; skewed triangles lose consistency).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _kernels as K
from .laws import (PROFILE_FACTOR, brinkman_friction_factor, brinkman_lambda, brinkman_velocity, brinkman_vorticity,
                   friction_coefficient, parabolic_velocity, parabolic_vorticity, transmissivity, wall_shear_stress)
from .mesh import GapMesh

__all__ = ["Velocity", "Pressure", "GapFlow", "StepInfo", "CLOSURES", "EDGES"]

CLOSURES = ("parabolic", "brinkman")
"""The profile across the gap: the clean-gap parabola (cubic law), or the Brinkman slot of the grains' drag."""
EDGES = ("free_slip", "no_slip")
"""The in-plane stress: none, the wall edges free-slip (the Hele-Shaw model); or the in-plane viscous stress
``μ ∇²ū`` with ``ū = 0`` on the wall edges (the Brinkman–Hele-Shaw model)."""

_INTERIOR, _JUNCTION, _PRESSURE, _VELOCITY = 0, 1, 2, 3


@dataclass(frozen=True)
class Velocity:
    """Velocity inlet: gap-averaged speed ``value`` [m/s] *into* the domain (scalar, or one per edge of the group).

    The inflow of an edge is ``α b l u`` with α and b of the cell inside.
    """

    value: object


@dataclass(frozen=True)
class Pressure:
    """Pressure outlet (or inlet): ``value`` [Pa] on every edge of the group (scalar, or one per edge)."""

    value: object


@dataclass(frozen=True)
class StepInfo:
    """What one :meth:`GapFlow.step` did: time step [s], advective Courant number, continuity residual [m³/s]."""

    dt: float
    courant: float
    continuity_residual: float


PCG_RTOL = 1e-13
"""Smallest relative residual (2-norm, against the right-hand side) the preconditioned CG aims at; the
target is the larger of this and twice the relative residual of the last direct solve (its round-off
floor: 3e-12 on the 22 500-cell reference network), so CG is as exact as the direct solver."""
PCG_MAXITER = 30
PCG_REFACTOR = 10
"""More CG iterations than this: the factorisation is renewed for the next solve."""


def _dot(u: np.ndarray, v: np.ndarray) -> float:
    """Inner product without BLAS (threaded BLAS level-1 calls on a busy machine cost milliseconds)."""
    return float(np.add.reduce(u * v))


def _pcg(matrix, rhs, x0, precondition, rtol, maxiter):
    """Preconditioned conjugate gradients for the SPD ``matrix``; ``(x, iterations)`` or ``(None, maxiter)``.

    Stops when the true residual ``|rhs - matrix x|`` is at most ``rtol |rhs|`` (checked, not the
    recursive one).
    """
    bnorm = np.sqrt(_dot(rhs, rhs))
    if bnorm == 0.0:
        return np.zeros_like(rhs), 0
    x = x0.copy()
    r = rhs - matrix @ x
    z = precondition(r)
    p = z.copy()
    rz = _dot(r, z)
    for it in range(maxiter + 1):
        if np.sqrt(_dot(r, r)) <= rtol * bnorm:
            true = rhs - matrix @ x
            if np.sqrt(_dot(true, true)) <= rtol * bnorm:
                return x, it
            r = true  # the recursive residual drifted: restart from the true one
            z = precondition(r)
            p = z.copy()
            rz = _dot(r, z)
        ap = matrix @ p
        step = rz / _dot(p, ap)
        x += step * p
        r -= step * ap
        z = precondition(r)
        rz_new = _dot(r, z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return None, maxiter


def _sum_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``out[i] = sum of values[index == i]``, (n,) or (n, 3) (np.bincount; np.add.at is slower)."""
    if values.ndim == 1:
        return np.bincount(index, weights=values, minlength=n).astype(np.float64, copy=False)
    out = np.empty((n, values.shape[1]))
    for j in range(values.shape[1]):
        out[:, j] = np.bincount(index, weights=values[:, j], minlength=n)
    return out


_STATE_ARRAYS = ("alpha", "_alpha_link", "_alpha_prev", "particle_force", "pressure", "junction_pressure", "_c", "_s",
                 "q_link", "u_link", "_residual", "velocity", "drag_density", "lam", "implicit_drag")
"""The arrays that change as the flow runs (the links and the mesh are rebuilt from the same inputs)."""


class GapFlow:
    """Gap-averaged flow on a :class:`~transport.gap.mesh.GapMesh`.

    Parameters
    ----------
    mesh : GapMesh
    mu : float [Pa s]
        Dynamic viscosity, > 0.
    rho : float [kg/m³]
        Fluid density, > 0.
    bc : dict of str -> Velocity | Pressure
        Boundary conditions by line group; groups not named are walls (no flow).
        At least one Pressure group is needed in every connected part of the mesh.
    closure : "parabolic" or "brinkman"
        The profile across the gap. ``"parabolic"``: the clean gap's parabola and friction ``12 μ / b²``
        whatever the loading. ``"brinkman"``: the fully developed Brinkman slot of the grains' drag
        coefficient per unit volume β (:meth:`set_drag_density`): friction ``(12 μ / b²) φ(λ)`` and the
        profile of :func:`~transport.gap.laws.brinkman_velocity`, ``λ = (b/2) √(β / (α μ))``.
    edges : "free_slip" or "no_slip"
        ``"free_slip"``: no in-plane viscous stress, so the wall edges of the mid-surface (a slot's floor and
        ceiling) are free-slip. ``"no_slip"``: the momentum equation gains the in-plane viscous stress
        ``μ ∇²ū`` (the gap average of ``μ ∇²_∥ u``; the Brinkman term of Hele-Shaw flow, Zeng et al. 2003,
        J. Fluid Mech. 490, 97; Gondret et al. 1997, Phys. Fluids 9, 1841), explicit, on the two-point cell
        Laplacian of the cell velocities, with ``ū = 0`` on every wall edge (edges of one cell without a
        boundary condition). Junction and inlet/outlet edges carry no viscous stress.

    Notes
    -----
    State: link velocities (fluid at rest at first), cell pressures. Inputs for
    the coupling: :meth:`set_void_fraction` (α per cell) and
    :meth:`set_particle_force` (the force of the particles on the fluid in each
    cell [N], an explicit source in the next solve); with ``closure = "brinkman"``,
    :meth:`set_drag_density` (β per cell).

    Brinkman closure, when λ is taken: each solve first sets ``lam`` (k,) from the β and α set before it and
    solves with it; ``lam`` then stays the λ the current velocity was computed with, and :meth:`velocity_at`,
    :meth:`vorticity_at`, :meth:`wall_shear` and :meth:`friction` use it. In a coupled run
    (``Simulation.step``: couple, fluid step, DEM sub-steps) fluid step n solves with λ^n = λ(β^n, α^n) of
    coupling n, and coupling n + 1 gathers the ū^{n+1} of that step with the profile of that same λ^n:
    a velocity and its profile always belong to one λ, and the grains' forces over the DEM sub-steps of
    step n + 1 come from that pair. ``lam`` and ``drag_density`` are part of :meth:`state` (a resumed run
    repeats the uninterrupted one).
    """

    def __init__(self, mesh: GapMesh, *, mu: float, rho: float, bc: dict, closure: str = "parabolic",
                 edges: str = "free_slip"):
        if not isinstance(mesh, GapMesh):
            raise TypeError(f"mesh must be a GapMesh, got {type(mesh).__name__}")
        for name, v in (("mu", mu), ("rho", rho)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} must be a finite number > 0")
        if closure not in CLOSURES:
            raise ValueError(f"closure = {closure!r} must be one of {CLOSURES}")
        self.mesh, self.mu, self.rho = mesh, float(mu), float(rho)
        self.closure = closure
        if edges not in EDGES:
            raise ValueError(f"edges = {edges!r} must be one of {EDGES}")
        self.edges = edges
        self._build_links(bc)
        if edges == "no_slip":
            self._build_viscous()
        k = mesh.n_cells
        self.alpha = np.ones(k)
        self._alpha_prev = np.ones(k)
        self._alpha_link = np.ones(self.n_links)
        self.particle_force = np.zeros((k, 3))
        self._has_force = False
        self.drag_density = np.zeros(k)  # β [kg/(m³ s)] for the next solve (Brinkman closure)
        self.lam = np.zeros(k)  # λ of the last solve (Brinkman closure; 0: the parabola)
        self.implicit_drag = np.zeros(k)  # K_imp [kg/(m³ s)] of the grains' drag taken implicitly (set_implicit_drag)
        self.u_link = np.zeros(self.n_links)
        self.pressure = np.zeros(k)
        self.junction_pressure = np.zeros(self.n_junctions)
        self.time = 0.0
        self._c = self._s = None
        self._residual = np.zeros(k + self.n_junctions)
        self._factor = None
        self._factor_key = None
        self._matrix_key = None
        self._direct_residual = 0.0
        self.pcg_iterations = 0
        self._update_fluxes()

    # ------------------------------------------------------------------ setup
    def _build_links(self, bc: dict) -> None:
        m = self.mesh
        bc = dict(bc)
        for name, cond in bc.items():
            if name not in m.group_names:
                raise ValueError(f"boundary condition for {name!r}: no such line group; groups: {m.group_names}")
            if name == "junction":
                raise ValueError("'junction' is the internal intersection line, not a boundary")
            if not isinstance(cond, (Velocity, Pressure)):
                raise TypeError(f"boundary condition for {name!r} must be Velocity or Pressure, got {cond!r}")
        if not any(isinstance(c, Pressure) for c in bc.values()):
            raise ValueError("at least one line group needs a Pressure condition (the pressure level)")
        faces_of_edge = np.argsort(m.face_edge, kind="stable")
        start = np.concatenate([[0], np.cumsum(m.edge_n_cells)])
        k = m.n_cells
        la, lb, kind, fa, fb, value, edge = [], [], [], [], [], [], []

        def add(cell_a, node_b, link_kind, face_a, face_b, val, edges):
            n = len(cell_a)
            la.append(cell_a)
            lb.append(np.broadcast_to(node_b, (n,)))
            kind.append(np.full(n, link_kind))
            fa.append(face_a)
            fb.append(np.broadcast_to(face_b, (n,)))
            value.append(np.broadcast_to(val, (n,)))
            edge.append(np.broadcast_to(edges, (n,)))
            return sum(len(x) for x in la) - n + np.arange(n)  # the new links' indices

        # interior edges: one link between the two cells
        two = np.nonzero(m.edge_n_cells == 2)[0]
        f2 = faces_of_edge[start[two][:, None] + np.arange(2)]
        add(m.face_cell[f2[:, 0]], m.face_cell[f2[:, 1]], _INTERIOR, f2[:, 0], f2[:, 1], 0.0, two)
        # junction edges: a node each, one half-link per cell
        jun = m.junction_edges()
        self.junction_edge = jun
        for j, e in enumerate(jun):
            fs = faces_of_edge[start[e]:start[e + 1]]
            add(m.face_cell[fs], k + j, _JUNCTION, fs, -1, 0.0, e)
        # boundary conditions: a half-link per edge to a prescribed pressure or flux
        self.bc_groups = {}
        for name, cond in bc.items():
            es = m.group_edges(name)
            v = np.asarray(cond.value, dtype=np.float64)
            if v.ndim == 0:
                v = np.full(es.shape, float(v))
            if v.shape != es.shape or not np.all(np.isfinite(v)):
                raise ValueError(f"boundary value of {name!r} must be finite, a scalar or one per edge "
                                 f"({len(es)}), got shape {v.shape}")
            kd = _VELOCITY if isinstance(cond, Velocity) else _PRESSURE
            fs = faces_of_edge[start[es]]
            self.bc_groups[name] = (kd, add(m.face_cell[fs], -1, kd, fs, -1, v, es))
        self.link_a = np.concatenate(la).astype(np.int64)
        self.link_b = np.concatenate(lb).astype(np.int64)
        self.link_kind = np.concatenate(kind)
        self.link_face_a = np.concatenate(fa).astype(np.int64)
        self.link_face_b = np.concatenate(fb).astype(np.int64)
        self.link_value = np.concatenate(value)
        self.link_edge = np.concatenate(edge).astype(np.int64)
        self.n_links = len(self.link_a)
        self.n_junctions = len(jun)
        # geometry
        da = m.face_dist[self.link_face_a]
        inner = self.link_kind == _INTERIOR
        db = np.where(inner, m.face_dist[np.maximum(self.link_face_b, 0)], 0.0)
        self.link_da, self.link_db = da, db
        self.link_d = da + db
        self.link_l = m.edge_length[self.link_edge]
        na = m.face_normal[self.link_face_a]
        nb = np.where(inner[:, None], m.face_normal[np.maximum(self.link_face_b, 0)], 0.0)
        n = na - nb
        self.link_n = n / np.linalg.norm(n, axis=1)[:, None]
        ba = m.aperture[self.link_a]
        bb = np.where(inner, m.aperture[np.maximum(self.link_b, 0) % k], 0.0)
        self.link_wa = np.where(inner, db / self.link_d, 1.0)  # weight of cell a at the edge
        self.link_bap = self.link_wa * ba + (1 - self.link_wa) * bb
        ta = transmissivity(ba, self.mu)
        tb = np.where(inner, transmissivity(np.where(inner, bb, 1.0), self.mu), 1.0)
        resist = da / ta + np.where(inner, db / tb, 0.0)
        self.link_g = self.link_l / resist  # steady conductance [m³/(Pa s)]
        self.link_kappa = self.link_bap * self.link_l / (self.link_d * self.link_g)
        # index arrays reused every step
        self._lb_cell = np.where(inner, self.link_b, self.link_a)  # cell b of interior links, else cell a
        self._inner = inner
        nf = len(m.face_cell)
        other = np.full(nf, -1)
        other[self.link_face_a[inner]] = self.link_b[inner]
        other[self.link_face_b[inner]] = self.link_a[inner]
        self._face_other = other
        self._face_r = np.ascontiguousarray(m.edge_mid[m.face_edge] - m.centre[m.face_cell])
        order = np.argsort(m.face_cell, kind="stable")  # faces grouped by cell (CSR)
        self._cf_face = order.astype(np.int64)
        self._cf_start = np.concatenate([[0], np.cumsum(np.bincount(m.face_cell, minlength=k))]).astype(np.int64)
        self._check_components()

    def _build_viscous(self) -> None:
        """The two-point cell Laplacian: interior links ``l / d`` (centre to centre), wall faces ``l / d_f``
        (centre to edge, ``ū = 0`` there), per unit cell area."""
        m = self.mesh
        inner = self._inner
        self._visc_a, self._visc_b = self.link_a[inner], self.link_b[inner]
        self._visc_c = self.link_l[inner] / self.link_d[inner]
        used = np.zeros(len(m.face_cell), bool)
        used[self.link_face_a] = True
        used[self.link_face_b[inner]] = True
        wall = ~used & (m.edge_n_cells[m.face_edge] == 1)
        self._wall_cell = m.face_cell[wall]
        self._wall_c = m.edge_length[m.face_edge[wall]] / m.face_dist[wall]
        k = m.n_cells
        total = _sum_by(self._visc_a, self._visc_c, k) + _sum_by(self._visc_b, self._visc_c, k)
        total += _sum_by(self._wall_cell, self._wall_c, k)
        self._visc_rate = float(np.max(total / m.area)) * self.mu / self.rho  # explicit stability: dt rate <= 1

    def _viscous(self) -> np.ndarray:
        """``(μ/ρ) ∇²ū`` along every link [m/s²] (two-point cell Laplacian, ``ū = 0`` on wall edges)."""
        m = self.mesh
        k = m.n_cells
        u = self.velocity
        flux = self._visc_c[:, None] * (u[self._visc_b] - u[self._visc_a])
        lap = _sum_by(self._visc_a, flux, k) - _sum_by(self._visc_b, flux, k)
        lap -= _sum_by(self._wall_cell, self._wall_c[:, None] * u[self._wall_cell], k)
        lap *= (self.mu / self.rho) / m.area[:, None]
        nrm = m.normal
        lap -= np.sum(lap * nrm, axis=1)[:, None] * nrm  # in the cell plane
        return K.link_component(np.ascontiguousarray(lap), self.link_a, self._lb_cell, self.link_wa, self.link_n)

    def _check_components(self) -> None:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        nn = self.mesh.n_cells + self.n_junctions
        inner = self.link_b >= 0
        g = coo_matrix((np.ones(int(inner.sum())), (self.link_a[inner], self.link_b[inner])), shape=(nn, nn))
        n_comp, label = connected_components(g, directed=False)
        has_p = np.zeros(n_comp, bool)
        has_p[label[self.link_a[self.link_kind == _PRESSURE]]] = True
        if not has_p.all():
            c = int(np.nonzero(~has_p)[0][0])
            cell = int(np.nonzero(label[: self.mesh.n_cells] == c)[0][0])
            p = self.mesh.centre[cell]
            raise ValueError(f"the part of the mesh around cell {cell} at ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m "
                             "has no Pressure boundary: its pressure level is undefined")

    # ------------------------------------------------------------------ inputs
    def set_void_fraction(self, alpha) -> None:
        """Fluid volume fraction per cell, (k,) in (0, 1]; used by the next step (α^{n+1})."""
        a = np.asarray(alpha, dtype=np.float64)
        if a.shape != (self.mesh.n_cells,):
            raise ValueError(f"void fraction must be ({self.mesh.n_cells},), got {a.shape}")
        bad = ~((a > 0) & (a <= 1))
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            raise ValueError(f"void fraction of cell {i} is {float(a[i])!r}; it must lie in (0, 1]")
        self.alpha = a.copy()
        self._alpha_link = self._link_interp(self.alpha)

    def set_particle_force(self, force) -> None:
        """Force of the particles on the fluid in each cell, (k, 3) [N]; its in-plane part drives the next solve."""
        f = np.asarray(force, dtype=np.float64)
        if f.shape != (self.mesh.n_cells, 3) or not np.all(np.isfinite(f)):
            raise ValueError(f"particle force must be a finite ({self.mesh.n_cells}, 3) array [N], got {f.shape}")
        self.particle_force = f.copy()
        self._has_force = bool(np.any(f != 0))

    def set_drag_density(self, beta) -> None:
        """Drag coefficient of the grains per unit gap volume per cell, ``β = Σ K / V``, (k,) [kg/(m³ s)], >= 0;
        it sets λ for the next solve (``closure = "brinkman"``; refused with the parabolic closure, which has
        no use for it)."""
        if self.closure != "brinkman":
            raise ValueError(f"set_drag_density is for closure = 'brinkman'; this flow's closure is {self.closure!r}")
        self.drag_density = self._drag_per_cell(beta, "drag density")

    def set_implicit_drag(self, k_imp) -> None:
        """The grains' drag taken implicitly, per cell: ``K_imp`` (k,) [kg/(m³ s)] >= 0 per unit gap volume, so
        that the particle force on the fluid is ``f_p = S - K_imp ū`` with ``S`` the explicit part of
        :meth:`set_particle_force`; along each link ``K_imp / α`` joins the friction ``κ φ`` (the link's
        value interpolated as α is), in the next solve. Zero (the default): the drag is all in ``S``."""
        self.implicit_drag = self._drag_per_cell(k_imp, "implicit drag")

    def _drag_per_cell(self, values, what: str) -> np.ndarray:
        """A copy of ``values`` as a (k,) float64 drag coefficient per unit gap volume [kg/(m³ s)], checked finite
        and >= 0 (``what`` names it in the error, with the first bad cell)."""
        v = np.array(values, dtype=np.float64)
        if v.shape != (self.mesh.n_cells,):
            raise ValueError(f"{what} must be ({self.mesh.n_cells},), got {v.shape}")
        bad = ~(np.isfinite(v) & (v >= 0))
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            raise ValueError(f"{what} of cell {i} is {float(v[i])!r}; it must be finite and >= 0 [kg/(m³ s)]")
        return v

    # ------------------------------------------------------------------ helpers
    def _friction_factor(self):
        """The links' friction over ``κ``: the closure's φ (None for the parabolic closure), plus
        ``K_imp / (α κ)`` of :meth:`set_implicit_drag` where one is set (None when neither applies, so the
        parabolic, explicit solve is the one it always was)."""
        phi = self._closure_factor()
        if not np.any(self.implicit_drag):
            return phi
        extra = self._link_interp(self.implicit_drag) / (self._alpha_link * self.link_kappa)
        return (1.0 if phi is None else phi) + extra

    def _closure_factor(self):
        """Brinkman closure: set ``lam`` from the drag density and α set for this solve and return the friction
        factor φ along the links (k_links,); None for the parabolic closure."""
        if self.closure != "brinkman":
            return None
        self.lam = brinkman_lambda(self.drag_density, self.alpha, self.mu, self.mesh.aperture)
        return self._link_interp(brinkman_friction_factor(self.lam))

    def _link_interp(self, cell_values: np.ndarray) -> np.ndarray:
        """Cell values (k,) or (k, 3) at the links: distance-weighted for interior links, cell a's otherwise."""
        a = cell_values[self.link_a]
        b = cell_values[self._lb_cell]
        w = self.link_wa if cell_values.ndim == 1 else self.link_wa[:, None]
        return b + w * (a - b)

    def _link_force(self) -> np.ndarray:
        """Particle source along each link, per unit gap volume [N/m³]."""
        if not self._has_force:
            return np.zeros(self.n_links)
        m = self.mesh
        f = self.particle_force / (m.area * m.aperture)[:, None]
        return K.link_component(f, self.link_a, self._lb_cell, self.link_wa, self.link_n)

    def _solve(self, c: np.ndarray, s: np.ndarray, storage: np.ndarray, key) -> None:
        """Continuity at every cell and junction node with ``Q_k = c_k (p_a - p_b) + s_k``; sets p and fluxes."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.linalg import splu

        k = self.mesh.n_cells
        nn = k + self.n_junctions
        a, b, kind = self.link_a, self.link_b, self.link_kind
        inner = b >= 0
        pres = kind == _PRESSURE
        vel = kind == _VELOCITY
        q_in = self._inlet_flux()
        rhs = _sum_by(a, np.where(inner, -s, 0.0) + np.where(pres, c * self.link_value - s, 0.0) + q_in, nn)
        rhs += _sum_by(b[inner], s[inner], nn)
        rhs[:k] -= storage
        if self._matrix_key != key:
            rows = np.concatenate([a[inner], b[inner], a[inner], b[inner], a[pres]])
            cols = np.concatenate([a[inner], b[inner], b[inner], a[inner], a[pres]])
            vals = np.concatenate([c[inner], c[inner], -c[inner], -c[inner], c[pres]])
            self._matrix = coo_matrix((vals, (rows, cols)), shape=(nn, nn)).tocsr()
            self._matrix_key = key
        p = None
        self.pcg_iterations = 0
        if self._factor_key != key and self._factor_key is not None and self._factor_key[0] == key[0]:
            # same kind of solve and dt, another void fraction: conjugate gradients preconditioned by
            # the factorisation of the earlier matrix (alpha changes little per step), else refactorise
            x0 = np.concatenate([self.pressure, self.junction_pressure])
            rtol = max(PCG_RTOL, 2.0 * self._direct_residual)
            p, its = _pcg(self._matrix, rhs, x0, self._factor.solve, rtol, PCG_MAXITER)
            self.pcg_iterations = its
            if p is None or its > PCG_REFACTOR:
                self._factor_key = None  # factorise this matrix now (p None) or for the next solve
        if p is None:
            if self._factor_key != key:
                self._factor = splu(self._matrix.tocsc(), permc_spec="MMD_AT_PLUS_A")  # less fill than COLAMD
                self._factor_key = key
            p = self._factor.solve(rhs)
            res = rhs - self._matrix @ p
            bnorm = np.sqrt(_dot(rhs, rhs))
            self._direct_residual = float(np.sqrt(_dot(res, res)) / bnorm) if bnorm > 0 else 0.0
        self.pressure = p[:k].copy()
        self.junction_pressure = p[k:].copy()
        pb = np.where(inner, p[np.maximum(b, 0)], np.where(pres, self.link_value, 0.0))
        q = c * (p[a] - pb) + s
        q[vel] = -q_in[vel]
        self._c, self._s = c, s
        self.q_link = q
        self.u_link = q / (self._alpha_link * self.link_bap * self.link_l)
        self._cell_velocity()
        # continuity residual: storage + net outflow per node
        res = _sum_by(a, q, nn) - _sum_by(b[inner], q[inner], nn)
        res[:k] += storage
        self._residual = res

    def _inlet_flux(self) -> np.ndarray:
        """Inflow of every velocity-inlet link ``α b l u_in`` [m³/s] (zero elsewhere)."""
        vel = self.link_kind == _VELOCITY
        out = np.zeros(self.n_links)
        out[vel] = self.alpha[self.link_a[vel]] * self.link_bap[vel] * self.link_l[vel] * self.link_value[vel]
        return out

    def _face_flux(self) -> np.ndarray:
        """Outflow through every half-face [m³/s] (walls 0)."""
        qf = np.zeros(len(self.mesh.face_cell))
        qf[self.link_face_a] = self.q_link
        inner = self.link_kind == _INTERIOR
        qf[self.link_face_b[inner]] = -self.q_link[inner]
        return qf

    def _cell_velocity(self) -> None:
        """Mean velocity per cell from the face fluxes (Perot 2000: ū = Σ (x_f - c) Q_f / (A α b)), in-plane."""
        m = self.mesh
        self.velocity = K.cell_velocity(self._face_flux(), self._face_r, self._cf_start, self._cf_face,
                                        1.0 / (m.area * self.alpha * m.aperture), m.normal)

    def courant_rate(self) -> float:
        """The step's stability rate of the current flow [1/s]: the advective Courant number per second of step
        (:meth:`step` refuses a step past 1 / rate), or with ``edges = "no_slip"`` the explicit viscous rate where
        it is larger."""
        rate = self._advection()[1]
        return max(rate, self._visc_rate) if self.edges == "no_slip" else rate

    def _advection(self) -> tuple[np.ndarray, float]:
        """(6/5) ū·∇ū along every link [m/s²] (first-order upwind, advective form) and the Courant number per dt."""
        m = self.mesh
        inner = self._inner
        fal = np.ones(len(m.face_cell))  # alpha b l of each face's link (walls: 1, never inflow)
        fal[self.link_face_a] = self._alpha_link * self.link_bap * self.link_l
        fal[self.link_face_b[inner]] = fal[self.link_face_a[inner]]
        acc, courant_per_dt = K.advective_acceleration(
            self._face_flux(), self.velocity, self._face_other, m.face_normal, fal, self._cf_start, self._cf_face,
            m.normal, m.area * self.alpha * m.aperture, PROFILE_FACTOR)
        return K.link_component(acc, self.link_a, self._lb_cell, self.link_wa, self.link_n), float(courant_per_dt)

    def _update_fluxes(self) -> None:
        self.q_link = self._alpha_link * self.link_bap * self.link_l * self.u_link
        self._cell_velocity()

    # ------------------------------------------------------------------ solves
    def solve_steady(self) -> None:
        """Steady Reynolds (local cubic law) flow, no inertia: ``∇·(α T ∇p) = ∇·(source)``; sets the state.

        With a particle force the link velocity is ``u = (-∂p/∂n + f_p/α) / κ``.
        """
        alpha_l = self._alpha_link
        phi = self._friction_factor()
        if phi is None:
            c = alpha_l * self.link_g
            s = self.link_bap * self.link_l * self._link_force() / self.link_kappa
            key = ("steady", self.alpha.tobytes())
        else:  # friction kappa phi: the conductance G / phi
            c = alpha_l * self.link_g / phi
            s = self.link_bap * self.link_l * self._link_force() / (self.link_kappa * phi)
            key = ("steady", self.alpha.tobytes() + phi.tobytes())
        self._solve(c, s, np.zeros(self.mesh.n_cells), key)
        self._alpha_prev = self.alpha.copy()

    def step(self, dt: float) -> StepInfo:
        """Advance the transient gap-averaged flow by ``dt`` [s].

        Order of one step::

            ū^n per cell   <- link fluxes (Perot reconstruction)
            A_k            <- (6/5) ū·∇ū at the links (upwind, explicit)
            u*_k           =  u^n_k - dt A_k + dt f_k / (ρ α_k)    [+ dt (μ/ρ) ∇²ū^n at k: edges "no_slip"]
            p^{n+1}        <- continuity at cells and junction nodes with
                              u^{n+1}_k = (u*_k - dt/ρ (p_b - p_a)/d_k) / (1 + dt κ_k φ_k / ρ)
                              (with an implicit drag, φ_k + K_imp,k / (α_k κ_k) in place of φ_k)
                              (φ_k = 1 for the parabolic closure; Brinkman: λ <- β, α first,
                              φ = brinkman_friction_factor(λ) at the links)
                              and the storage A b (α^{n+1} - α^n) / dt
            u^{n+1}, Q^{n+1}, ū^{n+1} per cell

        Raises ValueError if the advective Courant number exceeds 1.
        """
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} must be a finite number > 0 [s]")
        adv, courant_rate = self._advection()
        courant = courant_rate * dt
        if courant > 1.0:
            raise ValueError(f"dt = {dt!r} s gives an advective Courant number {courant:.3g} > 1; "
                             f"use dt <= {1.0 / courant_rate:.3g} s")
        if self.edges == "no_slip" and dt * self._visc_rate > 1.0:
            raise ValueError(f"dt = {dt!r} s exceeds the explicit in-plane viscous limit (edges = 'no_slip'): "
                             f"use dt <= {1.0 / self._visc_rate:.3g} s")
        alpha_l = self._alpha_link
        phi = self._friction_factor()
        kappa = self.link_kappa if phi is None else self.link_kappa * phi
        r = 1.0 / (1.0 + dt * kappa / self.rho)
        u_star = self.u_link - dt * adv + dt * self._link_force() / (self.rho * alpha_l)
        if self.edges == "no_slip":
            u_star = u_star + dt * self._viscous()
        bl = alpha_l * self.link_bap * self.link_l
        c = bl * r * dt / (self.rho * self.link_d)
        s = bl * r * u_star
        m = self.mesh
        storage = m.area * m.aperture * (self.alpha - self._alpha_prev) / dt
        key = self.alpha.tobytes() if phi is None else self.alpha.tobytes() + phi.tobytes()
        self._solve(c, s, storage, (("step", float(dt)), key))
        self._alpha_prev = self.alpha.copy()
        self.time += dt
        return StepInfo(float(dt), float(courant), float(np.max(np.abs(self._residual))))

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> dict:
        """Everything a resumed run needs to repeat this one bit for bit (arrays and numbers; the cached
        factorisation is not part of it: call :meth:`drop_factorisation` at the same moment in the
        uninterrupted run)."""
        arrays = {k: getattr(self, k).copy() for k in _STATE_ARRAYS if hasattr(self, k)}
        return {"arrays": arrays, "time": self.time, "direct_residual": self._direct_residual,
                "has_force": self._has_force}

    def restore(self, state: dict) -> None:
        """Load a :meth:`state` (same mesh and boundary conditions)."""
        for k, v in state["arrays"].items():
            setattr(self, k, v.copy())
        self.time = float(state["time"])
        self._direct_residual = float(state["direct_residual"])
        self._has_force = bool(state["has_force"])
        self.drop_factorisation()
        self._matrix_key = None

    def drop_factorisation(self) -> None:
        """Forget the cached LU factorisation: the next solve factorises afresh."""
        self._factor_key = None
        self._factor = None

    # ------------------------------------------------------------------ outputs
    def flow_rates(self) -> dict:
        """Net outflow [m³/s] through every line group with a boundary condition (an inlet's is negative)."""
        return {name: float(self.q_link[links].sum()) for name, (_, links) in self.bc_groups.items()}

    def junction_imbalance(self) -> np.ndarray:
        """Net outflow of every junction node [m³/s] (zero to round-off: the node has no storage)."""
        return self._residual[self.mesh.n_cells:].copy()

    def continuity_residual(self) -> np.ndarray:
        """Storage plus net outflow of every cell and junction node after the last solve [m³/s]."""
        return self._residual.copy()

    def boundary_pressure(self, name: str) -> np.ndarray:
        """Pressure on the edges of boundary group ``name`` [Pa] (prescribed, or from the flux of a velocity inlet)."""
        if name not in self.bc_groups:
            raise ValueError(f"{name!r} has no boundary condition; groups with one: {tuple(self.bc_groups)}")
        kd, links = self.bc_groups[name]
        if self._c is None:
            raise RuntimeError("no solve yet: call solve_steady() or step() first")
        if kd == _PRESSURE:
            return self.link_value[links].copy()
        return self._flux_edge_pressure(links)

    def _flux_edge_pressure(self, links) -> np.ndarray:
        """The edge pressure of half-links ``links`` that their flux implies, ``p_a - (Q - s) / c`` (velocity
        inlets: the link law ``Q = c (p_a - p_e) + s`` solved for ``p_e``)."""
        p_a = self.pressure[self.link_a[links]]
        return p_a - (self.q_link[links] - self._s[links]) / self._c[links]

    def pressure_gradient(self) -> np.ndarray:
        """The cells' pressure gradient in their plane, (k, 3) [Pa/m], by Green–Gauss on each cell's edges:
        ``∇p_c = (1/A_c) Σ_e (p_e − p_c) l_e n_e`` (``n_e`` the edge's outward normal in the cell's plane, ``l_e``
        its length; the ``− p_c`` term sums to zero round a closed cell and makes wall edges, where ``p_e`` is
        not defined, contribute nothing: zero normal gradient, the walls carrying no flow). ``p_e``: interior
        edges the distance-weighted mean of the two cells (as the links interpolate), junction edges the
        junction node's pressure, outlets the prescribed one, velocity inlets the edge pressure their flux
        implies (:meth:`_flux_edge_pressure`, as :meth:`boundary_pressure` reports it). Then projected onto the cell's plane. Exact for a linear field
        on cells whose edges all carry links. Zero before the first solve."""
        m = self.mesh
        k = m.n_cells
        if self._c is None:
            return np.zeros((k, 3))
        p, a, kind = self.pressure, self.link_a, self.link_kind
        inner = self._inner
        p_e = np.empty(self.n_links)
        p_e[inner] = self._link_interp(p)[inner]
        jun = kind == _JUNCTION
        p_e[jun] = self.junction_pressure[self.link_b[jun] - k]
        pres = kind == _PRESSURE
        p_e[pres] = self.link_value[pres]
        vel = kind == _VELOCITY
        p_e[vel] = self._flux_edge_pressure(vel)
        g = np.zeros((k, 3))
        np.add.at(g, a, ((p_e - p[a]) * self.link_l)[:, None] * m.face_normal[self.link_face_a])
        b, fb = self.link_b[inner], self.link_face_b[inner]
        np.add.at(g, b, ((p_e[inner] - p[b]) * self.link_l[inner])[:, None] * m.face_normal[fb])
        g /= m.area[:, None]
        return g - np.einsum("ij,ij->i", g, m.normal)[:, None] * m.normal

    def wall_shear(self) -> np.ndarray:
        """Wall shear stress per cell, (k, 3) [Pa]: of the parabolic profile ``6 μ ū / b``; Brinkman closure
        ``6 μ φ(λ) ū / b = (b/2) (friction) ū`` with the λ of the last solve."""
        tau = wall_shear_stress(self.velocity, self.mesh.aperture, self.mu)
        return tau if self.closure != "brinkman" else tau * brinkman_friction_factor(self.lam)[:, None]

    def friction(self) -> np.ndarray:
        """Wall friction coefficient per cell, (k,) [Pa s/m²]: ``12 μ / b²``; Brinkman closure
        ``(12 μ / b²) φ(λ)`` with the λ of the last solve."""
        k = friction_coefficient(self.mesh.aperture, self.mu)
        return k if self.closure != "brinkman" else k * brinkman_friction_factor(self.lam)

    def velocity_at(self, cells, y_hat) -> np.ndarray:
        """Local fluid velocity across the gap, ``1.5 ū (1 - (2ŷ/b)²)`` (Brinkman closure:
        :func:`~transport.gap.laws.brinkman_velocity` at the cell's λ), (n, 3) [m/s].

        Parameters
        ----------
        cells : (n,) int
            Cell of each point.
        y_hat : (n,) float [m]
            Signed distance of each point from the mid-surface (positive along the cell normal).
        """
        cells = np.asarray(cells, dtype=np.int64)
        if cells.size and (cells.min() < 0 or cells.max() >= self.mesh.n_cells):
            raise ValueError(f"cells must lie in [0, {self.mesh.n_cells - 1}]")
        return self.profile(self.velocity[cells], y_hat, cells)

    def profile(self, u_mean, y_hat, cells) -> np.ndarray:
        """The closure's velocity across the gap of a gap-mean ``u_mean`` (n, 3) [m/s] at ``y_hat`` (n,) [m] in
        ``cells`` (n,) (their aperture and, for the Brinkman closure, their λ), (n, 3) [m/s]."""
        b = self.mesh.aperture[cells]
        if self.closure != "brinkman":
            return parabolic_velocity(u_mean, y_hat, b)
        return brinkman_velocity(u_mean, y_hat, b, self.lam[cells])

    def profile_vorticity(self, u_mean, y_hat, cells) -> np.ndarray:
        """The vorticity of :meth:`profile`, (n, 3) [1/s] (arguments as there)."""
        m = self.mesh
        if self.closure != "brinkman":
            return parabolic_vorticity(u_mean, y_hat, m.aperture[cells], m.normal[cells])
        return brinkman_vorticity(u_mean, y_hat, m.aperture[cells], self.lam[cells], m.normal[cells])

    def vorticity_at(self, cells, y_hat) -> np.ndarray:
        """Vorticity of the profile across the gap, ``-12 (ŷ/b²) (n × ū)`` (Brinkman closure: of its profile),
        (n, 3) [1/s] (arguments as :meth:`velocity_at`; :func:`transport.gap.laws.parabolic_vorticity`)."""
        cells = np.asarray(cells, dtype=np.int64)
        if cells.size and (cells.min() < 0 or cells.max() >= self.mesh.n_cells):
            raise ValueError(f"cells must lie in [0, {self.mesh.n_cells - 1}]")
        return self.profile_vorticity(self.velocity[cells], y_hat, cells)

    def fields(self) -> dict:
        """Cell fields for output: pressure [Pa], velocity [m/s], wall_shear [Pa], aperture [m], void_fraction
        (and, with the Brinkman closure, ``brinkman_lambda`` [-])."""
        out = {"pressure": self.pressure, "velocity": self.velocity, "wall_shear": self.wall_shear(),
               "aperture": self.mesh.aperture, "mid_offset": self.mesh.mid_offset, "void_fraction": self.alpha}
        if self.closure == "brinkman":
            out["brinkman_lambda"] = self.lam
        return out

    def write_vtu(self, path) -> None:
        """The cell fields on the mid-surfaces as VTK ``.vtu`` (meshio), atomically."""
        from .vtu import write_gap_vtu

        write_gap_vtu(path, self.mesh, self.fields())
