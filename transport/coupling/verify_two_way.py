"""Two-way coupled validation cases (TwoWayCoupling: DEM grains in the 3-D volume-averaged fluid).

- :func:`single_sphere`: a sphere settling two-way coupled in a closed box feels its own disturbance.
  Theory (derived here; Maxey & Patel 2001, *Int. J. Multiphase Flow* 27, 1603, for the Gaussian
  force-coupling method): a force ``F`` spread as a Gaussian of width sigma drives, in unbounded Stokes
  flow, ``u(x) = int G(x - y) F g(y) dy`` (``G`` the Oseen tensor). The angular mean of ``G`` is
  ``I / (6 pi mu r)``, so at the centre ``u(0) = F/(6 pi mu) <1/r>_g = F sqrt(2/pi) / (6 pi mu sigma)``; the
  velocity *gathered* with the same Gaussian (the coupling's adjoint, a Gaussian of width sqrt(2) sigma
  against the point) is ``F / (6 pi mu sigma sqrt(pi))`` (FCM's ``a = sqrt(pi) sigma``). A sphere at terminal
  velocity has ``F = K v_slip`` with ``K = 3 pi mu d`` (Stokes), so the fluid it drags along is
  ``u = (1/(2 sqrt(pi))) (d/sigma) v_slip = 0.282 (d/sigma) v_slip`` (gathered; ``0.399 (d/sigma)`` at the
  point), and the terminal velocity ``v = v_slip + u`` comes out that fraction too high. In a closed box
  of side ``L`` the walls take off ``C (d/L)`` (independent of sigma while sigma << L), so the slope of
  the error against ``d/sigma`` is the test.
- :func:`fixed_bed`: a frozen random pack of DEM grains in a channel; the pressure gradient against Ergun.
- :func:`hindered_settling`: a homogeneous suspension in a closed box against Richardson–Zaki.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from ..config import Material
from ..dem import DEM
from ..fluid import FluidSolver
from ..fluid.blocks import hex_grid_mesh
from .drag import cd_schiller_naumann
from .forces import ForceModel

if TYPE_CHECKING:  # the verify module imports this one: its Check only for the annotations
    from ..verify import Check
from .two_way import TwoWayCoupling

__all__ = ["single_sphere", "SELF_DISTURBANCE_GATHERED", "SELF_DISTURBANCE_POINT"]

G = 9.81
SELF_DISTURBANCE_GATHERED = 1.0 / (2.0 * math.sqrt(math.pi))  # 0.2821: u / v_slip per unit d / sigma
SELF_DISTURBANCE_POINT = 0.5 * math.sqrt(2.0 / math.pi)         # 0.3989


def closed_box(n: int, h: float):
    """A closed cube of ``n`` hexahedra of size ``h`` a side: no-slip walls, one top corner face at p = 0
    (the pressure reference; the net flow through it is zero once the grains' volume inside is constant)."""
    xs = np.linspace(0.0, n * h, n + 1)

    def label(c, nrm):
        out = np.full(len(c), "wall", dtype=object)
        out[(nrm[:, 2] > 0) & (c[:, 0] < h) & (c[:, 1] < h)] = "outlet"
        return out

    return hex_grid_mesh(xs, xs, xs, label, require_inlet_outlet=False)


def stokes_terminal(d, rho_p, rho_f, mu) -> float:
    """Isolated terminal speed [m/s] with Schiller–Naumann drag (Stokes at Re << 1), by ``brentq``."""
    weight = (rho_p - rho_f) * math.pi * d**3 / 6 * G

    def balance(v):
        return weight - 0.5 * rho_f * cd_schiller_naumann(rho_f * v * d / mu) * math.pi * d * d / 4 * v * v

    stokes = (rho_p - rho_f) * G * d * d / (18 * mu)
    return brentq(balance, 1e-6 * stokes, 2 * stokes, xtol=1e-15, rtol=1e-13)


def single_sphere(sigma: float, *, n: int = 16, h: float = 0.5e-3, d: float = 1e-3, split: str = "explicit",
                  steps: int = 40, viscous_number: float = 2.0) -> dict:
    """A sphere released at the centre of a closed box, two-way coupled (volume not displaced: alpha = 1).

    Fluid: rho_f = 100 kg/m³, mu = 0.3 Pa s; sphere rho_p = 2650 kg/m³, d = 1 mm (Re ~ 5e-3). The fluid
    step is ``viscous_number rho_f h² / mu`` (PISO holds at viscous numbers of a few on hexahedra); the
    sphere's response time ``rho_p d² / (18 mu)`` is ~4 fluid steps; ``steps`` fluid steps reach the
    fixed point to ~1e-4 and move the sphere ~0.02 sigma. Returns d/sigma, the relative terminal-velocity
    error, the fluid velocity gathered at the sphere over the slip, and the slip error.
    """
    rho_f, mu, rho_p = 100.0, 0.3, 2650.0
    mesh = closed_box(n, h)
    solver = FluidSolver(mesh, rho_f, mu)
    mat = Material(density=rho_p, young=1e3, poisson=0.3, restitution=0.5)
    n_sub = 5
    dt = viscous_number * rho_f * h * h / mu
    centre = np.full((1, 3), n * h / 2)
    dem = DEM(centre, np.zeros((1, 3)), np.zeros((1, 3)), [d / 2], mat, None, dt / n_sub, gravity=(0.0, 0.0, -G))
    model = ForceModel(drag="schiller_naumann", saffman=False, magnus=False, pressure_gradient=False, torque=False)
    c = TwoWayCoupling(dem, solver, kernel_width=sigma, n_sub=n_sub, model=model, split=split, displace=False)
    v_t = stokes_terminal(d, rho_p, rho_f, mu)
    for _ in range(steps):
        c.step()
    v = -float(dem.vel[0, 2])
    u = -float((c.weights() @ solver.U)[0, 2])
    return {"d_over_sigma": d / sigma, "error": v / v_t - 1.0, "fluid_over_slip": u / (v - u),
            "slip_error": (v - u) / v_t - 1.0, "moved": float(centre[0, 2] - dem.pos[0, 2]),
            "re": rho_f * v * d / mu}


def frozen_pack(width: float, height: float, d: float, *, seed: int, friction: float = 0.3,
                x0: float = 0.0, max_steps: int = 40000, tol: float = 1e-7, progress=None) -> np.ndarray:
    """Centres (n, 3) [m] of a random pack of spheres of diameter ``d`` poured along -x onto a plane at
    ``x = x0``, periodic in y and z over ``[0, width)``, about ``height`` deep.

    Grains are placed at random (RSA, solid fraction 0.22) and fall under 50 m/s² (to settle in fewer
    steps; the pack's structure, set by friction and restitution, does not depend on g while overlaps stay
    small: 1e-3 d here) with restitution 0.1 until the kinetic energy per unit weight and diameter is
    below ``tol`` (or ``max_steps``).
    """
    from ..config import rayleigh_time
    from ..dem import PeriodicBox, PlaneWalls
    from ..dem.insertion import random_fill

    if not (0 <= friction <= 2):
        raise ValueError(f"friction = {friction!r} must lie in [0, 2]")
    rng = np.random.default_rng(seed)
    r = d / 2
    n = int(round(0.6 * width * width * height / (math.pi * d**3 / 6)))
    top = x0 + r + 0.6 / 0.22 * height * (width / (width - d)) ** 2  # RSA at 0.22 in the box of centres
    pos = random_fill([x0 + r, r, r], [top, width - r, width - r], np.full(n, r), rng=rng)
    mat = Material(density=2650.0, young=1e7, poisson=0.3, restitution=0.1, friction=friction)
    dt = 0.1 * rayleigh_time(r, mat)
    dem = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(n, r), mat,
              PlaneWalls([[x0, 0.0, 0.0]], [[1.0, 0.0, 0.0]]), dt,
              periodic=PeriodicBox((x0 - d, 0.0, 0.0), (top + d, width, width), (False, True, True)),
              gravity=(-50.0, 0.0, 0.0))
    for _ in range(max(1, max_steps // 500)):
        dem.run(500)
        e = sum(dem.kinetic_energy()) / (dem.mass.sum() * 50.0 * d)
        if progress is not None:
            progress(dem.time, e)
        if e < tol:
            break
    p = dem.pos.copy()
    p[:, 1:] %= width
    return p


def bed_channel(width: float, length: float, h: float):
    """Hexahedra ``h`` on x in [0, length], y and z in [0, width]: inlet at x = 0, outlet at x = length,
    symmetry planes on the four sides (no wall friction: the bed alone resists the flow)."""
    xs = np.linspace(0.0, length, int(round(length / h)) + 1)
    ys = np.linspace(0.0, width, int(round(width / h)) + 1)

    def label(c, nrm):
        out = np.full(len(c), "symmetry", dtype=object)
        out[nrm[:, 0] < 0] = "inlet"
        out[nrm[:, 0] > 0] = "outlet"
        return out

    return hex_grid_mesh(xs, ys, ys, label)


def ergun_gradient(alpha, d, u_sup, rho_f, mu):
    """Ergun's ``-dp/dx`` [Pa/m] for superficial velocity ``u_sup``: Gidaspow's beta with ``-alpha dp/dx =
    beta u_sup / alpha`` gives ``150 (1-a)² mu U / (a³ d²) + 1.75 (1-a) rho U² / (a³ d)`` (Ergun 1952)."""
    return (150 * (1 - alpha) ** 2 * mu * u_sup / (alpha**3 * d * d)
            + 1.75 * (1 - alpha) * rho_f * u_sup * u_sup / (alpha**3 * d))


def di_felice_gradient(alpha, d, u_sup, rho_f, mu):
    """Di Felice's ``-dp/dx`` [Pa/m] in a fixed bed: ``n K u_sup / alpha² `` with ``n = (1-a)/V_p``,
    ``K`` Di Felice's at the interstitial slip ``u_sup / alpha`` (``Re_p = rho U d / mu``)."""
    from .drag import k_di_felice

    k = k_di_felice(d, alpha, u_sup / alpha, rho_f, mu)
    return (1 - alpha) / (math.pi * d**3 / 6) * k * u_sup / alpha**2


def fixed_bed(law: str = "ergun", *, seed: int = 0, width: float = 8e-3, bed: float = 12e-3, d: float = 1e-3,
              h: float = 1e-3, sigma: float = 1.5e-3, u_sup: float = 1e-4, steps: int = 12,
              positions=None, kernel: str = "balanced", spread: str = "gaussian") -> dict:
    """Water (1000 kg/m³, 1e-3 Pa s) at superficial ``u_sup`` through a frozen pack (``frozen_pack``) in
    ``bed_channel``; the full coupled path (kernel void fraction, implicit drag, PISO) run to its steady
    state. Measured: ``-dp/dx`` between the cross-sections 3 sigma inside the bed's ends (area means of
    the cell pressure), ``alpha`` the mean of the cell void fraction between them. Expected: the law's
    fixed-bed gradient at that alpha. ``kernel``, ``spread``: TwoWayCoupling's ("balanced" or "truncated";
    "gaussian" or "diffusion")."""
    rho_f, mu = 1000.0, 1e-3
    x0 = 4 * sigma
    pos = frozen_pack(width, bed, d, seed=seed, x0=x0) if positions is None else np.asarray(positions, float)
    length = pos[:, 0].max() + d / 2 + 4 * sigma
    length = h * math.ceil(length / h)
    mesh = bed_channel(width, length, h)
    solver = FluidSolver(mesh, rho_f, mu, inlet_velocity=u_sup)
    mat = Material(density=2650.0, young=1e3, poisson=0.3, restitution=0.5)
    dem = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(len(pos), d / 2), mat, None, 1e-4,
              gravity=(0.0, 0.0, 0.0))
    model = ForceModel(drag=law, saffman=False, magnus=False, pressure_gradient=False, torque=False)
    # frozen: the DEM never steps; the fluid step is n_sub DEM steps, 0.05 s (viscous number 0.05; the
    # drag relaxation time rho alpha / beta ~ 3 ms, so a dozen steps reach the steady state)
    c = TwoWayCoupling(dem, solver, kernel_width=sigma, n_sub=500, model=model, split="implicit", frozen=True,
                       kernel=kernel, spread=spread)
    c.start()
    for _ in range(steps):
        c.step()
    xc = mesh.cell_centre[:, 0]
    top = pos[:, 0].max() + d / 2
    a, b = x0 + 3 * sigma, top - 3 * sigma
    ia = np.isclose(xc, xc[np.argmin(np.abs(xc - a))])
    ib = np.isclose(xc, xc[np.argmin(np.abs(xc - b))])
    xa, xb = xc[ia][0], xc[ib][0]
    grad = (solver.p[ia].mean() - solver.p[ib].mean()) / (xb - xa)
    inside = (xc >= xa) & (xc <= xb)
    alpha = float(np.sum(solver.alpha[inside] * mesh.cell_volume[inside]) / mesh.cell_volume[inside].sum())
    spread = float(solver.alpha[inside].std())
    pred = {"ergun": ergun_gradient, "gidaspow": ergun_gradient, "di_felice": di_felice_gradient}[law]
    # cell by cell (resistance r = -dp/dx / U, linear in U here): slabs across
    # the flow in series, each slab's cells in parallel; and columns along the flow in parallel, each in series
    # (the two Wiener-type estimates that bracket a heterogeneous medium's resistance)
    ix = np.round((xc[inside] - xa) / h).astype(int)
    iyz = np.round(mesh.cell_centre[inside, 1] / h).astype(int) * 10000 + np.round(mesh.cell_centre[inside, 2] / h).astype(int)
    # the resistance the fluid carries in each cell: -alpha dp/dx = K_imp u, U = alpha u -> K_imp / alpha²
    res = solver.source_implicit[inside] / solver.alpha[inside] ** 2
    slabs = np.mean([1.0 / np.mean(1.0 / res[ix == i]) for i in np.unique(ix)])
    _, col = np.unique(iyz, return_inverse=True)
    columns = 1.0 / np.mean(1.0 / (np.bincount(col, res) / np.bincount(col)))
    return {"law": law, "gradient": float(grad), "expected": pred(alpha, d, u_sup, rho_f, mu), "alpha": alpha,
            "expected_slabs": float(slabs * u_sup), "expected_columns": float(columns * u_sup),
            "alpha_std": spread, "n_grains": len(pos), "permeability": mu * u_sup / float(grad),
            "kozeny_carman": d * d * alpha**3 / (180 * (1 - alpha) ** 2), "re_p": rho_f * u_sup * d / mu,
            "positions": pos}


def richardson_zaki_n(re: float) -> float:
    """Garside & Al-Dibouni (1977): ``n = (5.1 + 0.27 Re^0.9) / (1 + 0.1 Re^0.9)`` (5.1 at Re -> 0;
    Richardson & Zaki's own 4.65 is the other common low-Re value)."""
    if not re >= 0:
        raise ValueError(f"re = {re!r} must be >= 0")
    return (5.1 + 0.27 * re**0.9) / (1 + 0.1 * re**0.9)


def di_felice_terminal(d, rho_p, rho_f, mu) -> float:
    """Isolated terminal speed [m/s] with Di Felice's drag at alpha = 1 (Dallavalle's C_D), by ``brentq``."""
    from .drag import cd_dallavalle

    weight = (rho_p - rho_f) * math.pi * d**3 / 6 * G
    stokes = (rho_p - rho_f) * G * d * d / (18 * mu)
    return brentq(lambda v: weight - 0.5 * rho_f * cd_dallavalle(rho_f * v * d / mu) * math.pi * d * d / 4 * v * v,
                  1e-6 * stokes, 2 * stokes, xtol=1e-15, rtol=1e-13)


def hindered_settling(alpha: float, *, n: int = 8, h: float = 1.5e-3, d: float = 1e-3, sigma: float = 2e-3,
                      seed: int = 0, steps: int = 80, average_over: int = 20) -> dict:
    """A homogeneous suspension at fluid fraction ``alpha`` settling in a closed box (``closed_box``).

    Grains (d = 1 mm, 2650 kg/m³) on a jittered simple-cubic lattice filling the box (``k`` per side,
    the ``k`` whose fraction is nearest ``alpha``; jitter 0.05 of the spacing; the box's true fluid
    fraction is returned as ``alpha_box`` and the expected values use it) in fluid of 1000 kg/m³, 0.1 Pa s (Re_t ~ 0.09);
    Di Felice drag, pressure-gradient force (model A), explicit buoyancy; implicit split; fluid step a
    quarter of the response time ``rho_p d² / (18 mu)``. The box is closed (the only opening, one top
    corner face at p = 0, is the pressure reference), so the mixture's volume flux through every horizontal
    plane is zero: the grains' mean velocity *is* their velocity relative to the volume-averaged mixture,
    Richardson–Zaki's ``v_t alpha^n``. Measured over the last ``average_over`` steps, grains farther than
    sigma from every wall.

    Model A with Di Felice gives n = 4.7 exactly at Re -> 0: the dynamic pressure gradient carries the
    suspension's excess weight, ``-alpha dp/dz = n_p F_d``, so each grain's drag is ``alpha`` times its net
    weight, ``F_d = 2.88 pi mu d (v/alpha) alpha^(-2.7)`` at the interstitial slip ``v / alpha``.
    """
    from ..dem import box_walls

    if not (0.5 <= alpha < 1):
        raise ValueError(f"alpha = {alpha!r} must lie in [0.5, 1)")
    rho_f, mu, rho_p = 1000.0, 0.1, 2650.0
    rng = np.random.default_rng(seed)
    side = n * h
    k = int(round(side / (d * (math.pi / (6 * (1 - alpha))) ** (1 / 3))))  # grains per side nearest alpha
    a = side / k
    if a < 1.05 * d:
        raise ValueError(f"alpha = {alpha!r} needs a lattice spacing {a:.3g} m below 1.05 d in this box")
    g = a * (np.arange(k) + 0.5)
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    pos += rng.uniform(-0.05 * a, 0.05 * a, pos.shape)
    mesh = closed_box(n, h)
    solver = FluidSolver(mesh, rho_f, mu)
    tau = rho_p * d * d / (18 * mu)
    n_sub = 5
    mat = Material(density=rho_p, young=1e5, poisson=0.3, restitution=0.5, friction=0.3)
    dem = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(len(pos), d / 2), mat,
              box_walls([0.0, 0.0, 0.0], [side] * 3), 0.25 * tau / n_sub, gravity=(0.0, 0.0, -G))
    model = ForceModel(drag="di_felice", saffman=False, magnus=False, pressure_gradient=True, torque=False)
    c = TwoWayCoupling(dem, solver, kernel_width=sigma, n_sub=n_sub, model=model, split="implicit")
    c.start()
    v_t = di_felice_terminal(d, rho_p, rho_f, mu)
    samples = []
    for i in range(steps):
        c.step()
        if i >= steps - average_over:
            inner = np.all((dem.pos > sigma) & (dem.pos < side - sigma), axis=1)
            samples.append(-dem.vel[inner, 2].mean())
    phi_box = len(pos) * math.pi * d**3 / 6 / side**3
    v = float(np.mean(samples))
    re = rho_f * v_t * d / mu
    return {"alpha": alpha, "alpha_box": 1 - phi_box, "n_grains": len(pos), "velocity": v, "v_t": v_t,
            "ratio": v / v_t, "rz_4.65": (1 - phi_box) ** 4.65, "rz_gad": (1 - phi_box) ** richardson_zaki_n(re),
            "di_felice_4.7": (1 - phi_box) ** 4.7, "re_t": re, "drift": float(np.std(samples) / v)}


