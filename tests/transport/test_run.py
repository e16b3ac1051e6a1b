"""``transport run`` end to end on a tiny fracture: ledger, determinism, resume, CLI errors."""

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from transport.cli import _geometry, main
from transport.runconfig import load_config
from transport.runner import build_simulation, run

CONFIG = Path(__file__).parent / "data" / "tiny_run.toml"


@pytest.fixture(scope="module")
def setup():
    cfg = load_config(CONFIG)
    return cfg, _geometry(cfg)


def rows(folder):
    with open(folder / "timeseries.csv") as f:
        return list(csv.DictReader(f))


def test_run_keeps_the_ledger_and_is_deterministic(setup, tmp_path):
    cfg, geo = setup
    a = run(cfg, geo, tmp_path / "a", progress=False)
    b = run(cfg, geo, tmp_path / "b", progress=False)
    assert a == b  # same config and seed: identical metrics
    assert a["ledger"]["inserted"] > 0
    for r in rows(tmp_path / "a"):  # inserted = present + exited, in every row
        exited = sum(int(v) for k, v in r.items() if k.startswith("exited_"))
        assert int(r["injected"]) == int(r["present"]) + exited
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["bed_profiles.png", "checkpoint", "config.toml",
                                                                  "deposition.csv", "deposition_map.png",
                                                                  "metrics.json", "snapshots", "timeseries.csv"]
    # the clean-fluid inflow is the configured rate (inlet velocity x inlet area) before grains arrive
    q_in = -float(rows(tmp_path / "a")[0]["flow_inlet_m3s"])
    assert q_in == pytest.approx(cfg.clean_rate, rel=1e-9)


def test_resumed_run_ends_identical_to_the_uninterrupted_one(setup, tmp_path):
    cfg, geo = setup
    full = run(cfg, geo, tmp_path / "full", progress=False)
    run(cfg, geo, tmp_path / "cut", progress=False, duration=0.002)  # stopped after the 1.5 ms checkpoint
    resumed = run(cfg, geo, tmp_path / "cut", progress=False, resume=True)
    assert resumed == full
    assert rows(tmp_path / "cut") == rows(tmp_path / "full")


@pytest.mark.parametrize("offset", [0.3, -0.3])
def test_a_snapshot_due_at_the_end_is_written(setup, tmp_path, offset):
    """The run stops on the step nearest its duration, which may lie a fraction of a step before it: the
    snapshot due at the end is written all the same, once (snapshots every half of the run: three)."""
    cfg, geo = setup
    dt = build_simulation(cfg, geo).dt
    end = (12 + offset) * dt  # 12 steps either way; the last ends 0.3 dt short of `end`, or 0.3 dt past it
    cfg = dataclasses.replace(cfg, outputs=dataclasses.replace(cfg.outputs, snapshots=end / 2))
    run(cfg, geo, tmp_path / "r", progress=False, duration=end)
    tags = sorted(int(p.stem.split("_")[1]) for p in (tmp_path / "r" / "snapshots").glob("grains_*.vtu"))
    assert tags == [1, 7 if offset > 0 else 6, 12]  # the middle one at the first step past end / 2
    with open(tmp_path / "r" / "deposition.csv") as f:
        assert len(list(csv.DictReader(f))) == 3  # one row a snapshot, the last also the end's


