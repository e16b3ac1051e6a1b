"""``dem_steps_per_fluid_step = "auto"``: the fluid step chosen from the Courant number and the drag's relaxation."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from transport.cli import _geometry
from transport.dem.insertion import random_fill
from transport.runconfig import load_config
from transport.runner import build_simulation, run
from transport.substeps import COURANT, FLUID_RELAXATION, RELAXATION, auto_sub_steps

CONFIG = Path(__file__).parent / "data" / "tiny_run.toml"


def test_each_limit_binds_when_it_is_the_shortest():
    dt = 1e-6
    # Courant 0.5 at 1000 /s: 0.5 ms = 500 steps; grains 0.1 x 10 ms = 1 ms; fluid 0.5 x 4 ms = 2 ms
    assert auto_sub_steps(dt, courant_rate=1000.0, grain_time=10e-3, fluid_time=4e-3, cap=10**6) == (500, "courant")
    assert auto_sub_steps(dt, courant_rate=100.0, grain_time=2e-3, fluid_time=4e-3, cap=10**6) == (200, "grains")
    assert auto_sub_steps(dt, courant_rate=100.0, grain_time=1.0, fluid_time=1e-3, cap=10**6) == (500, "fluid")
    assert auto_sub_steps(dt, courant_rate=0.0, grain_time=math.inf, cap=77) == (77, "cap")  # nothing else limits
    # whole DEM steps, rounded down, and at least one
    assert auto_sub_steps(dt, courant_rate=COURANT / 2.9e-6, grain_time=1.0, cap=100).n == 2
    assert auto_sub_steps(dt, courant_rate=1e9, grain_time=1.0, cap=100) == (1, "courant")
    # an exact multiple is kept, not lost to rounding: 0.5 / (0.5 / 3e-6) / 1e-6 = 3
    assert auto_sub_steps(dt, courant_rate=COURANT / 3e-6, grain_time=1.0, cap=100).n == 3


@pytest.mark.parametrize("kw, match", [(dict(dt_dem=0.0), "dt_dem"), (dict(courant_rate=-1.0), "courant_rate"),
                                       (dict(grain_time=0.0), "grain_time"), (dict(fluid_time=-1.0), "fluid_time"),
                                       (dict(cap=0), "cap"), (dict(courant_rate=float("nan")), "courant_rate")])
def test_bad_arguments_are_named(kw, match):
    args = dict(dt_dem=1e-6, courant_rate=1.0, grain_time=1.0, fluid_time=1.0, cap=10) | kw
    with pytest.raises(ValueError, match=match):
        auto_sub_steps(args.pop("dt_dem"), **args)


@pytest.fixture(scope="module")
def auto_config(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("auto")
    text = CONFIG.read_text().replace("dem_steps_per_fluid_step = 10", 'dem_steps_per_fluid_step = "auto"')
    path = tmp / "auto.toml"
    path.write_text(text)
    cfg = load_config(path)
    return cfg, _geometry(cfg)


def test_config_takes_auto_and_names_a_bad_value(tmp_path):
    for value, ok in (('"auto"', True), ("25", True), ('"fast"', False), ("0", False), ("2.5", False)):
        path = tmp_path / "c.toml"
        path.write_text(CONFIG.read_text().replace("dem_steps_per_fluid_step = 10",
                                                   f"dem_steps_per_fluid_step = {value}"))
        if ok:
            assert load_config(path).run.dem_steps_per_fluid_step == (value.strip('"') if '"' in value else int(value))
        else:
            with pytest.raises(ValueError, match="dem_steps_per_fluid_step"):
                load_config(path)


def test_the_chosen_step_is_the_longest_its_limits_allow(auto_config):
    """Grains in the tiny run's gap flow: after couple(), the choice is the largest whole number of DEM steps
    whose fluid step keeps the Courant number <= 0.5 and the step <= 0.1 of the fastest grain's m / K."""
    cfg, geo = auto_config
    sim = build_simulation(cfg, geo)
    n, r = 40, 0.3e-3
    pos = random_fill([2e-3, -0.65e-3, 2e-3], [12e-3, 0.65e-3, 8e-3], np.full(n, r), rng=np.random.default_rng(3))
    sim.dem.insert_spheres(pos, np.zeros((n, 3)), np.zeros((n, 3)), np.full(n, r))
    for _ in range(12):  # the steps grow at most 2x a step from 1 (GROWTH): past it after these
        sim.step()
    sim.couple()
    choice = sim.sub_steps()
    dt = sim.dem.dt
    rate = sim.fluid.courant_rate()
    k = sim._held["k"]
    tau = float(np.min(sim.dem.mass / k))
    bounds = {"courant": COURANT / rate, "grains": RELAXATION * tau,
              "fluid": FLUID_RELAXATION * sim.fluid.drag_relaxation_time(sim._held["loc"], k, sim.rho_f)}
    assert choice.limit == min(bounds, key=bounds.get)
    assert choice.n * dt <= bounds[choice.limit] < (choice.n + 1) * dt
    assert 1 < choice.n < sim.max_sub
    # capped by what is left of the run, and by twice the last step
    assert sim.sub_steps(until=sim.time + 3.4 * dt) == (3, "cap")
    sim.n_sub = 2
    assert sim.sub_steps() == (4, "cap")


