"""Fluid outputs: VTK cell fields, point sampling (cell location), flow rates, wall shear, CLI."""

import json

import numpy as np
import pytest

from transport.fluid import FluidSolver, junction_mesh, slot_mesh
from transport.fluid.sampling import Locator


@pytest.fixture(scope="module")
def slot():
    w, n = 1e-3, 8
    h = w / n
    s = FluidSolver(slot_mesh(16 * h, w, n, n_along=16), 1000.0, 1e-3, inlet_pressure=1.0)
    s.solve_steady()
    return s, w, h


def test_vtu_roundtrip(slot, tmp_path):
    import meshio

    s, _, _ = slot
    path = tmp_path / "flow.vtu"
    s.write_vtu(path)
    back = meshio.read(path)
    assert np.allclose(back.cell_data["U"][0], s.U)
    assert np.allclose(back.cell_data["p"][0], s.p)
    assert np.allclose(back.cell_data["alpha"][0], 1.0)
    assert back.cell_data["wall_shear"][0].shape == (s.mesh.n_cells, 3)
    assert not list(tmp_path.glob(".flow.vtu.*"))  # no temporary file left behind
    with pytest.raises(ValueError, match=".vtu"):
        s.write_vtu(tmp_path / "flow.vtk")


def test_wall_shear_of_poiseuille(slot):
    """tau_w = (dp / L) w / 2 exactly at the wall; the one-sided mu u_1 / (h/2) estimate gives
    G w h / (4 mu) * mu / (h/2) = G w / 2 for the scheme's u_1 (see verify: wall flux carries G w/2)."""
    s, w, h = slot
    tau = s.wall_shear_stress()
    ni = s.mesh.n_internal_faces
    wall = s.is_wall
    G = 1.0 / (16 * h)
    assert np.allclose(tau[wall, 0], G * w / 2, rtol=1e-9)
    assert np.allclose(tau[~wall], 0.0)
    assert np.allclose(s.cell_wall_shear()[s.own_b[wall], 0], G * w / 2, rtol=1e-9)
    assert ni > 0


def test_locator_finds_the_grid_cell():
    """On a hexahedral grid the holding cell of a point follows from integer division of its coordinates."""
    m = junction_mesh(1e-3, 4, 10e-3, 5e-3, 3e-3, 2e-3)
    rng = np.random.default_rng(3)
    loc = Locator(m)
    c = m.cell_centre[rng.integers(0, m.n_cells, 500)]
    x = c + rng.uniform(-0.49, 0.49, size=c.shape) * 0.25e-3
    cells = loc(x)
    assert np.all(cells >= 0)
    assert np.allclose(m.cell_centre[cells], c)
    # points outside the mesh (beside the main slot, off the branches) get -1
    assert np.all(loc(np.array([[1e-3, 2e-3, 1e-4], [9e-3, -1.5e-3, 1e-4]])) == -1)


def test_sample_reconstructs_linear_fields(slot):
    """Sampling returns the cell value plus gradient . offset: the parabola's value between centres."""
    s, w, h = slot
    x = np.array([[8 * h, 0.3 * w, 0.5 * h], [20 * h, 0.5 * w, 0.5 * h]])
    out = s.sample(x)
    assert out["cell"][0] >= 0 and out["cell"][1] == -1
    c = out["cell"][0]
    G = s.velocity_gradient()[c]
    assert out["U"][0] == pytest.approx(s.U[c] + (x[0] - s.mesh.cell_centre[c]) @ G)
    assert np.isnan(out["U"][1]).all()
    # pressure gradient -dp/L along x; vorticity of u(y): omega_z = -du/dy
    assert out["grad_p"][0, 0] == pytest.approx(-1.0 / (16 * h), rel=1e-9)
    assert out["vorticity"][0, 2] == pytest.approx(-G[1, 0])


def test_cli_verify_fluid_json(capsys):
    from transport.cli import main

    assert main(["verify", "fluid", "cubic_law_w1.6mm", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["case"] == "cubic_law_w1.6mm" and rows[0]["ok"] is True
    assert set(rows[0]) >= {"case", "measured", "expected", "tolerance", "ok"}
    assert main(["verify", "fluid", "no_such_case"]) == 2


def test_resumed_run_is_bit_identical(tmp_path):
    """Checkpoint after 3 PISO steps (AMG rebuilt every 2), write it as .npz, resume in a new solver:
    steps 4-6 give bit-identical fields, because the checkpoint carries the matrix the hierarchy was
    built from and the rebuild schedule."""
    m = slot_mesh(1e-2, 1e-3, 4, n_along=40, height=1e-3, n_height=4, side="wall")  # 640 cells: 2 AMG levels

    def make():
        return FluidSolver(m, 1000.0, 1e-3, inlet_velocity=0.05, amg_rebuild_every=2)

    a = make()
    for _ in range(3):
        a.step(1e-3)
    np.savez(tmp_path / "ck.npz", **a.state())
    for _ in range(3):
        a.step(1e-3)
    b = make()
    with np.load(tmp_path / "ck.npz") as data:
        b.restore({k: data[k] for k in data.files})
    for _ in range(3):
        b.step(1e-3)
    assert np.array_equal(a.U, b.U) and np.array_equal(a.p, b.p) and np.array_equal(a.mass_flux, b.mass_flux)
    assert a.time == b.time and a.n_steps == b.n_steps == 6