# ------------------------------------------------------------------ cases for `transport verify coupling`


def momentum_balance_case() -> "Check":
    """One implicit-split fluid step with 10 DEM sub-steps, eight grains at rest in a plug flow, no gravity:
    ``|grain momentum gained + fluid source integral| / |grain momentum|`` (exact to rounding; 1e-12)."""
    from ..verify import Check

    xs = np.linspace(0.0, 6e-3, 7)

    def label(c, nrm):
        out = np.full(len(c), "symmetry", dtype=object)
        out[nrm[:, 0] < 0] = "inlet"
        out[nrm[:, 0] > 0] = "outlet"
        return out

    solver = FluidSolver(hex_grid_mesh(xs, xs, xs, label), 1000.0, 1e-3, inlet_velocity=0.02)
    solver.solve_steady()
    pos = np.random.default_rng(1).uniform(1.5e-3, 4.5e-3, (8, 3))
    mat = Material(density=2650.0, young=1e3, poisson=0.3, restitution=0.5)
    dem = DEM(pos, np.zeros((8, 3)), np.zeros((8, 3)), np.full(8, 1e-4), mat, None, 1e-4, gravity=(0.0, 0.0, 0.0))
    c = TwoWayCoupling(dem, solver, kernel_width=1e-3, n_sub=10, model=ForceModel(pressure_gradient=False))
    c.step()
    grains = (dem.mass[:, None] * dem.vel).sum(axis=0)
    V = solver.mesh.cell_volume
    fluid = c.dt * np.sum(V[:, None] * (solver.source_explicit - solver.source_implicit[:, None] * solver.U), axis=0)
    return Check("two_way_momentum_balance", float(np.abs(grains + fluid).max() / np.abs(grains).max()), 0.0, 1e-12,
                 absolute=True, note="implicit drag split, drag + Saffman + Magnus, 10 sub-steps [relative]")


