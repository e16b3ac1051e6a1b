"""How many DEM steps one fluid step holds, when the run chooses it (``[run] dem_steps_per_fluid_step = "auto"``).

A fluid step of ``n`` DEM steps lasts ``dt_f = n dt_DEM``. Three rates bound it, each taken afresh before every
fluid step from the state the run is in (so a resumed run makes the same choices):

- **the flow's Courant number** ``Co = dt_f sum_f |m_f| / (2 rho alpha V)`` (the largest cell's; the gap model's
  advective one): ``Co <= COURANT = 0.5``, the CFL limit seed 004 keeps "to obtain accurate results on the
  fluid velocity and pressure field" (its §3, after Mondal et al. 2016; 004 couples every 100 DEM steps, 003
  every 10). The fluid solvers still refuse a step past their own limits (``FluidSolver.max_courant``, 5;
  ``GapFlow``, 1).
- **the grains' drag relaxation**: the run holds each grain's drag ``K_p (u_f - u_p)`` fixed over the DEM
  sub-steps (``Simulation.apply_fluid_forces``), an explicit step of ``du_p/dt = (u_f - u_p) / tau_p``,
  ``tau_p = m_p / K_p``: stable for ``dt_f < 2 tau_p``, and the held drag lags by ``dt_f / 2``, an error of the
  transient of at most ``dt_f / (2 e tau_p)`` of the terminal velocity (docs/physics.md, "How the drag update
  limits accuracy": 1.84 % modelled, 1.92 % measured at ``dt_f = tau_p / 10``,
  ``test_update_interval_limits_the_transient``). ``dt_f <= RELAXATION min_p tau_p`` keeps it under 2 %.
  (Stokes' ``tau_p = rho_p d² / (18 mu)`` is 10.6 ms for a 0.6 mm quartz grain in 5 cP; Di Felice's drag at the
  grains' slip, and its ``alpha^-beta`` in a bed, shorten it: 1.3 ms for the 0.4 mm grains of the 20k benchmark,
  docs/performance.md.) A terminal velocity carries no
  error: there the held drag is exact.
- **the fluid's drag relaxation, where the fluid takes the drag explicitly** (the gap model's ``gap_drag =
  "explicit"``): ``du/dt = -(u - u_p) / tau_f``, ``tau_f = rho_f alpha V / sum_p K_p`` of each cell;
  ``dt_f <= FLUID_RELAXATION min_c tau_f``. Where the drag is implicit (the volume model, ``gap_drag =
  "implicit"``) it sets no limit.

``dt_f`` is then rounded down to whole DEM steps, at least 1 and at most ``cap`` (``GROWTH`` times the last
step's, the run's shortest output interval, and what is left of the run: ``Simulation.sub_steps``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["COURANT", "RELAXATION", "FLUID_RELAXATION", "GROWTH", "SubSteps", "auto_sub_steps"]

COURANT = 0.5
"""The largest Courant number a chosen fluid step may reach [-]."""

RELAXATION = 0.1
"""The chosen fluid step as a fraction of the fastest grain's drag relaxation time ``m_p / K_p``."""

GROWTH = 2
"""A chosen fluid step holds at most this many times the last one's DEM steps (a flow started from rest, with
no Courant number yet, is not taken in one step as long as an output interval)."""

FLUID_RELAXATION = 0.5
"""The chosen fluid step as a fraction of the fastest cell's explicit drag relaxation time ``rho_f alpha V / sum K``."""


class SubSteps(NamedTuple):
    """One choice: ``n`` DEM steps per fluid step, and ``limit``, what bound it: ``"courant"``, ``"grains"``
    (their drag relaxation), ``"fluid"`` (the explicit drag's), ``"cap"`` (the outputs or the run's end)."""

    n: int
    limit: str


def auto_sub_steps(dt_dem: float, *, courant_rate: float, grain_time: float, fluid_time: float = math.inf,
                   cap: int) -> SubSteps:
    """The DEM steps of the next fluid step (module docstring).

    Parameters
    ----------
    dt_dem : float [s], > 0, the DEM step
    courant_rate : float [1/s], >= 0, the Courant number per second of step of the current flow (0: at rest)
    grain_time : float [s], > 0, the shortest drag relaxation time ``m_p / K_p`` of the grains (inf: none)
    fluid_time : float [s], > 0, the shortest explicit drag relaxation time of the cells (inf: none, or implicit)
    cap : int >= 1, the most DEM steps the fluid step may hold
    """
    if not (math.isfinite(dt_dem) and dt_dem > 0):
        raise ValueError(f"dt_dem = {dt_dem!r} must be a finite number > 0 [s]")
    if not courant_rate >= 0:
        raise ValueError(f"courant_rate = {courant_rate!r} must be >= 0 [1/s]")
    for name, value in (("grain_time", grain_time), ("fluid_time", fluid_time)):
        if not value > 0:
            raise ValueError(f"{name} = {value!r} must be > 0 [s] (inf where nothing limits)")
    if int(cap) != cap or cap < 1:
        raise ValueError(f"cap = {cap!r} must be an integer >= 1")
    bounds = {"courant": COURANT / courant_rate if courant_rate > 0 else math.inf,
              "grains": RELAXATION * grain_time, "fluid": FLUID_RELAXATION * fluid_time}
    limit = min(bounds, key=bounds.get)
    steps = bounds[limit] / dt_dem
    if steps >= cap:
        return SubSteps(int(cap), "cap")
    return SubSteps(max(1, int(math.floor(steps * (1 + 1e-12)))), limit)
