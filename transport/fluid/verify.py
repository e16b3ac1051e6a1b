"""Validation cases of the fluid solver: ``transport verify fluid``.

Each case solves a small flow on an in-memory hexahedral mesh and returns a
:class:`transport.verify.Check` (measured beside expected and tolerance); the
tests in ``tests/transport/test_fluid_*.py`` call the same functions.

Analytic anchors
----------------
Plane Poiseuille flow between walls ``w`` apart driven by ``dp`` over a length
``L`` (per unit height ``H``): ``Q = w^3 dp H / (12 mu L)`` (the cubic law).

The scheme's own error for it is known exactly: with ``N`` cells across, the
interior central differences of the parabola are exact and the wall flux
``mu u_1 / (h/2)`` carries the whole wall shear ``G w / 2`` (``G = dp/L``), so
every cell value sits ``G h^2 / (8 mu)`` above the parabola; the midpoint sum of
the parabola itself lies ``G w h^2 / (24 mu)`` above its integral. Together
``Q_h / Q - 1 = 12 (1/8 + 1/24) / N^2 = 2 / N^2``: second order, 2.0 % at N = 10.
"""

from __future__ import annotations

import numpy as np

from ..verify import Check, run_cases
from .blocks import junction_mesh, slot_mesh
from .solver import FluidSolver

__all__ = ["FLUID_CASES", "run_fluid_cases", "poiseuille_flow_rate", "junction_split", "startup_flow_rate"]

MU = 1e-3     # Pa s (water)
RHO = 1000.0  # kg/m³
W = 1e-3      # m: the slot aperture


def cubic_law(aperture: float, dp: float, height: float, length: float, mu: float) -> float:
    """Plane Poiseuille flow rate ``w^3 dp H / (12 mu L)`` [m³/s] (Boussinesq 1868; Zimmerman & Bodvarsson 1996)."""
    return aperture**3 * dp * height / (12.0 * mu * length)


def poiseuille_flow_rate(n_across: int, *, aperture: float = W, dp: float = 1.0, tol: float = 1e-9):
    """Steady SIMPLEC flow through a slot ``aperture`` wide, 4 cells long, one cell high (symmetry planes).

    Returns ``(Q_measured / Q_cubic_law, continuity residual)``.
    """
    h = aperture / n_across
    length = 4 * h
    mesh = slot_mesh(length, aperture, n_across, n_along=4)
    s = FluidSolver(mesh, RHO, MU, inlet_pressure=dp, outlet_pressure=0.0)
    r = s.solve_steady(tol=tol, max_iterations=20000)
    if not r.converged:
        raise RuntimeError(f"Poiseuille N = {n_across}: SIMPLEC did not converge ({r})")
    q = s.flow_rates()["outlet_main"]
    return q / cubic_law(aperture, dp, h, length, MU), r.continuity


def poiseuille_convergence(ns=(4, 8, 16)) -> tuple:
    """Least-squares slope of log |Q error| against log N, and the errors."""
    err = np.array([poiseuille_flow_rate(n)[0] - 1.0 for n in ns])
    slope = -np.polyfit(np.log(ns), np.log(np.abs(err)), 1)[0]
    return float(slope), err


def cubic_law_ratios(apertures=(0.8e-3, 1.2e-3, 1.6e-3), cell: float = 0.08e-3) -> np.ndarray:
    """``Q / (w^3 dp H / 12 mu L)`` for each aperture at a fixed absolute cell size ``cell`` [m]."""
    return np.array([poiseuille_flow_rate(int(round(w / cell)), aperture=w)[0] for w in apertures])


def junction_split(n_across: int = 4, *, lengths=(15.0, 40.0, 30.0, 20.0)):
    """X-junction of equal plane slots at Re << 1: outlet shares measured and from a cubic-law network.

    ``lengths`` (in apertures): inlet to junction centre, then main, branch 1 and branch 2 outlets
    measured from the junction centre (the crossing of the centre lines). All outlets sit at the
    same pressure, so each takes ``Q_i / Q = (1/L_i) / sum_j (1/L_j)`` (equal apertures: equal
    ``w^3``). Returns ``(measured (3,), predicted (3,), continuity, Reynolds number)``.
    """
    w = W
    l_in, l_main, l_b1, l_b2 = (x * w for x in lengths)
    mesh = junction_mesh(w, n_across, l_in + l_main, l_in, l_b1 - w / 2, l_b2 - w / 2)
    q_in = 1e-11  # m³/s per cell height: Re = 0.04
    s = FluidSolver(mesh, RHO, MU, inlet_flow_rate=q_in)
    r = s.solve_steady(tol=1e-10, max_iterations=20000)
    if not r.converged:
        raise RuntimeError(f"junction: SIMPLEC did not converge ({r})")
    q = s.flow_rates()
    measured = np.array([q["outlet_main"], q["outlet_branch_1"], q["outlet_branch_2"]]) / q_in
    g = 1.0 / np.array([l_main, l_b1, l_b2])
    height = w / n_across
    re = RHO * (q_in / height) / MU  # Re = rho U w / mu with U = Q / (w H)
    return measured, g / g.sum(), r.continuity, re