def self_disturbance_case() -> "Check":
    """Slope of the two-way terminal-velocity error against d/sigma (sigma = 0.75, 1, 1.25 mm; 8 mm closed
    box) against the gathered Gaussian Stokeslet's 0.282 (25 %; the box walls take ~13 % off here)."""
    from ..verify import Check

    rows = [single_sphere(s, n=16) for s in (0.75e-3, 1.0e-3, 1.25e-3)]
    x = np.array([r["d_over_sigma"] for r in rows])
    y = np.array([r["error"] for r in rows])
    return Check("self_disturbance_slope", float(np.polyfit(x, y, 1)[0]), SELF_DISTURBANCE_GATHERED, 0.25,
                 note="d(v/v_t)/d(d/sigma), single sphere, Stokes")


def hindered_settling_case(alpha: float = 0.9) -> "Check":
    """Mean settling velocity / v_t of a suspension at ``alpha`` in a closed box against Richardson–Zaki
    ``alpha^4.65`` at the box's true fluid fraction (15 %)."""
    from ..verify import Check

    r = hindered_settling(alpha)
    return Check(f"hindered_settling_{alpha:g}", r["ratio"], r["rz_4.65"], 0.15,
                 note=f"alpha_box {r['alpha_box']:.4f}, {r['n_grains']} grains, Di Felice's own alpha^4.7 = "
                      f"{r['di_felice_4.7']:.4f}, Garside–Al-Dibouni {r['rz_gad']:.4f} [v / v_t]")
