"""Spheres of a DEM in the 3-D volume-averaged fluid, two-way coupled through the Gaussian kernel.

The step order, once (STYLE.md principle 6)::

    TwoWayCoupling.step():                     (one fluid step = n_sub DEM steps)
        W <- kernel weights of the grains        (exchange.kernel_weights, width sigma)
        alpha_c <- max(1 - W.T V_p / V_c, floor)  -> fluid
        u_f, alpha, grad p, curl u at the grains <- W @ (cell fields)   (the adjoint of the spread)
        K, exchange (drag + lifts) <- sphere_fluid_forces(...)
        "explicit": fluid source -W.T exchange / V        ; fluid.step(dt) ; grain force = exchange
        "implicit": fluid K_imp = W.T K / V,
                    S_exp = W.T (K u_p - lifts) / V       ; fluid.step(dt)
                    u_f' <- W @ U (the velocity the step ended with)
                    grain force = K (u_f' - u_p) + lifts   (K and u_p of the step's start)
        grain force += -V_p grad p (model A) - rho_f V_p g (buoyancy: the pressure is dynamic)
        DEM external force <- grain force, held over the sub-steps ; dem.run(n_sub)

Either way the impulse the grains receive over the step, ``n_sub dt_DEM sum_p exchange_p``, is
exactly minus the fluid's source integrated over the step, ``dt sum_c V_c (S_exp - K_imp U)``
(the DEM applies an external force set before ``run`` from the first half kick on, so a held force
``f`` gives ``n_sub dt f`` exactly; see ``exchange`` for the fluid side). ``last_balance`` records both.

The implicit split (seed 004 eqs. 4–5) keeps the fluid stable however large ``K dt / (rho alpha)``
is (a packed bed); the grains' update stays explicit, so ``n_sub dt_DEM`` must stay below about twice
the grains' response time ``m / K`` (docs/physics.md, "How the drag update limits accuracy").
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .centres import CentreGrid
from .diffusion import DiffusionKernel, DiffusionWeights
from .exchange import KERNELS, kernel_balance, kernel_grid, kernel_locate, momentum_split, void_fraction
from .forces import ForceModel, sphere_fluid_forces

__all__ = ["TwoWayCoupling", "SPLITS"]

SPLITS = ("explicit", "implicit")


class TwoWayCoupling:
    """Free spheres of ``dem`` in ``solver`` (a :class:`transport.fluid.FluidSolver`), see the module docstring.

    Parameters
    ----------
    dem : DEM (free spheres only)
    solver : FluidSolver (its ``rho`` and ``mu`` are the fluid's)
    kernel_width : float [m], > 0, the Gaussian's standard deviation sigma
    n_sub : int >= 1, DEM steps per fluid step
    model : ForceModel (default: Di Felice, all forces)
    split : "explicit" or "implicit"
    min_void_fraction : float in (0, 1], the floor of the cell void fraction
    frozen : bool, grains held still (a fixed bed): forces are computed, the DEM is not advanced
    displace : bool, the grains' volume is taken out of the fluid (False: alpha = 1, the dilute limit, to
        validate the force coupling alone)
    kernel : "balanced" (default: cell factors that keep a uniform suspension uniform at walls,
        ``exchange.kernel_balance``) or "truncated" (the plain kernel cut at the boundary)
    spread : "gaussian" (default: the kernel matrix of ``exchange``) or "diffusion" (each grain into its
        nearest cell, the cell fields smoothed by diffusion to the same sigma, ``coupling.diffusion``;
        ``kernel`` must then be "balanced", the diffusion kernel being uniform at walls by construction)
    """

    def __init__(self, dem, solver, *, kernel_width: float, n_sub: int, model: ForceModel | None = None,
                 split: str = "implicit", min_void_fraction: float = 0.2, frozen: bool = False,
                 displace: bool = True, kernel: str = "balanced", spread: str = "gaussian"):
        if not (np.isfinite(kernel_width) and kernel_width > 0):
            raise ValueError(f"kernel_width = {kernel_width!r} must be a finite number > 0 [m]")
        if int(n_sub) != n_sub or n_sub < 1:
            raise ValueError(f"n_sub = {n_sub!r} must be an integer >= 1")
        if split not in SPLITS:
            raise ValueError(f"split = {split!r} must be one of {SPLITS}")
        if not (0 < min_void_fraction <= 1):
            raise ValueError(f"min_void_fraction = {min_void_fraction!r} must lie in (0, 1]")
        if kernel not in KERNELS:
            raise ValueError(f"kernel = {kernel!r} must be one of {KERNELS}")
        if spread not in ("gaussian", "diffusion"):
            raise ValueError(f"spread = {spread!r} must be one of ('gaussian', 'diffusion')")
        if spread == "diffusion" and kernel != "balanced":
            raise ValueError(f"kernel = {kernel!r} is for spread = 'gaussian'")
        if len(dem.bmass):
            raise ValueError(f"the DEM holds {len(dem.bmass)} clumps; TwoWayCoupling couples free spheres only")
        self.model = ForceModel() if model is None else model
        if not isinstance(self.model, ForceModel):
            raise TypeError(f"model must be a ForceModel, got {type(self.model).__name__}")
        self.dem, self.solver = dem, solver
        self.sigma = float(kernel_width)
        self.n_sub = int(n_sub)
        self.split = split
        self.floor = float(min_void_fraction)
        self.frozen = bool(frozen)
        self.displace = bool(displace)
        m = solver.mesh
        self.kernel = kernel
        self.spread = spread
        self.diffusion = None
        if spread == "diffusion":
            self.diffusion = DiffusionKernel.from_mesh(m, self.sigma)
            self._cells = CentreGrid(m.cell_centre, float(np.cbrt(np.mean(m.cell_volume))))
        else:
            self._tree = cKDTree(m.cell_centre)
            self._grid = kernel_grid(m.cell_centre, self.sigma)
            self._factor = (kernel_balance(m.cell_centre, m.cell_volume, self.sigma, cell_tree=self._tree)
                            if kernel == "balanced" else None)
        self.last_balance = None
        self.time = 0.0

    def start(self) -> None:
        """Hand the fluid the grains' void fraction as both the current and the previous one, so the first
        step sees no ``d(alpha)/dt`` from grains that were in place before it (a bed or a suspension at t = 0)."""
        d, s = self.dem, self.solver
        vol = np.pi / 6.0 * (2.0 * d.radius) ** 3
        s.set_void_fraction(void_fraction(self.weights(), vol if self.displace else 0.0 * vol, s.mesh.cell_volume,
                                          floor=self.floor))
        s.alpha_old = s.alpha.copy()

    @property
    def dt(self) -> float:
        """The fluid step [s]: ``n_sub`` DEM steps."""
        return self.n_sub * self.dem.dt

    def weights(self):
        """The kernel matrix of the grains' current positions (a ``DiffusionWeights`` with the diffusion kernel)."""
        m = self.solver.mesh
        pos = self.dem.pos
        if self.diffusion is not None:
            return DiffusionWeights(self.diffusion, self._cells.nearest(pos))
        return kernel_locate(pos, m.cell_volume, self.sigma, self._grid, cell_factor=self._factor)[1]

    def _gathered(self, W):
        s = self.solver
        vort = s.vorticity() if (self.model.saffman or self.model.magnus or self.model.torque) else np.zeros_like(s.U)
        # the kernel mean of values <= 1 may round a hair above 1
        return W @ s.U, np.minimum(W @ s.alpha, 1.0), W @ s.pressure_gradient(), W @ vort

    def _forces(self, W, u_p):
        d = self.dem
        u_f, alpha, grad_p, vort = self._gathered(W)
        return sphere_fluid_forces(self.model, 2.0 * d.radius, alpha, u_f, u_p, vort, d.omega, grad_p,
                                   self.solver.rho, self.solver.mu), u_f

    def step(self) -> None:
        """One fluid step and its DEM sub-steps (module docstring)."""
        d, s = self.dem, self.solver
        V = s.mesh.cell_volume
        dt = self.dt
        W = self.weights()
        vol = np.pi / 6.0 * (2.0 * d.radius) ** 3
        s.set_void_fraction(void_fraction(W, vol if self.displace else 0.0 * vol, V, floor=self.floor))
        u_p = d.vel.copy()
        f, u_f = self._forces(W, u_p)
        if self.split == "explicit":
            exchange = f["exchange"]
            s.set_momentum_source(explicit=-(W.T @ exchange) / V[:, None], implicit=np.zeros(len(V)))
            s.step(dt)
            force = f["force"].copy()
        else:
            lifts = f["exchange"] - f["k"][:, None] * (u_f - u_p)
            implicit, explicit = momentum_split(W, f["k"], u_p, lifts, V)
            s.set_momentum_source(explicit=explicit, implicit=implicit)
            s.step(dt)
            u_new = W @ s.U
            exchange = f["k"][:, None] * (u_new - u_p) + lifts
            force = exchange.copy()
            if self.model.pressure_gradient:
                force -= vol[:, None] * (W @ s.pressure_gradient())
        fluid = dt * np.sum(V[:, None] * (s.source_explicit - s.source_implicit[:, None] * s.U), axis=0)
        self.last_balance = {"grains": dt * exchange.sum(axis=0), "fluid": fluid,
                             "pressure": dt * (force - exchange).sum(axis=0), "k": f["k"], "exchange": exchange}
        d.fext[:] = force - (s.rho * vol)[:, None] * d.gravity[None, :]
        if not self.frozen:
            d.run(self.n_sub)
        self.time += dt