def test_auto_run_ends_on_its_duration_resumes_identically_and_logs_its_steps(auto_config, tmp_path):
    cfg, geo = auto_config
    full = run(cfg, geo, tmp_path / "full", progress=False)
    with open(tmp_path / "full" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    dt = full["dt_dem_s"]
    assert float(rows[-1]["time_s"]) == pytest.approx(cfg.run.duration, abs=0.5 * dt)  # to the DEM step
    cap = int(min(cfg.outputs.timeseries, cfg.outputs.snapshots, cfg.outputs.checkpoints) / dt)
    n = [int(r["sub_steps"]) for r in rows]
    assert all(1 <= k <= cap for k in n)
    assert {r["sub_step_limit"] for r in rows} <= {"courant", "grains", "fluid", "cap"}
    assert max(n) > 10  # longer fluid steps than the fixed 10 here
    run(cfg, geo, tmp_path / "cut", progress=False, duration=0.002)  # stopped after the 1.5 ms checkpoint
    assert run(cfg, geo, tmp_path / "cut", progress=False, resume=True) == full
    with open(tmp_path / "cut" / "timeseries.csv") as f:
        assert list(csv.DictReader(f)) == rows


def test_the_explicit_drag_relaxation_time_of_the_gap_cells(auto_config):
    """``rho_f alpha V / sum K`` of the cells that hold grains: two grains in one cell, one in another."""
    cfg, geo = auto_config
    f = build_simulation(cfg, geo).fluid
    centre = f.flow.mesh.centre
    loc = f.locate(centre[[0, 0, 5]])
    assert loc.cell.tolist() == [0, 0, 5]
    alpha = np.full(f.n_cells, 0.8)
    f.set_void_fraction(alpha)
    k = np.array([1e-4, 2e-4, 5e-5])
    rho = 998.2
    expected = min(rho * 0.8 * f.cell_volume[0] / 3e-4, rho * 0.8 * f.cell_volume[5] / 5e-5)
    assert f.drag_relaxation_time(loc, k, rho) == pytest.approx(expected, rel=1e-12)
    assert f.drag_relaxation_time(loc, np.zeros(3), rho) == math.inf


def test_clumps_bound_the_step_by_their_body_mass(tmp_path):
    """With clumps the run takes the general path: the grains' bound is ``m / K`` of each grain, a clump's body
    mass against its volume-equivalent sphere's drag (``DEM.grains``' order, as ``couple()`` builds ``K``)."""
    text = CONFIG.read_text().replace("dem_steps_per_fluid_step = 10", 'dem_steps_per_fluid_step = "auto"')
    text = text.replace('shapes = ["S3"]', 'shapes = ["S1", "S3"]\nshape_fractions = [0.5, 0.5]')
    path = tmp_path / "clumps.toml"
    path.write_text(text)
    cfg = load_config(path)
    sim = build_simulation(cfg, _geometry(cfg))
    while len(sim.dem.bmass) == 0 or np.sum(sim.dem.body < 0) == 0:
        sim.step()
    sim.couple()
    assert not sim._fused()
    tau = float(np.min(sim.dem.grains()["mass"] / sim._held["k"]))
    choice = sim.sub_steps()
    assert choice.limit == "grains"  # (139 DEM steps here, with one clump in)
    assert choice.n * sim.dem.dt <= RELAXATION * tau < (choice.n + 1) * sim.dem.dt
