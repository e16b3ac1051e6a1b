"""``transport run``: a validated config + the geometry's arrays -> a run folder.

The run folder holds ``config.toml`` (a copy), ``timeseries.csv``, ``snapshots/``
(grains ``.vtu`` and the fluid on the mid-surfaces ``.vtu``, at the first step at or past each multiple of
``outputs.snapshots``, and at the last step when a multiple lies within half a step of it), ``checkpoint/``
(the latest, written atomically file by file; ``--resume`` continues from it)
and, at the end, ``metrics.json`` and ``bed_profiles.png``. The geometry comes in
as arrays (``transport.cli`` builds it with roughfrac at the edge).
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import rayleigh_time, recommended_dt
from .dem import DEM, TriangleWalls
from .dem.insertion import FaceInserter
from .gap.flow import GapFlow, Pressure, Velocity
from .gap.mesh import GapMesh
from .injection import Injector
from .io.atomic import write_atomic
from .io.table import write_csv
from .io.vtk import write_particles_vtu
from .metrics import deposition
from .runconfig import KERNEL_DIAMETERS, RunConfig
from .simulation import Domain, Every, Simulation

__all__ = ["GeometryArrays", "build_simulation", "check_run_dir", "run"]


@dataclass(frozen=True)
class GeometryArrays:
    """The fracture as plain arrays: wall triangles and the mid-surface network (cells, aperture, groups)."""

    wall_vertices: np.ndarray
    wall_faces: np.ndarray
    mid_points: np.ndarray
    mid_cells: np.ndarray
    mid_aperture: np.ndarray
    mid_offset: np.ndarray
    mid_groups: dict
    fv_mesh: object = None  # transport.fluid.mesh.FVMesh, for fluid.model = "volume"


def _dt(cfg: RunConfig) -> float:
    r_min = min(cfg.diameters) / 2
    m = cfg.particles.material
    return cfg.run.dt if cfg.run.dt is not None else recommended_dt(r_min, m, cfg.run.max_impact_speed)


def build_simulation(cfg: RunConfig, geo: GeometryArrays) -> Simulation:
    """The coupled system of a config at time 0 (no grains yet)."""
    layout = cfg.layout()
    walls = TriangleWalls(geo.wall_vertices, geo.wall_faces)
    r_min = min(cfg.diameters) / 2
    r_max = max(cfg.diameters) / 2
    dt = _dt(cfg)
    material = cfg.particles.material
    dem = DEM(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), material, None, dt,
              mesh=walls, min_radius=r_min, max_radius=r_max, skin=0.5 * r_min)
    # the inlet slab: x in [0, depth], between the walls' innermost points there
    depth = 4 * r_max
    near = geo.wall_vertices[geo.wall_vertices[:, 0] <= depth + 1e-12]
    front = float(near[near[:, 1] < 0, 1].max())
    back = float(near[near[:, 1] > 0, 1].min())
    inlet = FaceInserter(origin=[0.0, front, 0.0], edge_u=[0.0, back - front, 0.0],
                         edge_v=[0.0, 0.0, layout.height], normal=[1.0, 0.0, 0.0], depth=depth)
    mesh = GapMesh.from_arrays(geo.mid_points, geo.mid_cells, geo.mid_aperture, groups=geo.mid_groups,
                               mid_offset=geo.mid_offset)
    u_in = cfg.inlet_velocity
    outlets = {name: Pressure(0.0) for name in geo.mid_groups if name.startswith("outlet")}
    # the inlet speed that carries the clean-fluid rate through the rough inlet (sum of b l over its edges)
    unit = GapFlow(mesh, mu=cfg.fluid.viscosity, rho=cfg.fluid.density, bc={"inlet": Velocity(1.0), **outlets})
    unit.solve_steady()
    u_edge = cfg.clean_rate / -unit.flow_rates()["inlet"]
    if cfg.fluid.model == "volume":
        from .fluid.solver import FluidSolver
        from .fluid_models import VolumeModel

        if geo.fv_mesh is None:
            raise ValueError("fluid.model = 'volume' needs the tetrahedral mesh of the fracture (GeometryArrays.fv_mesh)")
        # first-order upwind and 4 PISO correctors: stable on the sliver tetrahedra at rough walls (2 correctors
        # with linear upwind diverged there at the DEM-driven dt); kernel 1.5 grain diameters wide
        solver = FluidSolver(geo.fv_mesh, cfg.fluid.density, cfg.fluid.viscosity, inlet_flow_rate=cfg.clean_rate,
                             outlet_pressure=0.0, n_correctors=4, convection="upwind")
        # spread "diffusion" or the Gaussian ("cell", FluidConfig's default, is the gap model's)
        fluid = VolumeModel(solver, kernel_width=KERNEL_DIAMETERS * min(cfg.diameters),
                            spread="diffusion" if cfg.fluid.spread == "diffusion" else "gaussian",
                            kernel_width_across=cfg.fluid.kernel_width_across)
    else:
        from .fluid_models import GapModel

        width = KERNEL_DIAMETERS * min(cfg.diameters) if cfg.fluid.spread == "gaussian" else None
        fluid = GapModel(GapFlow(mesh, mu=cfg.fluid.viscosity, rho=cfg.fluid.density,
                                 bc={"inlet": Velocity(u_edge), **outlets}, closure=cfg.fluid.gap_closure,
                                 edges=cfg.fluid.gap_edges),
                         kernel_width=width, drag=cfg.fluid.gap_drag)
    injector = Injector(cfg.injection.stages, cfg.particles.density)
    # "auto": no fluid step longer than the shortest output interval, so every output still falls on its own step
    o = cfg.outputs
    max_sub = max(1, int(min(o.timeseries, o.snapshots, o.checkpoints) / dt))
    return Simulation(dem, fluid, Domain(walls, layout, inlet), injector, clean_rate=cfg.clean_rate,
                      rho_f=cfg.fluid.density, mu_f=cfg.fluid.viscosity, n_sub=cfg.run.dem_steps_per_fluid_step,
                      rng=np.random.default_rng(cfg.run.seed), inlet_speed=u_in, lift=cfg.fluid.lift,
                      pressure_force=cfg.fluid.pressure_force,
                      max_sub=max_sub if cfg.run.dem_steps_per_fluid_step == "auto" else None)


def _progress(sim: Simulation, duration: float, t_wall0: float, t_sim0: float) -> None:
    done = sim.time / duration
    rate = (sim.time - t_sim0) / max(time.perf_counter() - t_wall0, 1e-9)
    eta = max(duration - sim.time, 0.0) / rate if rate > 0 else float("inf")
    bar = "#" * int(30 * done) + "-" * (30 - int(30 * done))
    steps = f"{sim.n_sub} DEM steps/fluid step  " if sim.auto else ""  # the chosen step, as it goes
    sys.stderr.write(f"\r[{bar}] t = {sim.time:.3f}/{duration:g} s  grains {sim.dem.n_grains}  {steps}"
                     f"ETA {eta / 60:.1f} min ")
    sys.stderr.flush()


def _deposition(sim: Simulation, cfg: RunConfig):
    g = sim.dem.grains()
    return deposition(g["position"], g["velocity"], g["radius"], g["mass"], cfg.layout(),
                      bin_width=cfg.metrics.bin_width, criteria=cfg.metrics.criteria,
                      front_min_count=cfg.metrics.front_min_count, dune_window=cfg.metrics.dune_window)


def _deposition_row(sim: Simulation, cfg: RunConfig) -> dict:
    """Per segment: deposited count and mass, the bed's highest point, covered fraction, front."""
    row = {"time_s": sim.time}
    for seg in _deposition(sim, cfg).segments:
        d = seg.to_dict()
        for key in ("n_deposited", "mass_deposited_kg", "max_height_m", "covered_fraction", "front_position_m"):
            row[f"{seg.segment}_{key}"] = d[key]
    return row