def startup_flow_rate(t_over_tau: float = 0.1, *, n_across: int = 16, steps: int = 100, mu: float = 0.1):
    """Plane Poiseuille flow started from rest by a pressure step; PISO flow rate against the series.

    ``Q(t) / Q_inf = 1 - (96 / pi^4) sum_{n odd} exp(-n^2 pi^2 t / tau) / n^4`` with
    ``tau = rho w^2 / mu`` (Bird, Stewart & Lightfoot 2002, ex. 4.1-3, transcribed to a slot).
    Returns ``(Q_PISO / Q_series, max continuity residual over the steps)``; ``Q_inf`` is the
    scheme's own steady value ``(1 + 2/N^2)`` times the cubic law so that only the time error shows.
    """
    w = W
    tau = RHO * w**2 / mu
    h = w / n_across
    mesh = slot_mesh(4 * h, w, n_across, n_along=4)
    s = FluidSolver(mesh, RHO, mu, inlet_pressure=1.0, outlet_pressure=0.0)
    dt = t_over_tau * tau / steps
    cont = 0.0
    for _ in range(steps):
        cont = max(cont, s.step(dt).continuity)
    n = np.arange(1, 400, 2)
    series = 1.0 - 96.0 / np.pi**4 * np.sum(np.exp(-n**2 * np.pi**2 * t_over_tau) / n**4)
    q_inf = cubic_law(w, 1.0, h, 4 * h, mu) * (1.0 + 2.0 / n_across**2)
    return s.flow_rates()["outlet_main"] / (q_inf * series), cont


def _poiseuille_n10() -> Check:
    """Q / cubic law at N = 10 against the scheme's exact discrete value 1 + 2/N^2 = 1.02 (to 1e-9).

    The issue asks for 'within 2 %' at N = 10: the scheme's error is exactly 2.0 %, so that band
    is met with zero margin and a check against it would pass or fail on the last bits of
    rounding; the discrete value is the sharper test of an installation.
    """
    ratio, _ = poiseuille_flow_rate(10)
    return Check("poiseuille_n10", ratio, 1.0 + 2.0 / 10**2, 1e-9,
                 note="Q / cubic law, 10 cells across; exact discrete value 1 + 2/N^2 (2.0 % above the cubic law)")


def _poiseuille_slope() -> Check:
    slope, err = poiseuille_convergence()
    return Check("poiseuille_order", slope, 2.0, 0.2, absolute=True,
                 note="errors " + ", ".join(f"{e:.4g}" for e in err) + " at N = 4, 8, 16")


def _cubic_law(k: int):
    def case() -> Check:
        apertures = (0.8e-3, 1.2e-3, 1.6e-3)
        ratio = cubic_law_ratios((apertures[k],))[0]
        return Check(f"cubic_law_w{apertures[k] * 1e3:.1f}mm", float(ratio), 1.0, 0.03, note="cell 0.08 mm")
    return case


def _continuity() -> Check:
    """Largest relative continuity residual over 20 PISO steps of a starting X-junction flow."""
    w = W
    mesh = junction_mesh(w, 4, 30 * w, 10 * w, 10 * w - w / 2, 6 * w - w / 2)
    s = FluidSolver(mesh, RHO, MU, inlet_velocity=0.05)
    worst = 0.0
    for _ in range(20):
        worst = max(worst, s.step(2e-3).continuity)
    return Check("continuity_piso", worst, 0.0, 1e-8, absolute=True, note="max over 20 steps")


def _junction(k: int):
    names = ("outlet_main", "outlet_branch_1", "outlet_branch_2")

    def case() -> Check:
        measured, predicted, _, re = junction_split()
        return Check(f"junction_{names[k]}", float(measured[k]), float(predicted[k]), 0.03,
                     note=f"share of the inflow, Re = {re:.2g}")
    return case


def _startup() -> Check:
    ratio, _ = startup_flow_rate()
    return Check("startup_t0.1tau", ratio, 1.0, 0.02, note="PISO Q(t) / series, 100 steps")


FLUID_CASES = {
    "poiseuille_n10": _poiseuille_n10,
    "poiseuille_order": _poiseuille_slope,
    "cubic_law_w0.8mm": _cubic_law(0),
    "cubic_law_w1.2mm": _cubic_law(1),
    "cubic_law_w1.6mm": _cubic_law(2),
    "continuity_piso": _continuity,
    "junction_outlet_main": _junction(0),
    "junction_outlet_branch_1": _junction(1),
    "junction_outlet_branch_2": _junction(2),
    "startup_t0.1tau": _startup,
}


def run_fluid_cases(names=None) -> list[Check]:
    """Run the named fluid cases (all by default)."""
    return run_cases(FLUID_CASES, names)
