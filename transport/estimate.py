"""What a run will cost before it runs: grains, sphere elements, dt, steps, particle-steps, time."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .config import rayleigh_time, recommended_dt
from .injection import check_inlet_loading

if TYPE_CHECKING:  # pragma: no cover
    from .runconfig import RunConfig

__all__ = ["THROUGHPUT", "DryRun", "dry_run", "min_rayleigh_time"]

THROUGHPUT = 9e6  # sphere-steps per second: the DEM's measured speed on 2 cores (DESIGN.md, 8.5e6), rounded


@functools.lru_cache(maxsize=64)
def _elements(shape: str, diameter: float):
    """Sphere elements of a built-in grain: their count and the smallest radius [m] (S3: one sphere of
    radius d/2; S1, S2: the clump template of :mod:`transport.dem.clumps`)."""
    if shape == "S3":
        return 1, diameter / 2
    from .dem.clumps import builtin_template

    t = builtin_template(shape, diameter)
    return len(t.radii), float(np.min(t.radii))


def min_rayleigh_time(cfg: RunConfig) -> float:
    """Rayleigh time [s] of the smallest sphere element of any grain the run injects."""
    r = min(_elements(s, d)[1] for st in cfg.injection.stages for d in st.diameters for s in st.shapes)
    return rayleigh_time(r, cfg.particles.material)


@dataclass(frozen=True)
class DryRun:
    """What a run will cost, before it runs.

    ``n_grains``: expected grains injected (loading x clean volume / mean grain
    mass, per stage); ``n_spheres``: their sphere elements; ``dt`` [s] and where it
    comes from; ``rayleigh_time`` [s] of the smallest element; ``n_steps``;
    ``particle_steps``: sphere-steps if no grain left the domain (an upper
    bound: the integral of the spheres present over the steps); ``run_time`` [s]
    at ``throughput`` sphere-steps/s (DEM only); ``cell_steps`` (fluid cells x
    fluid steps) when ``n_cells`` is given (None with ``dem_steps_per_fluid_step =
    "auto"``: the run chooses them as it goes); ``inlet_volume_fraction`` of the
    first stage's slurry.
    """

    n_grains: float
    n_spheres: float
    dt: float
    dt_source: str
    rayleigh_time: float
    n_steps: int
    particle_steps: float
    throughput: float
    run_time: float
    n_cells: int | None
    cell_steps: float | None
    clean_rate: float
    inlet_volume_fraction: float

    def lines(self) -> list[str]:
        out = [
            f"grains injected      {self.n_grains:.4g} ({self.n_spheres:.4g} sphere elements)",
            f"clean-fluid rate     {self.clean_rate:.4g} m³/s; inlet solids fraction {self.inlet_volume_fraction:.4g}",
            f"dt                   {self.dt:.4g} s ({self.dt_source}; Rayleigh time {self.rayleigh_time:.4g} s)",
            f"steps                {self.n_steps}",
            f"particle-steps       {self.particle_steps:.4g} (upper bound: no grain leaves)",
            f"estimated DEM time   {self.run_time:.4g} s at {self.throughput:.3g} particle-steps/s "
            "(fluid not included)",
        ]
        if self.cell_steps is not None:
            out.append(f"fluid                {self.n_cells} cells, {self.cell_steps:.4g} cell-steps")
        return out


def dry_run(cfg: RunConfig, *, throughput: float = THROUGHPUT, n_cells: int | None = None) -> DryRun:
    """Estimate particle count, dt, particle-steps and run time of ``cfg`` (see :class:`DryRun`)."""
    if not (throughput > 0):
        raise ValueError(f"throughput = {throughput!r} must be > 0 [particle-steps/s]")
    rho = cfg.particles.density
    q = cfg.clean_rate
    T = cfg.run.duration
    # the injection timeline at a constant clean rate: grains and spheres injected by each breakpoint
    t_b, n_b, s_b = [0.0], [0.0], [0.0]
    t = 0.0
    r_min = np.inf
    for st in cfg.injection.stages:
        if st.duration is not None:
            length = st.duration
        elif st.clean_volume is not None:
            length = st.clean_volume / q if q > 0 else np.inf
        else:
            length = np.inf
        end = min(t + length, T)
        probs = st.class_number_probabilities(rho)  # (sizes, shapes)
        per_grain_spheres = 0.0
        for i, d in enumerate(st.diameters):
            for j, s in enumerate(st.shapes):
                n_el, r_el = _elements(s, d)
                per_grain_spheres += probs[i, j] * n_el
                r_min = min(r_min, r_el)
        grains = st.loading * q * max(end - t, 0.0) / st.mean_grain_mass(rho)
        t_b.append(end)
        n_b.append(n_b[-1] + grains)
        s_b.append(s_b[-1] + grains * per_grain_spheres)
        t = end
        if t >= T:
            break
    if t < T:  # clean fluid after the last stage
        t_b.append(T)
        n_b.append(n_b[-1])
        s_b.append(s_b[-1])
    t_r = rayleigh_time(r_min, cfg.particles.material)
    if cfg.run.dt is None:
        dt = recommended_dt(r_min, cfg.particles.material, cfg.run.max_impact_speed)
        source = (f"automatic: min(0.2 Rayleigh time, 0.05 Hertz time at {cfg.run.max_impact_speed:g} m/s) "
                  f"of the smallest element, r = {r_min:.4g} m")
    else:
        dt, source = cfg.run.dt, "given in run.dt"
    n_steps = int(math.ceil(T / dt))
    # spheres present grow piecewise linearly: the trapezoid rule integrates them exactly
    sphere_seconds = float(np.sum(0.5 * (np.array(s_b[1:]) + np.array(s_b[:-1])) * np.diff(t_b)))
    particle_steps = sphere_seconds / dt
    cell_steps = None
    if n_cells is not None and cfg.run.dem_steps_per_fluid_step != "auto":  # "auto": chosen as the run goes
        cell_steps = float(n_cells) * math.ceil(n_steps / cfg.run.dem_steps_per_fluid_step)
    phi = check_inlet_loading(cfg.injection.stages[0].loading, rho,
                              max_volume_fraction=cfg.injection.max_inlet_volume_fraction)
    return DryRun(n_b[-1], s_b[-1], dt, source, t_r, n_steps, particle_steps, float(throughput),
                  particle_steps / throughput, n_cells, cell_steps, q, phi)