def _metrics(sim: Simulation, cfg: RunConfig) -> dict:
    out = _deposition(sim, cfg).to_dict()
    out["time_s"] = sim.time
    out["ledger"] = {"inserted": int(sim.dem.ledger.inserted), "present": int(sim.dem.n_grains),
                     "exited": dict(sim.exited)}
    if sim.lift:  # how often the lift laws were used outside the ranges they were fitted on
        out["lift_out_of_range"] = {"evaluations": sim.lift_range.n, **sim.lift_range.fractions()}
    return out


def _plot(sim: Simulation, cfg: RunConfig, path: Path, rows: list) -> None:
    try:
        import matplotlib
    except ImportError:
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dep = _deposition(sim, cfg)
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for s in dep.segments:
        prof = s.profile
        axes[0].step(prof.bin_centres * 1e3, np.asarray(prof.height) * 1e3, where="mid", label=s.segment)
    axes[0].set_xlabel("distance along the segment [mm]")
    axes[0].set_ylabel("bed height [mm]")
    axes[0].legend()
    t = [r["time_s"] for r in rows]
    for key in rows[0]:
        if key.startswith("exited_") and key != "exited_inlet":
            axes[1].plot(t, [r[key] for r in rows], label=key[7:])
    axes[1].plot(t, [r["present"] for r in rows], "k--", label="in the fracture")
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("grains")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    # deposition map: every segment's plane, grains deposited (dark) and carried (light)
    lay = cfg.layout()
    coords, mask = dep.coords, dep.deposited
    fig, axes = plt.subplots(len(lay.segments), 1, figsize=(9, 2.2 * len(lay.segments)), squeeze=False)
    g = sim.dem.grains()
    for k, (ax, name) in enumerate(zip(axes[:, 0], lay.segments)):
        here = coords.segment == k
        for sel, colour, label in ((here & ~mask, "#9ecae1", "carried"), (here & mask, "#08306b", "deposited")):
            ax.scatter(coords.along[sel] * 1e3, g["position"][sel, 2] * 1e3, s=3, c=colour, label=label)
        ax.set_xlim(0, lay.segment_length(name) * 1e3)
        ax.set_ylim(0, lay.height * 1e3)
        ax.set_aspect("equal")
        ax.set_ylabel(f"{name}\nz [mm]")
    axes[-1, 0].set_xlabel("distance along the segment [mm]")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[0, 0].set_title(f"grains at t = {sim.time:.3g} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path.with_name("deposition_map.png"), dpi=110)
    plt.close(fig)


def check_run_dir(run_dir, *, resume: bool, force: bool) -> None:
    """Refuse to overwrite a run folder without ``force``, or to resume one without a checkpoint."""
    run_dir = Path(run_dir)
    if resume:
        if not (run_dir / "checkpoint" / "latest.json").exists():
            raise FileNotFoundError(f"{run_dir / 'checkpoint'} holds no checkpoint to resume from")
    elif run_dir.exists() and any(run_dir.iterdir()) and not force:
        raise FileExistsError(f"run folder {run_dir} exists and is not empty: use --force to overwrite it or "
                              "--resume to continue it")


def _snapshot(sim, cfg: RunConfig, run_dir: Path, step: int, dep_rows: list) -> None:
    """The grains' and the fluid's VTK files of step ``step`` and a row of deposition metrics (``deposition.csv``
    rewritten: readable while the run goes on)."""
    tag = f"{step:08d}"
    write_particles_vtu(run_dir / "snapshots" / f"grains_{tag}.vtu", sim.dem.state_by_id())
    sim.fluid.write_vtu(run_dir / "snapshots" / f"fluid_{tag}.vtu")
    dep_rows.append(_deposition_row(sim, cfg))
    write_csv(run_dir / "deposition.csv", dep_rows)


def run(cfg: RunConfig, geo: GeometryArrays, run_dir, *, resume: bool = False, force: bool = False,
        duration: float | None = None, progress: bool = True) -> dict:
    """Run a config into ``run_dir``; returns the final metrics."""
    run_dir = Path(run_dir)
    ck = run_dir / "checkpoint"
    check_run_dir(run_dir, resume=resume, force=force)
    if not resume and run_dir.exists() and any(run_dir.iterdir()):
        shutil.rmtree(run_dir)
    (run_dir / "snapshots").mkdir(parents=True, exist_ok=True)
    ck.mkdir(exist_ok=True)
    if cfg.source is not None and not resume:
        shutil.copyfile(cfg.source, run_dir / "config.toml")
    sim = build_simulation(cfg, geo)
    end = cfg.run.duration if duration is None else float(duration)
    rows: list = []
    dep_rows: list = []
    rows_every, snap_every, ck_every = (Every(cfg.outputs.timeseries), Every(cfg.outputs.snapshots),
                                        Every(cfg.outputs.checkpoints))
    if resume:
        meta = json.loads((ck / "latest.json").read_text())
        sim.load_checkpoint(ck / meta["folder"], cfg.particles.material, mesh=sim.domain.walls)
        rows = meta["rows"]
        dep_rows = meta["deposition_rows"]
        for trig, key in ((rows_every, "rows"), (snap_every, "snap"), (ck_every, "ck")):
            trig.next_time = meta["next"][key]
    t_wall0, t_sim0 = time.perf_counter(), sim.time
    last_shown = 0.0
    step = int(meta["step"]) if resume else 0
    while sim.steps_left(end) > 0:
        sim.step(until=end)
        step += 1
        t = sim.time
        if rows_every.due(t):
            rows.append(sim.row())
            write_csv(run_dir / "timeseries.csv", rows)  # readable while the run goes on
        if snap_every.due(t):
            _snapshot(sim, cfg, run_dir, step, dep_rows)
        if ck_every.due(t):
            # a complete new folder, then the pointer to it (atomic), then the old folders go: a run
            # killed at any moment leaves a consistent checkpoint
            folder = f"{step:010d}"
            (ck / folder).mkdir(exist_ok=True)
            sim.save_checkpoint(ck / folder)
            meta = {"folder": folder, "rows": rows, "deposition_rows": dep_rows, "step": step,
                    "next": {"rows": rows_every.next_time, "snap": snap_every.next_time, "ck": ck_every.next_time}}
            write_atomic(ck / "latest.json", lambda s: s.write(json.dumps(meta).encode()))
            for old in ck.iterdir():
                if old.is_dir() and old.name != folder:
                    shutil.rmtree(old)
        if progress and time.perf_counter() - last_shown > 1.0:  # at most once a second
            _progress(sim, end, t_wall0, t_sim0)
            last_shown = time.perf_counter()
    if progress:
        _progress(sim, end, t_wall0, t_sim0)
        sys.stderr.write("\n")
    if snap_every.next_time <= sim.time + 0.5 * sim.dt:
        # the run ends on the step nearest `end`, which may fall just short of a snapshot due at `end`
        _snapshot(sim, cfg, run_dir, step, dep_rows)
    if not rows or rows[-1]["time_s"] != sim.time:
        rows.append(sim.row())
    write_csv(run_dir / "timeseries.csv", rows)
    if not dep_rows or dep_rows[-1]["time_s"] != sim.time:
        dep_rows.append(_deposition_row(sim, cfg))
    write_csv(run_dir / "deposition.csv", dep_rows)
    metrics = _metrics(sim, cfg)
    metrics["dt_dem_s"] = sim.dem.dt
    metrics["rayleigh_time_s"] = rayleigh_time(min(cfg.diameters) / 2, cfg.particles.material)
    write_atomic(run_dir / "metrics.json", lambda s: s.write((json.dumps(metrics, indent=2) + "\n").encode()))
    _plot(sim, cfg, run_dir / "bed_profiles.png", rows)
    return metrics
