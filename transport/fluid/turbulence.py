"""k–epsilon turbulence (standard and RNG) with standard wall functions, for TKE output.

Equations (Launder & Spalding 1974, *Comput. Methods Appl. Mech. Eng.* 3, 269; RNG: Yakhot et al.
1992, *Phys. Fluids A* 4, 1510), fluid volume fraction taken as 1::

    d(rho k)/dt + div(rho U k)     = div((mu + mu_t/sigma_k) grad k) + P_k - rho eps
    d(rho eps)/dt + div(rho U eps) = div((mu + mu_t/sigma_e) grad eps) + (C1 P_k - C2* rho eps) eps/k
    mu_t = rho C_mu k^2 / eps,   P_k = 2 mu_t S:S,   S = (grad U + grad U^T)/2

``C2* = C2`` (standard) or ``C2 + C_mu eta^3 (1 - eta/eta0) / (1 + beta eta^3)`` with
``eta = sqrt(2 S:S) k / eps`` (RNG). Wall functions (Launder & Spalding 1974): in a wall cell at
distance ``y``, ``y+ = rho C_mu^(1/4) k^(1/2) y / mu``; above ``y+ = 11.225`` the cell's
``eps = C_mu^(3/4) k^(3/2) / (kappa y)`` and the wall face viscosity ``mu y+ kappa / ln(E y+)``
(log law); below it, ``eps = 2 mu k / (rho y^2)`` and the molecular viscosity (viscous sublayer).
k has zero gradient at walls. Valid as a log-law wall function for first cells at 30 < y+ < 300;
below 11.2 it falls back to the laminar sublayer, which is what a laminar fracture flow sees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

__all__ = ["KEpsilonConstants", "STANDARD", "RNG", "KEpsilon", "wall_yplus", "log_law_viscosity"]

KAPPA, E_WALL, YPLUS_LAM = 0.4187, 9.793, 11.225  # Launder & Spalding as in ANSYS Fluent: u+ = y+ meets the log law at 11.225


@dataclass(frozen=True)
class KEpsilonConstants:
    """Model constants; ``rng`` adds the RNG strain term to C2."""

    c_mu: float
    c1: float
    c2: float
    sigma_k: float
    sigma_eps: float
    rng: bool = False
    eta0: float = 4.38
    beta: float = 0.012


STANDARD = KEpsilonConstants(0.09, 1.44, 1.92, 1.0, 1.3)
RNG = KEpsilonConstants(0.0845, 1.42, 1.68, 0.7194, 0.7194, rng=True)


def wall_yplus(k, y, rho, mu, c_mu):
    """``y+ = rho C_mu^(1/4) sqrt(k) y / mu`` [-] of a wall cell (k [m²/s²], y [m])."""
    return rho * c_mu**0.25 * np.sqrt(np.maximum(k, 0.0)) * y / mu


def log_law_viscosity(yplus, mu):
    """Wall-face viscosity ``mu y+ kappa / ln(E y+)`` above y+ = 11.225, else ``mu`` [Pa s]."""
    yp = np.maximum(yplus, YPLUS_LAM)
    return np.where(yplus > YPLUS_LAM, mu * yp * KAPPA / np.log(E_WALL * yp), mu)


class KEpsilon:
    """k and eps on a :class:`~transport.fluid.solver.FluidSolver`'s mesh; :meth:`update` advances them
    with the solver's current velocity and fluxes and hands ``mu_t`` and the wall viscosity back.

    Parameters
    ----------
    solver : FluidSolver
    constants : KEpsilonConstants
        :data:`STANDARD` or :data:`RNG`.
    intensity : float
        Inlet turbulence intensity ``I``: ``k_in = 1.5 (I |U_in|)^2`` (default 0.05).
    length_scale : float
        Inlet mixing length ``l`` [m]: ``eps_in = C_mu^(3/4) k_in^(3/2) / l``.
    relax : float
        Under-relaxation of the steady k and eps solves (default 0.7).
    low_re : bool
        Damp ``mu_t`` by Launder & Sharma's ``f_mu = exp(-3.4 / (1 + Re_t/50)^2)`` and C2 by
        ``f_2 = 1 - 0.3 exp(-Re_t^2)``, ``Re_t = rho k^2 / (mu eps)`` (their extra D and E terms
        are left out): what lets laminar flow relaminarise.
    """

    def __init__(self, solver, constants: KEpsilonConstants = STANDARD, *, intensity: float = 0.05,
                 length_scale: float, relax: float = 0.7, low_re: bool = False):
        if not (intensity > 0 and length_scale > 0 and 0 < relax <= 1):
            raise ValueError(f"intensity = {intensity!r}, length_scale = {length_scale!r} must be > 0 and "
                             f"relax = {relax!r} in (0, 1]")
        self.s = solver
        self.c = constants
        self.low_re = bool(low_re)
        self.relax = float(relax)
        m = solver.mesh
        ni = m.n_internal_faces
        speed = np.sqrt((solver.bc.velocity**2).sum(axis=1))
        u_in = float(speed[solver.is_vel].mean()) if np.any(solver.is_vel) else 1e-3
        self.k_in = 1.5 * (intensity * u_in) ** 2
        self.eps_in = constants.c_mu**0.75 * self.k_in**1.5 / length_scale
        self.k = np.full(m.n_cells, self.k_in)
        self.eps = np.full(m.n_cells, self.eps_in)
        # wall cells and their distance (the nearest wall face)
        wall = solver.is_wall
        y = m.wall_distance
        self.wall_cell = np.zeros(m.n_cells, dtype=bool)
        self.wall_cell[solver.own_b[wall]] = True
        self.y_wall = np.full(m.n_cells, np.inf)
        np.minimum.at(self.y_wall, solver.own_b[wall], y[wall])
        self._ni = ni
        self.mu_t = self._mu_t()

    def _re_t(self):
        """Turbulence Reynolds number ``rho k^2 / (mu eps)`` [-]."""
        return self.s.rho * self.k**2 / (self.s.mu * np.maximum(self.eps, 1e-30))

    def _mu_t(self):
        mu_t = self.s.rho * self.c.c_mu * self.k**2 / np.maximum(self.eps, 1e-30)
        if self.low_re:  # Launder & Sharma (1974) f_mu = exp(-3.4 / (1 + Re_t/50)^2)
            mu_t = mu_t * np.exp(-3.4 / (1.0 + self._re_t() / 50.0) ** 2)
        return mu_t

    def _solve(self, phi, gamma_int, gamma_b, fixed_b, b_src, d_src, dt, fixed_cells=None, fixed_values=None):
        """Upwind convection-diffusion of one scalar with sources ``b_src - d_src phi`` (per cell, already x V)."""
        s = self.s
        m = s.mesh
        n, ni = m.n_cells, self._ni
        flux = s.mass_flux[:ni]
        g = gamma_int * s.coef_int
        upper = -g + np.minimum(flux, 0.0)
        lower = -g - np.maximum(flux, 0.0)
        diag = np.bincount(s.own_i, g + np.maximum(flux, 0.0), minlength=n) + np.bincount(
            s.nei, g + np.maximum(-flux, 0.0), minlength=n)
        fb = s.mass_flux[ni:]
        gb = gamma_b * s.coef_b
        # velocity inlets: fixed value (diffusion and inflow); outflow faces: upwind; walls: zero gradient
        diag += s._sum_b(np.where(s.is_vel, gb, 0.0) + np.maximum(fb, 0.0) * (s.is_vel | s.is_p))
        b = b_src + s._sum_b(np.where(s.is_vel, gb * fixed_b - np.minimum(fb, 0.0) * fixed_b, 0.0)
                             - np.where(s.is_p, np.minimum(fb, 0.0), 0.0) * phi[s.own_b])
        diag = diag + d_src
        if dt is not None:
            t = s.rho * m.cell_volume / dt
            diag += t
            b = b + t * phi
        else:
            diag = diag / self.relax
            b = b + (1.0 - self.relax) * diag * phi
        if fixed_cells is not None and np.any(fixed_cells):
            upper = np.where(fixed_cells[s.own_i], 0.0, upper)
            lower = np.where(fixed_cells[s.nei], 0.0, lower)
            diag = np.where(fixed_cells, 1.0, diag)
            b = np.where(fixed_cells, fixed_values, b)
        A = s.pattern.matrix(diag, upper, lower)
        out = spla.spsolve(A.tocsc(), b) if n <= 200000 else spla.bicgstab(A, b, x0=phi, rtol=1e-8)[0]
        return np.maximum(out, 1e-30)

    def update(self, dt: float | None = None) -> None:
        """Advance k then eps one step (``dt`` [s]) or one relaxed steady iteration (``dt=None``)."""
        s, c = self.s, self.c
        m = s.mesh
        V = m.cell_volume
        rho, mu = s.rho, s.mu
        G = s.velocity_gradient()
        S = 0.5 * (G + np.transpose(G, (0, 2, 1)))
        s2 = 2.0 * np.einsum("nij,nij->n", S, S)
        mu_t = self._mu_t()
        P = mu_t * s2
        k, eps = self.k, self.eps
        from .operators import interpolate

        mt_int = interpolate(m, mu_t)
        mt_b = mu_t[s.own_b]
        # k: P - rho eps, the sink implicit
        self.k = self._solve(k, mu + mt_int / c.sigma_k, mu + mt_b / c.sigma_k, np.full(len(mt_b), self.k_in),
                             V * P, V * rho * eps / np.maximum(k, 1e-30), dt)
        k = self.k
        # eps: (C1 P - C2* rho eps) eps / k, with wall cells fixed by the wall function
        c2 = np.full(m.n_cells, c.c2)
        if c.rng:
            eta = np.sqrt(s2) * k / np.maximum(eps, 1e-30)
            c2 = c.c2 + c.c_mu * eta**3 * (1 - eta / c.eta0) / (1 + c.beta * eta**3)
        if self.low_re:  # Launder & Sharma f_2 = 1 - 0.3 exp(-Re_t^2)
            c2 = c2 * (1.0 - 0.3 * np.exp(-self._re_t() ** 2))
        yp = wall_yplus(k, self.y_wall, rho, mu, c.c_mu)
        eps_wall = np.where(yp > YPLUS_LAM, c.c_mu**0.75 * k**1.5 / (KAPPA * self.y_wall),
                            2.0 * mu * k / (rho * self.y_wall**2))
        ratio = eps / np.maximum(k, 1e-30)
        self.eps = self._solve(eps, mu + mt_int / c.sigma_eps, mu + mt_b / c.sigma_eps,
                               np.full(len(mt_b), self.eps_in), V * c.c1 * ratio * P,
                               V * np.maximum(c2, 0.0) * rho * ratio, dt, self.wall_cell, eps_wall)
        self.mu_t = self._mu_t()
        # wall faces: log-law viscosity from the owner cell's k
        yb = m.wall_distance
        ypb = wall_yplus(self.k[s.own_b], yb, rho, mu, c.c_mu)
        mu_wall = np.where(s.is_wall, log_law_viscosity(ypb, mu), mu)
        s.set_eddy_viscosity(self.mu_t, mu_wall)

    def fields(self) -> dict:
        """Cell fields for VTK output: ``k`` [m²/s²], ``epsilon`` [m²/s³], ``mu_t`` [Pa s]."""
        return {"k": self.k, "epsilon": self.eps, "mu_t": self.mu_t}

    def yplus(self) -> np.ndarray:
        """(n_b,) y+ of the wall faces from the owner cells' k (0 off the walls)."""
        s = self.s
        yp = wall_yplus(self.k[s.own_b], s.mesh.wall_distance, s.rho, s.mu, self.c.c_mu)
        return np.where(s.is_wall, yp, 0.0)
