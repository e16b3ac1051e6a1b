"""Incompressible, volume-averaged laminar flow: cell-centred collocated FV, SIMPLEC and PISO.

Equations (model A of Zhou et al. 2010, *J. Fluid Mech.* 661, 482, "set I";
CFDEM's "model A"; reference study 003 eqs. 2–3, 004 eq. 3), fluid volume fraction
``alpha`` (default 1 everywhere)::

    d(alpha)/dt + div(alpha U) = 0
    rho [ d(alpha U)/dt + div(alpha U U) ] = -alpha grad p + div(alpha mu grad U) + S_exp - K_imp U

``p`` is the *dynamic* pressure: the hydrostatic head is not in it and the
fluid equation has no gravity term, so buoyancy enters once, explicitly, in the
particle force of the coupling (``-rho_f V_p g``), beside ``-V_p grad p``.
``S_exp`` [N/m³] and ``K_imp`` [kg/(m³ s)] are the per-cell momentum source
hook of the coupling (004 eqs. 4–5: ``K_imp = sum beta``, ``S_exp = sum beta v_p``).
The transposed stress ``div(alpha mu (grad U)^T)`` is left out (it vanishes for
uniform ``alpha``).

Discretisation (Ferziger & Peric 2002, ch. 8; Moukalled, Mangani & Darwish 2016,
ch. 15): implicit Euler in time; convection upwind with deferred correction to
linear upwind (second order); diffusion with over-relaxed non-orthogonal
correction (explicit); cell gradients by least squares; Rhie–Chow face fluxes
``m_f = rho alpha_f [HbyA_f . S_f - (alpha V/a_P)_f grad(p)_f . S_f]`` with the
time-step (ddt) and under-relaxation corrections that keep the converged
steady solution independent of ``dt`` and of the relaxation factor. The
pressure equation is SPD; it is solved by conjugate gradients preconditioned
with a classical (Ruge–Stüben) AMG hierarchy (pyamg) built once and rebuilt on a
fixed step schedule (``amg_rebuild_every``), so a resumed run repeats it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from .boundary import PRESSURE, SYMMETRY, VELOCITY, WALL, BoundaryConditions
from .mesh import FVMesh
from .amg import ScheduledAMG
from .operators import FacePattern, LeastSquaresGradient, interpolate
from ._kernels import face_flux, linear_upwind_correction, net_outflow

__all__ = ["FluidSolver", "StepInfo", "SteadyResult"]


@dataclass(frozen=True)
class StepInfo:
    """One PISO step: ``dt`` [s], max Courant number, max viscous number ``mu dt / (rho h^2)``
    (``h`` the cube root of the cell volume), relative continuity residual, CG iterations per solve."""

    time: float
    dt: float
    courant: float
    continuity: float
    pressure_iterations: tuple
    viscous: float = 0.0


@dataclass(frozen=True)
class SteadyResult:
    """A SIMPLEC solve: iterations, final momentum residual and relative continuity residual, converged flag."""

    iterations: int
    momentum_residual: float
    continuity: float
    converged: bool


def _positive(name, value) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} = {value!r} must be a finite number > 0")
    return v


class FluidSolver:
    """Laminar incompressible flow with a void fraction on an :class:`FVMesh`.

    Parameters
    ----------
    mesh : FVMesh
    rho : float
        Fluid density [kg/m³].
    mu : float
        Dynamic viscosity [Pa s].
    inlet_velocity, inlet_flow_rate, inlet_pressure, outlet_pressure, wall_velocity
        Boundary conditions, see :meth:`BoundaryConditions.build`.
    convection : {"linear_upwind", "upwind"}
    n_correctors : int
        PISO pressure correctors per step (default 2).
    n_nonorth : int or None
        Non-orthogonal correctors per pressure solve (default: 0 if the mesh's largest
        non-orthogonality is below 5 degrees, else 1).
    pressure_tol : float
        Relative residual of the final CG pressure solve of a step (default 1e-10): the
        continuity residual of the step's fluxes.
    pressure_tol_first : float
        Relative residual of the earlier PISO correctors' solves (default 1e-4).
    continuity_tol : float
        The final pressure solve also stops once its residual guarantees a relative continuity
        residual (L1 over cells / inflow through velocity inlets) below this (default 1e-10).
    momentum_tol : float
        Relative residual of the iterative momentum solves (BiCGSTAB, Jacobi-preconditioned)
        (default 1e-6).
    amg_rebuild_every : int
        Rebuild the AMG hierarchy every this many steps (it is a preconditioner, so
        an old one only costs iterations, never accuracy).
    max_courant : float
        :meth:`step` raises if the Courant number of the step exceeds it.

    Attributes
    ----------
    U : (n_cells, 3) float64 [m/s]
    p : (n_cells,) float64 [Pa]
    alpha : (n_cells,) float64 [-]
        Set it with :meth:`set_void_fraction` (face values are cached per array).
    mass_flux : (n_faces,) float64 [kg/s]
        ``rho alpha_f U_f . S_f`` out of the owner.
    time : float [s]
    """

    def __init__(self, mesh: FVMesh, rho: float, mu: float, *, inlet_velocity=None, inlet_flow_rate=None,
                 inlet_pressure=None, outlet_pressure=None, wall_velocity=None, convection: str = "linear_upwind",
                 n_correctors: int = 2, n_nonorth: int | None = None, pressure_tol: float = 1e-10,
                 pressure_tol_first: float = 1e-4, continuity_tol: float = 1e-10, momentum_tol: float = 1e-6,
                 amg_rebuild_every: int = 50, max_courant: float = 5.0):
        if not isinstance(mesh, FVMesh):
            raise TypeError(f"mesh must be an FVMesh, got {type(mesh).__name__}")
        if convection not in ("linear_upwind", "upwind"):
            raise ValueError(f"convection = {convection!r} must be 'linear_upwind' or 'upwind'")
        for name, v in (("n_correctors", n_correctors), ("amg_rebuild_every", amg_rebuild_every)):
            if int(v) != v or v < 1:
                raise ValueError(f"{name} = {v!r} must be an integer >= 1")
        self.mesh = mesh
        self.rho = _positive("rho", rho)
        self.mu = _positive("mu", mu)
        self.bc = BoundaryConditions.build(mesh, inlet_velocity=inlet_velocity, inlet_flow_rate=inlet_flow_rate,
                                           inlet_pressure=inlet_pressure, outlet_pressure=outlet_pressure,
                                           wall_velocity=wall_velocity)
        self.convection = convection
        self.n_correctors = int(n_correctors)
        ni = mesh.n_internal_faces
        if n_nonorth is None:
            n_nonorth = 0 if (ni == 0 or mesh.nonorthogonality[:ni].max() < 5.0) else 1
        if int(n_nonorth) != n_nonorth or n_nonorth < 0:
            raise ValueError(f"n_nonorth = {n_nonorth!r} must be an integer >= 0")
        self.n_nonorth = int(n_nonorth)
        self.pressure_tol = _positive("pressure_tol", pressure_tol)
        self.pressure_tol_first = _positive("pressure_tol_first", pressure_tol_first)
        self.continuity_tol = _positive("continuity_tol", continuity_tol)
        self.momentum_tol = _positive("momentum_tol", momentum_tol)
        self.amg_rebuild_every = int(amg_rebuild_every)
        self.max_courant = _positive("max_courant", max_courant)
        n = mesh.n_cells
        self.U = np.zeros((n, 3))
        self.p = np.zeros(n)
        self.alpha = np.ones(n)
        self.alpha_old = np.ones(n)
        self.mass_flux = np.zeros(mesh.n_faces)
        self.source_explicit = np.zeros((n, 3))
        self.source_implicit = np.zeros(n)
        self.time = 0.0
        self.n_steps = 0
        self.amg = ScheduledAMG(self.amg_rebuild_every)
        # the steady iterations' pressure matrix lacks the transient part of a_P (rho V / dt), so its hierarchy
        # preconditions the time steps' matrix badly (30-60 CG iterations against 6-9 on a coupled layered
        # mesh): each kind keeps its own, and only the time steps' travels in checkpoints
        self.amg_steady = ScheduledAMG(self.amg_rebuild_every)
        self.last_continuity = 0.0
        self._geometry()
        # boundary inflow through velocity inlets
        b = self.bc.kind == VELOCITY
        self.mass_flux[ni:][b] = self.rho * np.einsum("ij,ij->i", self.bc.velocity[b], mesh.face_area[ni:][b])

    # ------------------------------------------------------------------ setup
    def _geometry(self):
        m = self.mesh
        ni = m.n_internal_faces
        self.own_i = m.owner[:ni]
        self.nei = m.neighbour
        self.own_b = m.owner[ni:]
        S = m.face_area[:ni]
        d = m.delta[:ni]
        dS = np.einsum("ij,ij->i", d, S)
        ss = np.einsum("ij,ij->i", S, S)
        self.coef_int = ss / dS                          # |Delta|/|d| = |S|²/(d.S) [m]
        self.k_int = S - d * (ss / dS)[:, None]          # non-orthogonal part of S [m²]
        self._nonorth = bool(np.any(np.abs(self.k_int) > 1e-12 * m.face_mag[:ni, None]))
        self.coef_b = m.face_mag[ni:] / m.wall_distance  # |S|/d_n [m]
        self.normal_b = m.face_area[ni:] / m.face_mag[ni:, None]
        self.pattern = FacePattern(m)
        # x_f - x_C for C = owner / neighbour (linear-upwind face values)
        self._r_own = np.ascontiguousarray(m.face_centre[:ni] - m.cell_centre[self.own_i])
        self._r_nei = np.ascontiguousarray(m.face_centre[:ni] - m.cell_centre[self.nei])
        self._w = np.ascontiguousarray(m.weight)
        self._S_int = np.ascontiguousarray(S)
        kind = self.bc.kind
        self.is_p = kind == PRESSURE
        self.is_vel = kind == VELOCITY
        self.is_wall = kind == WALL
        self.is_sym = kind == SYMMETRY
        self.fixed_U = self.is_vel | self.is_wall
        # one least-squares stencil with every boundary face (a zero-gradient face takes the cell
        # value); leaving zero-gradient faces out made SIMPLEC diverge on the tetrahedral slot
        self.grad_u = self.grad_p = LeastSquaresGradient(m)

    def _sum_int(self, face_values: np.ndarray) -> np.ndarray:
        """Net outflow per cell of an internal-face quantity ``(ni,)`` or ``(ni, k)`` (owner +, neighbour -)."""
        v = np.ascontiguousarray(face_values, dtype=np.float64)
        out = np.empty((self.mesh.n_cells, 1 if v.ndim == 1 else v.shape[1]))
        net_outflow(self.own_i, self.nei, v.reshape(len(v), -1), out)
        return out[:, 0] if v.ndim == 1 else out

    def _face_flux(self, U: np.ndarray) -> np.ndarray:
        """(ni,): ``U_f . S_f`` of the linearly interpolated cell vector field ``U`` (n, 3)."""
        out = np.empty(self.mesh.n_internal_faces)
        face_flux(self.own_i, self.nei, self._w, np.ascontiguousarray(U, dtype=np.float64), self._S_int, out)
        return out

    def _sum_b(self, face_values: np.ndarray) -> np.ndarray:
        n = self.mesh.n_cells
        if face_values.ndim == 1:
            return np.bincount(self.own_b, face_values, minlength=n)
        return np.stack([np.bincount(self.own_b, face_values[:, k], minlength=n)
                         for k in range(face_values.shape[1])], axis=1)

    # ------------------------------------------------------------------ public state hooks
    def set_void_fraction(self, alpha) -> None:
        """Set the fluid volume fraction of the coming step, (n_cells,) in (0, 1]; the previous one becomes old."""
        a = np.asarray(alpha, dtype=np.float64)
        if a.shape != (self.mesh.n_cells,):
            raise ValueError(f"alpha must have shape ({self.mesh.n_cells},), got {a.shape}")
        if not np.all((a > 0) & (a <= 1)):
            raise ValueError(f"alpha must lie in (0, 1]; got min {a.min():.3g}, max {a.max():.3g}")
        self.alpha = a.copy()

    def set_eddy_viscosity(self, mu_t=None, wall_viscosity=None) -> None:
        """Turbulence hook: cell eddy viscosity ``mu_t`` (n_cells,) [Pa s] >= 0, added to ``mu`` on the
        faces, and the effective viscosity of each boundary face ``wall_viscosity`` (n_b,) [Pa s] (a
        wall function's ``mu y+ kappa / ln(E y+)``); ``None`` resets to laminar."""
        n, nb = self.mesh.n_cells, self.mesh.n_faces - self.mesh.n_internal_faces
        self.mu_t = None if mu_t is None else np.asarray(mu_t, dtype=np.float64).copy()
        self.mu_wall = None if wall_viscosity is None else np.asarray(wall_viscosity, dtype=np.float64).copy()
        if self.mu_t is not None and (self.mu_t.shape != (n,) or np.any(self.mu_t < 0)):
            raise ValueError(f"mu_t must be ({n},) and >= 0, got shape {self.mu_t.shape}")
        if self.mu_wall is not None and (self.mu_wall.shape != (nb,) or np.any(self.mu_wall <= 0)):
            raise ValueError(f"wall_viscosity must be ({nb},) and > 0, got shape {self.mu_wall.shape}")

    def _viscosity_faces(self):
        """Effective viscosity on internal faces (ni,) and boundary faces (n_b,) [Pa s]."""
        ni = self.mesh.n_internal_faces
        nb = self.mesh.n_faces - ni
        mu_t = getattr(self, "mu_t", None)
        if mu_t is None:
            mu_int, mu_b = np.full(ni, self.mu), np.full(nb, self.mu)
        else:
            mu_int, mu_b = self.mu + interpolate(self.mesh, mu_t), self.mu + mu_t[self.own_b]
        mu_wall = getattr(self, "mu_wall", None)
        if mu_wall is not None:
            mu_b = np.where(self.is_wall, mu_wall, mu_b)
        return mu_int, mu_b

    def set_momentum_source(self, explicit=None, implicit=None) -> None:
        """Per-cell momentum source ``S_exp - K_imp U``: ``explicit`` (n_cells, 3) [N/m³], ``implicit`` (n_cells,) [kg/(m³ s)] >= 0."""
        n = self.mesh.n_cells
        if explicit is not None:
            e = np.asarray(explicit, dtype=np.float64)
            if e.shape != (n, 3):
                raise ValueError(f"explicit source must have shape ({n}, 3), got {e.shape}")
            self.source_explicit = e.copy()
        if implicit is not None:
            k = np.asarray(implicit, dtype=np.float64)
            if k.shape != (n,):
                raise ValueError(f"implicit source must have shape ({n},), got {k.shape}")
            if np.any(k < 0):
                raise ValueError(f"implicit source coefficient must be >= 0 (got min {k.min():.3g})")
            self.source_implicit = k.copy()

    # ------------------------------------------------------------------ boundary values, gradients
    def boundary_velocity(self, U: np.ndarray | None = None) -> np.ndarray:
        """(n_b, 3) velocity on the boundary faces [m/s]."""
        U = self.U if U is None else U
        Ub = U[self.own_b].copy()
        Ub[self.fixed_U] = self.bc.velocity[self.fixed_U]
        n = self.normal_b[self.is_sym]
        Ub[self.is_sym] -= np.einsum("ij,ij->i", Ub[self.is_sym], n)[:, None] * n
        return Ub

    def boundary_pressure(self, p: np.ndarray | None = None) -> np.ndarray:
        """(n_b,) pressure on the boundary faces [Pa]."""
        p = self.p if p is None else p
        pb = p[self.own_b].copy()
        pb[self.is_p] = self.bc.pressure[self.is_p]
        return pb

    def velocity_gradient(self, U: np.ndarray | None = None) -> np.ndarray:
        """(n_cells, 3, 3) [1/s], ``G[c, i, j] = dU_j / dx_i``."""
        U = self.U if U is None else U
        return self.grad_u(U, self.boundary_velocity(U))

    def pressure_gradient(self, p: np.ndarray | None = None) -> np.ndarray:
        """(n_cells, 3) [Pa/m]."""
        p = self.p if p is None else p
        return self.grad_p(p, self.boundary_pressure(p))

    # ------------------------------------------------------------------ momentum
    def _alpha_faces(self):
        cached = getattr(self, "_alpha_cache", None)
        if cached is not None and cached[0] is self.alpha:
            return cached[1], cached[2]
        a_int = interpolate(self.mesh, self.alpha)
        self._alpha_cache = (self.alpha, a_int, self.alpha[self.own_b])
        return a_int, self.alpha[self.own_b]

    def _assemble_momentum(self, dt: float | None):
        """Matrix (diag, upper, lower) and right-hand side ``b`` (n, 3) without the pressure gradient."""
        m = self.mesh
        ni = m.n_internal_faces
        n = m.n_cells
        V = m.cell_volume
        a_int, a_b = self._alpha_faces()
        flux = self.mass_flux[:ni]
        mu_int, mu_b = self._viscosity_faces()
        gam = mu_int * a_int * self.coef_int
        upper = -gam + np.minimum(flux, 0.0)
        lower = -gam - np.maximum(flux, 0.0)
        diag = np.bincount(self.own_i, gam + np.maximum(flux, 0.0), minlength=n) + np.bincount(
            self.nei, gam + np.maximum(-flux, 0.0), minlength=n)
        b = np.zeros((n, 3))
        U = self.U
        Ub = self.boundary_velocity()
        G = self.grad_u(U, Ub)
        # boundary diffusion: walls and velocity inlets implicitly. A symmetry plane acts on the normal
        # velocity only, -Gamma_b (U_P . n) n: not in b here; the predictor takes it implicitly per
        # component (_predict) and the correctors with the predicted velocity (_symmetry_force)
        gb = np.where(self.fixed_U, mu_b * a_b * self.coef_b, 0.0)
        self._sym_coef = np.where(self.is_sym, mu_b * a_b * self.coef_b, 0.0)
        fb = self.mass_flux[ni:]
        conv_diag = np.where(self.is_p, np.maximum(fb, 0.0), 0.0) + np.where(self.is_vel, np.maximum(fb, 0.0), 0.0)
        diag += self._sum_b(gb + conv_diag)
        inflow = np.where(self.is_vel | self.is_p, -np.minimum(fb, 0.0), 0.0)
        # inflow carries the face value: the inlet velocity, or (pressure faces) the cell value, lagged
        b += self._sum_b(gb[:, None] * Ub + inflow[:, None] * Ub)
        # non-orthogonal diffusion correction (explicit)
        if self._nonorth:
            Gf = interpolate(m, G)
            corr = (mu_int * a_int)[:, None] * np.einsum("fd,fdc->fc", self.k_int, Gf)
            b += self._sum_int(corr)
        # deferred correction: upwind -> linear upwind
        if self.convection == "linear_upwind":
            linear_upwind_correction(self.own_i, self.nei, np.ascontiguousarray(flux), self._r_own, self._r_nei,
                                     np.ascontiguousarray(G), b)
        if dt is not None:
            t = self.rho * V / dt
            diag += t * self.alpha
            b += (t * self.alpha_old)[:, None] * self._U_old
        diag += V * self.source_implicit
        b += V[:, None] * self.source_explicit
        return diag, upper, lower, b

    def _symmetry_force(self, U: np.ndarray) -> np.ndarray:
        """(n, 3) [N]: ``-sum_b Gamma_b (U_P . n) n`` over each cell's symmetry faces."""
        if not np.any(self.is_sym):
            return np.zeros_like(U)
        un = np.einsum("ij,ij->i", U[self.own_b], self.normal_b)
        return -self._sum_b((self._sym_coef * un)[:, None] * self.normal_b)

    def _predict(self, diag, upper, lower, rhs, U_lag):
        """Solve the momentum equation ``A U + symmetry term = rhs`` component by component.

        The symmetry term ``Gamma_b n_c (n . U)`` is implicit in its ``n_c^2`` part (a per-component
        diagonal) and lagged in the cross terms (exact for planes normal to an axis).
        """
        if not np.any(self.is_sym):
            return self._solve_momentum(self.pattern.matrix(diag, upper, lower), rhs, U_lag)
        n = self.normal_b
        g = self._sym_coef
        un = np.einsum("ij,ij->i", U_lag[self.own_b], n)
        out = np.empty_like(rhs)
        solved = {}
        for c in range(3):
            d_c = diag + self._sum_b(g * n[:, c] ** 2)
            cross = g * n[:, c] * (un - n[:, c] * U_lag[self.own_b, c])
            r_c = rhs[:, c] - self._sum_b(cross)
            key = d_c.tobytes()
            if key not in solved:
                solved[key] = self.pattern.matrix(d_c, upper, lower)
            out[:, c] = self._solve_momentum(solved[key], r_c[:, None], U_lag[:, c:c + 1])[:, 0]
        return out

    def _offdiag_times(self, upper, lower, U):
        """``sum_N a_PN U_N`` per cell: the off-diagonal part of the matrix times ``U`` (n, k).

        The matrix is built once per (upper, lower) pair: every corrector of a step shares it.
        """
        cached = getattr(self, "_offdiag_cache", None)
        if cached is None or cached[0] is not upper or cached[1] is not lower:
            cached = (upper, lower, self.pattern.matrix(np.zeros(self.mesh.n_cells), upper, lower))
            self._offdiag_cache = cached
        return cached[2] @ U

    def _solve_momentum(self, A, rhs, U0):
        """The momentum predictor's three components by compiled BiCGSTAB (Jacobi), GMRES where it breaks down.

        (Small meshes used a sparse LU until session 6: on the 7 360-cell layered mesh of a coupled run it took
        25-30 ms a step, BiCGSTAB 0.8 ms.)"""
        from ._linsolve import bicgstab

        Dinv = 1.0 / A.diagonal()
        ptr, idx = A.indptr.astype(np.uint64), A.indices.astype(np.uint32)
        out = np.empty_like(U0)
        for k in range(U0.shape[1]):
            x = np.array(U0[:, k], dtype=np.float64)
            its = bicgstab(ptr, idx, A.data, np.ascontiguousarray(rhs[:, k]), x, Dinv, self.momentum_tol, 500)
            out[:, k] = x
            if its < 0:  # breakdown or no convergence: GMRES instead
                M = spla.LinearOperator(A.shape, matvec=lambda x: Dinv * x)
                out[:, k], info = spla.gmres(A, rhs[:, k], x0=U0[:, k], rtol=self.momentum_tol, M=M, maxiter=50)
                if info != 0:
                    raise FloatingPointError(f"momentum solve failed (GMRES info {info}) for component {k}")
        return out

    # ------------------------------------------------------------------ pressure
    def _correct(self, diag, upper, lower, b, *, dt=None, relax=1.0, U_prev=None, flux_prev=None, simplec=False,
                 p_relax=1.0, rtol=None):
        """One pressure correction: Rhie–Chow fluxes, pressure equation, conservative fluxes, velocity update."""
        m = self.mesh
        ni = m.n_internal_faces
        V = m.cell_volume
        rho = self.rho
        a_int, a_b = self._alpha_faces()
        HbyA = (b - self._offdiag_times(upper, lower, self.U)) / diag[:, None]
        D = self.alpha * V / diag
        if simplec:
            gp = self.pressure_gradient()
            h1 = np.bincount(self.own_i, upper, minlength=m.n_cells) + np.bincount(self.nei, lower, minlength=m.n_cells)
            Dt = self.alpha * V / (diag + h1)
            HbyA = HbyA + (Dt - D)[:, None] * gp
            D = Dt
        phi_star = self._face_flux(HbyA)
        if dt is not None:  # ddt correction: old face fluxes in place of interpolated old velocities
            key = (self.n_steps, dt)
            if getattr(self, "_ddt_key", None) != key:  # the same for every corrector of a step
                c = interpolate(m, rho * self.alpha_old * V / (dt * diag))
                a_old = interpolate(m, self.alpha_old)
                phi_old = self._flux_old[:ni] / (rho * a_old)
                self._ddt_corr = c * (phi_old - self._face_flux(self._U_old))
                self._ddt_key = key
            phi_star += self._ddt_corr
        if relax < 1.0 and U_prev is not None:  # relaxation correction (Majumdar 1988)
            phi_prev = flux_prev[:ni] / (rho * a_int)
            phi_star += (1.0 - relax) * (phi_prev - self._face_flux(U_prev))
        mstar_int = rho * a_int * phi_star
        Sb = m.face_area[ni:]
        mstar_b = np.zeros(m.n_faces - ni)
        mstar_b[self.is_vel] = rho * a_b[self.is_vel] * np.einsum("ij,ij->i", self.bc.velocity[self.is_vel],
                                                                   Sb[self.is_vel])
        mstar_b[self.is_p] = rho * a_b[self.is_p] * np.einsum("ij,ij->i", HbyA[self.own_b[self.is_p]], Sb[self.is_p])
        gam_int = rho * a_int * interpolate(m, D)
        cp = gam_int * self.coef_int
        gam_b = np.where(self.is_p, rho * a_b * D[self.own_b] * self.coef_b, 0.0)
        diag_p = np.bincount(self.own_i, cp, minlength=m.n_cells) + np.bincount(self.nei, cp, minlength=m.n_cells)
        diag_p += self._sum_b(gam_b)
        A = self.pattern.matrix(diag_p, -cp, -cp)
        div = self._sum_int(mstar_int) + self._sum_b(mstar_b)
        if dt is not None:
            div += rho * V * (self.alpha - self.alpha_old) / dt
        rhs0 = -div + self._sum_b(gam_b * self.bc.pressure)
        amg = self.amg if dt is not None else self.amg_steady
        amg.for_step(A, self.n_steps)
        p = self.p.copy()
        iters = []
        nonorth = self._nonorth
        corr = np.zeros(ni)
        for _ in range(self.n_nonorth + 1 if nonorth else 1):
            if nonorth:
                corr = gam_int * np.einsum("fd,fd->f", interpolate(m, self.pressure_gradient(p)), self.k_int)
            rhs = rhs0 + self._sum_int(corr)
            tol = self.pressure_tol if rtol is None else rtol
            # the final solve may also stop once the continuity bound holds: sum |r| <= sqrt(n) |r|_2,
            # so |r|_2 <= continuity_tol * inflow / sqrt(n) guarantees the relative L1 continuity residual
            inflow = float(-np.minimum(mstar_b, 0.0).sum())
            atol = self.continuity_tol * inflow / np.sqrt(m.n_cells) if rtol is None else 0.0
            try:
                p_new, its = amg.solve(A, rhs, p, rtol=tol, atol=atol, maxiter=100)
            except FloatingPointError:  # the reused hierarchy no longer fits this matrix: rebuild, solve again
                amg.for_step(A, self.n_steps, force=True)
                p_new, its = amg.solve(A, rhs, p, rtol=tol, atol=atol, maxiter=1000)
                its += 100
            p = p_new
            iters.append(its)
        flux = self.mass_flux.copy()
        flux[:ni] = mstar_int - (cp * (p[self.nei] - p[self.own_i]) + corr)
        flux[ni:] = mstar_b - gam_b * (self.bc.pressure - p[self.own_b])
        self.mass_flux = flux
        self.p = self.p + p_relax * (p - self.p) if p_relax < 1.0 else p
        self.U = HbyA - D[:, None] * self.pressure_gradient()
        return iters, div

    def state(self) -> dict:
        """Everything a resumed run needs to repeat this one bit for bit (plain arrays and numbers).

        Includes the pressure matrix the current AMG hierarchy was built from, so that
        :meth:`restore` rebuilds the very same preconditioner and the rebuild schedule
        (``amg_built_at``) carries on unchanged.
        """
        out = {name: np.array(getattr(self, name)) for name in
               ("U", "p", "alpha", "alpha_old", "mass_flux", "source_explicit", "source_implicit")}
        out.update(time=float(self.time), n_steps=int(self.n_steps))
        out.update(self.amg.state())
        return out

    def restore(self, state: dict) -> None:
        """Load a :meth:`state` dict (e.g. read back from an ``.npz`` checkpoint) into this solver (same mesh)."""
        n = self.mesh.n_cells
        for name, shape in (("U", (n, 3)), ("p", (n,)), ("alpha", (n,)), ("alpha_old", (n,)),
                            ("mass_flux", (self.mesh.n_faces,)), ("source_explicit", (n, 3)),
                            ("source_implicit", (n,))):
            a = np.array(state[name], dtype=np.float64)
            if a.shape != shape:
                raise ValueError(f"state[{name!r}] has shape {a.shape}, this mesh needs {shape}")
            setattr(self, name, a)
        self.time = float(state["time"])
        self.n_steps = int(state["n_steps"])
        self.amg.restore(state, n)
        self._ddt_key = None

    def continuity_residual(self, dt: float | None = None) -> float:
        """``sum_cells |sum_f m_f + rho V d(alpha)/dt| / (sum of boundary inflow)`` of the current fluxes [-]."""
        ni = self.mesh.n_internal_faces
        res = self._sum_int(self.mass_flux[:ni]) + self._sum_b(self.mass_flux[ni:])
        if dt is not None:
            res += self.rho * self.mesh.cell_volume * (self.alpha - self.alpha_old) / dt
        inflow = -self.mass_flux[ni:][self.mass_flux[ni:] < 0].sum()
        scale = inflow if inflow > 0 else max(np.abs(self.mass_flux).max(), 1e-300)
        return float(np.abs(res).sum() / scale)

    # ------------------------------------------------------------------ drivers
    def momentum_residual(self) -> float:
        """``|b - alpha V grad p - A U|_1 / |diag(A) U|_1`` of the steady momentum equation at the current state."""
        diag, upper, lower, b = self._assemble_momentum(None)
        bp = b - (self.alpha * self.mesh.cell_volume)[:, None] * self.pressure_gradient() + self._symmetry_force(self.U)
        r = bp - diag[:, None] * self.U - self._offdiag_times(upper, lower, self.U)
        return float(np.abs(r).sum() / max(np.abs(diag[:, None] * self.U).sum(), 1e-300))

    def solve_steady(self, *, method: str = "auto", max_iterations: int = 2000, tol: float = 1e-10,
                     relax_u: float = 0.9) -> SteadyResult:
        """Steady state with ``alpha`` and the sources held fixed.

        ``method="coupled"`` solves momentum and continuity together by sparse LU,
        with Picard iterations for the convecting fluxes and explicit corrections
        (:mod:`.coupled`; converged when the velocity changes by less than ``tol``
        relative); ``"simplec"`` iterates SIMPLEC (converged when the normalised
        momentum residual, see :meth:`momentum_residual`, drops below ``tol``);
        ``"auto"`` is coupled on orthogonal meshes (largest non-orthogonality
        below 5 degrees) up to 20 000 cells, SIMPLEC otherwise (the coupled path lags the
        non-orthogonal diffusion correction, which converges slowly on tetrahedra).
        """
        if method not in ("auto", "coupled", "simplec"):
            raise ValueError(f"method = {method!r} must be 'auto', 'coupled' or 'simplec'")
        if not 0 < relax_u <= 1:
            raise ValueError(f"relax_u = {relax_u!r} must lie in (0, 1]")
        self.alpha_old = self.alpha.copy()
        ni = self.mesh.n_internal_faces
        orthogonal = ni == 0 or float(self.mesh.nonorthogonality[:ni].max()) < 5.0
        if method == "coupled" or (method == "auto" and orthogonal and self.mesh.n_cells <= 20000):
            from .coupled import solve_coupled

            it, change = solve_coupled(self, max_iterations=min(max_iterations, 50), tol=tol)
            return SteadyResult(it, self.momentum_residual(), self.continuity_residual(), change < tol)
        res = np.inf
        for it in range(1, max_iterations + 1):
            diag, upper, lower, b = self._assemble_momentum(None)
            V = self.mesh.cell_volume
            gp = self.pressure_gradient()
            bp = b - (self.alpha * V)[:, None] * gp + self._symmetry_force(self.U)
            r = bp - diag[:, None] * self.U - self._offdiag_times(upper, lower, self.U)
            res = float(np.abs(r).sum() / max(np.abs(diag[:, None] * self.U).sum(), 1e-300))
            if it > 2 and res < tol:
                return SteadyResult(it - 1, res, self.continuity_residual(), True)
            U_prev, flux_prev = self.U.copy(), self.mass_flux.copy()
            diag_r = diag / relax_u
            b_r = b + ((1.0 - relax_u) * diag_r)[:, None] * self.U
            self.U = self._predict(diag_r, upper, lower, b_r - (self.alpha * V)[:, None] * gp, self.U)
            b_r = b_r + self._symmetry_force(self.U)
            self._correct(diag_r, upper, lower, b_r, relax=relax_u, U_prev=U_prev, flux_prev=flux_prev,
                          simplec=True)
            if not np.all(np.isfinite(self.U)):
                raise FloatingPointError(f"SIMPLEC diverged at iteration {it} (non-finite velocity)")
        return SteadyResult(max_iterations, res, self.continuity_residual(), False)

    def courant(self, dt: float) -> float:
        """Largest cell Courant number ``dt sum_f |m_f| / (2 rho alpha V)`` for the current fluxes [-]."""
        ni = self.mesh.n_internal_faces
        a = np.abs(self.mass_flux)
        tot = np.bincount(self.own_i, a[:ni], minlength=self.mesh.n_cells) + np.bincount(
            self.nei, a[:ni], minlength=self.mesh.n_cells) + self._sum_b(a[ni:])
        return float((dt * tot / (2 * self.rho * self.alpha * self.mesh.cell_volume)).max())

    def step(self, dt: float, *, momentum_predictor: bool = True) -> StepInfo:
        """Advance one time step with PISO.

        Order::

            U_old, alpha_old, flux_old <- current
            assemble momentum with the current face fluxes (implicit Euler, sources)
            momentum predictor: solve A U = b - alpha V grad p_old
            repeat n_correctors times:
                HbyA <- (b - offdiag(A) U) / diag(A)
                Rhie–Chow fluxes of HbyA + ddt correction
                solve the pressure equation (n_nonorth + 1 times, non-orthogonal correction)
                fluxes <- conservative; U <- HbyA - (alpha V / a_P) grad p
            time += dt
        """
        dt = _positive("dt", dt)
        co = self.courant(dt)
        prev = getattr(self, "_last_courant", None)
        self._last_courant = co
        if co > self.max_courant and prev is not None and co > 2.0 * prev:
            raise FloatingPointError(
                f"the flow is diverging at t = {self.time:g} s: the Courant number grew from {prev:.3g} to {co:.3g} in "
                f"one step (dt = {dt:g} s), past max_courant = {self.max_courant:g}. Plain PISO has been seen to "
                f"diverge on tetrahedra once the viscous number mu dt / (rho h^2) passes about 0.5: use a smaller dt "
                f"or more n_correctors")
        if co > self.max_courant:
            raise ValueError(f"dt = {dt:g} s gives a Courant number {co:.3g} above max_courant = {self.max_courant:g}; "
                             f"use dt <= {dt * self.max_courant / co:.3g} s")
        self._U_old = self.U.copy()
        self._flux_old = self.mass_flux.copy()
        diag, upper, lower, b = self._assemble_momentum(dt)
        if momentum_predictor:
            gp = self.pressure_gradient()
            self.U = self._predict(diag, upper, lower, b - (self.alpha * self.mesh.cell_volume)[:, None] * gp, self.U)
        b = b + self._symmetry_force(self.U)
        iters = []
        for k in range(self.n_correctors):
            final = k == self.n_correctors - 1
            it, _ = self._correct(diag, upper, lower, b, dt=dt,
                                  rtol=None if final else max(self.pressure_tol, self.pressure_tol_first))
            iters += it
        if not (np.all(np.isfinite(self.U)) and np.all(np.isfinite(self.p))):
            raise FloatingPointError(f"the flow diverged at t = {self.time + dt:g} s (dt = {dt:g} s): non-finite U or p")
        self.last_continuity = self.continuity_residual(dt)
        viscous = float(self.mu * dt / (self.rho * np.cbrt(self.mesh.cell_volume).min() ** 2))
        self.alpha_old = self.alpha.copy()
        self.time += dt
        self.n_steps += 1
        return StepInfo(self.time, dt, co, self.last_continuity, tuple(iters), viscous)

    # ------------------------------------------------------------------ outputs
    def flow_rates(self) -> dict:
        """Volumetric fluid flow rate out of each patch, ``sum_f m_f / rho`` [m³/s] (negative into the domain)."""
        return {name: float(self.mass_flux[self.mesh.patch_faces(name)].sum() / self.rho)
                for name in self.mesh.patch_names}

    def wall_shear_stress(self) -> np.ndarray:
        """(n_faces - n_internal_faces, 3) [Pa]: ``mu (U_P - U_w)_t / d_n`` on wall faces, zero elsewhere.

        The shear the fluid exerts on the wall, in the direction of the near-wall flow.
        """
        Ub = self.boundary_velocity()
        du = self.U[self.own_b] - Ub
        n = self.normal_b
        dt_ = du - np.einsum("ij,ij->i", du, n)[:, None] * n
        tau = self._viscosity_faces()[1][:, None] * dt_ / self.mesh.wall_distance[:, None]
        tau[~self.is_wall] = 0.0
        return tau

    def cell_wall_shear(self) -> np.ndarray:
        """(n_cells, 3) [Pa]: area-weighted mean wall shear over each cell's wall faces (zero off the walls)."""
        ni = self.mesh.n_internal_faces
        area = np.where(self.is_wall, self.mesh.face_mag[ni:], 0.0)
        tot = self._sum_b(area)
        s = self._sum_b(self.wall_shear_stress() * area[:, None])
        return s / np.where(tot > 0, tot, 1.0)[:, None]

    def vorticity(self) -> np.ndarray:
        """(n_cells, 3) [1/s]: curl U from the least-squares velocity gradient."""
        G = self.velocity_gradient()
        return np.column_stack([G[:, 1, 2] - G[:, 2, 1], G[:, 2, 0] - G[:, 0, 2], G[:, 0, 1] - G[:, 1, 0]])

    def sample(self, points) -> dict:
        """Fields at arbitrary points (m, 3) [m], for the coupling.

        Returns a dict: ``cell`` (m,) int (-1 outside the mesh), ``U`` (m, 3) [m/s]
        reconstructed linearly from the cell gradient, ``grad_p`` (m, 3) [Pa/m],
        ``vorticity`` (m, 3) [1/s] and ``alpha`` (m,) [-] of the holding cell
        (NaN outside the mesh).
        """
        from .sampling import Locator, sample_cells

        if getattr(self, "_locator", None) is None:
            self._locator = Locator(self.mesh)
        x = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return sample_cells(self.mesh, self._locator(x), x, self.U, self.velocity_gradient(),
                            self.pressure_gradient(), self.alpha)

    def write_vtu(self, path, *, extra: dict | None = None) -> None:
        """Cell fields U [m/s], p [Pa], alpha [-], wall_shear [Pa], vorticity [1/s] as VTK ``.vtu`` (atomic).

        ``extra``: more cell fields by name, e.g. :meth:`KEpsilon.fields` (k, epsilon, mu_t).
        """
        from .output import write_fluid_vtu

        fields = {"U": self.U, "p": self.p, "alpha": self.alpha,
                  "wall_shear": self.cell_wall_shear(), "vorticity": self.vorticity()}
        fields.update(extra or {})
        write_fluid_vtu(path, self.mesh, fields)