def test_existing_run_folder_is_not_overwritten(setup, tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["run", str(CONFIG), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists and is not empty" in err and err.count("\n") == 1
    assert (out / "keep.txt").exists()
    assert main(["run", str(CONFIG), "-o", str(tmp_path / "none"), "--resume"]) == 2
    assert main(["run", str(CONFIG), "-o", str(tmp_path / "t0"), "--threads", "0"]) == 2
    assert "--threads 0 must be >= 1" in capsys.readouterr().err
    assert not (tmp_path / "t0").exists()


def test_shaped_grains_enter_as_clumps(tmp_path):
    text = CONFIG.read_text().replace('shapes = ["S3"]', 'shapes = ["S1", "S2", "S3"]\nshape_fractions = [0.4, 0.3, 0.3]')
    path = tmp_path / "shaped.toml"
    path.write_text(text)
    cfg = load_config(path)
    from transport.runner import build_simulation

    sim = build_simulation(cfg, _geometry(cfg))
    for _ in range(150):
        sim.step()
    d = sim.dem
    assert len(d.bmass) > 0 and np.sum(d.body < 0) > 0  # both clumps and spheres went in
    assert d.ledger.inserted == d.n_grains + d.ledger.n_removed
    assert np.all(d.bvel[:, 0] > 0.1)  # carried by the flow (0.3 m/s mean inlet speed)


def test_run_killed_with_sigkill_resumes_to_the_same_metrics(setup, tmp_path):
    # the process is killed (SIGKILL) once its first checkpoint exists; wherever it stood, resuming
    # from the checkpoint folder it left must end exactly as the uninterrupted run
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    cfg, geo = setup
    full = run(cfg, geo, tmp_path / "full", progress=False)
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[2]))
    proc = subprocess.Popen([sys.executable, "-m", "transport.cli", "run", str(CONFIG), "-o", str(out), "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not (out / "checkpoint" / "latest.json").exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (out / "checkpoint" / "latest.json").exists()
    assert main(["run", str(CONFIG), "-o", str(out), "--resume", "--quiet"]) == 0
    assert json.loads((out / "metrics.json").read_text()) == json.loads(json.dumps(full))


def test_volume_fluid_model_runs_conserves_mass_and_resumes(tmp_path):
    # fluid.model = "volume": the 3-D solver on a tetrahedral mesh of the same fracture
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\nmodel = "volume"')
    path = tmp_path / "volume.toml"
    path.write_text(text)
    cfg = load_config(path)
    geo = _geometry(cfg)
    full = run(cfg, geo, tmp_path / "full", progress=False)
    last = rows(tmp_path / "full")[-1]
    flows = {k: float(v) for k, v in last.items() if k.startswith("flow_")}
    assert -flows["flow_inlet_m3s"] == pytest.approx(cfg.clean_rate, rel=0.05)  # grains displace a little fluid
    assert abs(sum(flows.values())) < 1e-8 * cfg.clean_rate  # continuity of the PISO step
    run(cfg, geo, tmp_path / "cut", progress=False, duration=0.002)
    assert run(cfg, geo, tmp_path / "cut", progress=False, resume=True) == full
    # the kernel spreads each grain's volume and force without losing any
    from transport.runner import build_simulation

    fluid = build_simulation(cfg, geo).fluid
    rng = np.random.default_rng(0)
    pos = fluid.solver.mesh.cell_centre[rng.integers(0, fluid.n_cells, 50)]
    loc = fluid.locate(pos)
    vals = rng.normal(size=(50, 3))
    assert np.allclose(fluid.spread(loc, vals).sum(axis=0), vals.sum(axis=0), rtol=1e-12, atol=1e-12)


def test_volume_fluid_model_on_the_layered_mesh(tmp_path):
    # geometry.fracture.mesh = "layered": prisms across both gaps, hexahedra in the junction
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\nmodel = "volume"')
    text = text.replace('mesh = "tet"', 'mesh = "layered"\nlayers = 3')
    path = tmp_path / "layered.toml"
    path.write_text(text)
    cfg = load_config(path)
    geo = _geometry(cfg)
    counts = geo.fv_mesh.quality().cell_counts
    assert counts["hexahedron"] == 3 * 3 * 5  # 3 x 3 per row of the 2 mm wall grid, 5 rows
    assert counts["wedge"] > 0
    run(cfg, geo, tmp_path / "out", progress=False, duration=0.001)
    flows = {k: float(v) for k, v in rows(tmp_path / "out")[-1].items() if k.startswith("flow_")}
    assert -flows["flow_inlet_m3s"] == pytest.approx(cfg.clean_rate, rel=0.05)
    assert abs(sum(flows.values())) < 1e-8 * cfg.clean_rate  # continuity of the PISO step


def test_same_metrics_at_one_and_two_threads(setup, tmp_path, monkeypatch, at_one_and_two_threads):
    # the DEM kernels parallel even for this tiny run (SERIAL_BELOW = 0); one writer per slot makes
    # the result independent of the thread count
    import transport.dem.engine as engine

    cfg, geo = setup
    monkeypatch.setattr(engine, "SERIAL_BELOW", 0)
    dirs = iter(("t1", "t2"))
    out = at_one_and_two_threads(lambda: run(cfg, geo, tmp_path / next(dirs), progress=False, duration=0.002))
    assert out[0] == out[1]
