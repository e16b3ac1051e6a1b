"""The gap model's drag taken implicitly (``[fluid] gap_drag = "implicit"``, ``GapModel.set_drag_exchange``).

As the volume model takes it: the solve carries ``K_imp = W^T (K c) / V`` on each cell's own ū (``c`` the
profile's factor at the grain, so that it sees ``c W ū``) and ``W^T K u_p`` explicitly, and the grains then get
``K (c W ū - u_p)`` of the velocity the step ended with. The cells' source ``S - K_imp V ū`` then sums to minus the
grains' drag exactly (``sum_c (W^T K c)_c ū_c = sum_p K_p c_p (W ū)_p``). The explicit form ``W^T K (u_p - c W ū)``
couples each cell to its neighbours with positive weights and drives the flow backward at a bed's top
(docs/gap_model.md, "The gap model's flow through a bed"); the frozen-bed probe measures that, not this file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from transport.cli import _geometry
from transport.runconfig import load_config
from transport.runner import build_simulation

from test_run_coupling import CONFIG


def _config(tmp_path, name, inlet="0.3 m/s", **fluid):
    text = CONFIG.read_text().replace('walls = "gaussian"\ncorr_length = "2 mm"\n', 'walls = "planar"\n')
    extra = "".join(f'\n{k} = "{v}"' for k, v in fluid.items())
    text = text.replace('inlet_velocity = "0.3 m/s"', f'inlet_velocity = "{inlet}"' + extra)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_config(path)


def test_implicit_drag_joins_the_friction(tmp_path):
    # the planar fracture's main segment (b = 2 mm, mid-plane y = 0): with a uniform K_imp (alpha = 1) the steady
    # pressure gradient in each cell is -(12 mu / b² + K_imp) ū, to rounding (the branch takes part of the flow
    # past the junction, so ū is 0.3 m/s upstream and less downstream)
    cfg = _config(tmp_path, "slot")
    sim = build_simulation(cfg, _geometry(cfg))
    flow = sim.fluid.flow
    k_imp = 2.0e4  # [kg/(m³ s)], comparable with the friction 12 mu / b² = 1.5e4 here
    flow.set_implicit_drag(np.full(flow.mesh.n_cells, k_imp))
    flow.solve_steady()
    c = flow.mesh.centre
    up = (c[:, 0] < 30e-3) & (np.abs(c[:, 1]) < 1e-9)
    assert np.isclose(flow.velocity[up, 0].max(), 0.3, rtol=1e-9)
    expected = -(12.0 * cfg.fluid.viscosity / 2e-3**2 + k_imp) * flow.velocity[up, 0]
    assert np.allclose(flow.pressure_gradient()[up, 0], expected, rtol=1e-9)
    # the transient steps reach the same state
    for _ in range(400):
        flow.step(1e-4)
    assert np.allclose(flow.pressure_gradient()[up, 0], expected, rtol=1e-6)
    with pytest.raises(ValueError, match="implicit drag of cell 0"):
        flow.set_implicit_drag(np.r_[-1.0, np.zeros(flow.mesh.n_cells - 1)])


@pytest.mark.parametrize("closure", ["parabolic", "brinkman"])
def test_implicit_gap_drag_balances_the_grains(tmp_path, closure):
    cfg = _config(tmp_path, "imp", spread="gaussian", gap_drag="implicit", gap_closure=closure)
    sim = build_simulation(cfg, _geometry(cfg))
    assert sim.fluid.implicit_drag and not sim._fused()
    while sim.dem.n_grains < 20:
        sim.step()
    sim.couple()
    flow = sim.fluid.flow
    assert np.any(flow.implicit_drag > 0)
    sim.fluid.step(sim.dt)
    sim.apply_fluid_forces()
    grains = sim.last_exchange.sum(axis=0)
    cells = (flow.particle_force - (flow.implicit_drag * sim.fluid.cell_volume)[:, None] * flow.velocity).sum(axis=0)
    scale = np.abs(sim.last_exchange).sum()
    # parabolic: the profile's factor is the one the grains see after the step, so the balance is exact to
    # rounding; Brinkman: the factor is the last solve's λ, the grains see the new one (a lag of one step)
    assert np.abs(grains + cells).max() <= (1e-12 if closure == "parabolic" else 1e-3) * scale  # measured 7e-17, 2.3e-4
    assert grains[0] > 0  # the flow carries the grains along +x


def test_gap_drag_is_validated(tmp_path):
    assert _config(tmp_path, "a").fluid.gap_drag == "explicit"
    with pytest.raises(ValueError, match="fluid.gap_drag"):
        _config(tmp_path, "b", gap_drag="semi")
    with pytest.raises(ValueError, match="fluid.gap_drag"):
        _config(tmp_path, "c", gap_drag="implicit", model="volume")


SLOT = Path(__file__).resolve().parents[2] / "examples" / "settling_slot.toml"


def _frozen_bed_column(tmp_path, drag):
    """benchmarks/gap_vs_volume_probes.py's ``bedtop`` probe, shortened: the smooth 40 x 10 mm slot (2 mm aperture,
    5 cP, inlet 0.05 m/s, gap cells 1 mm, the kernel spread), a packed bed held at rest (0.6 mm grains 0.62 mm apart,
    three across the gap) over x 5–35 mm up to 4.95 mm, the coupled flow stepped 0.05 s (steady to 4 %): the
    cell velocities U_x [m/s] up the column at x = 19.5 mm, bottom first, and the top row's mean drag [N]."""
    text = SLOT.read_text().replace('walls = "gaussian"\ncorr_length = "2 mm"\n', 'walls = "planar"\n')
    text = text.replace('cell_size = "2 mm"', 'cell_size = "1 mm"').replace('inlet_velocity = "0.1 m/s"\nmodel = "volume"',
                                                                      'inlet_velocity = "0.05 m/s"\nmodel = "gap"\n'
                                                                      f'spread = "gaussian"\ngap_drag = "{drag}"')
    path = tmp_path / f"bed_{drag}.toml"
    path.write_text(text)
    cfg = load_config(path)
    assert cfg.fluid.model == "gap" and cfg.fluid.gap_drag == drag
    sim = build_simulation(cfg, _geometry(cfg))
    sim._inject = lambda dt: None
    s = 0.62e-3
    xs, zs = 5e-3 + s / 2 + np.arange(48) * s, s / 2 + np.arange(8) * s
    pos = np.array([[x, y, z] for x in xs for z in zs for y in (-0.65e-3, 0.0, 0.65e-3)])
    sim.dem.insert_spheres(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(len(pos), 0.3e-3))
    f = sim.fluid
    sim.couple()
    f.flow._alpha_prev = f.flow.alpha.copy()  # the grains appear at once: no displacement surge through the storage
    for _ in range(500):
        sim.couple()
        f.step(1e-4)
        sim.apply_fluid_forces()
    c, u = f.flow.mesh.centre, f.flow.velocity
    col = np.abs(c[:, 0] - 19.5e-3) < 1e-6
    order = np.argsort(c[col, 2])
    top = pos[:, 2] > zs[-1] - 1e-9
    return c[col, 2][order], u[col, 0][order], sim.last_exchange[top, 0].mean()


def test_implicit_gap_drag_keeps_the_flow_through_a_bed_forward(tmp_path):
    # the explicit form's W^T K W couples the bed's top cells to the fast clear flow above them with positive
    # weights, and drives them backward; the implicit form is local (an M-matrix) and keeps the flow through the
    # bed forward, rising to the clear flow (docs/gap_model.md, "The gap model's flow through a bed")
    z, u, drag = _frozen_bed_column(tmp_path, "implicit")
    assert len(z) == 10 and np.all(u > 0)
    assert np.all(np.diff(u) > 0)  # monotone from the floor to the clear flow (measured 1.97 ... 4.99 | 17.6 ... 130 mm/s)
    z0, u0, drag0 = _frozen_bed_column(tmp_path, "explicit")
    assert np.array_equal(z0, z)
    assert u0[z < 5e-3].min() < -0.005  # the explicit form's top bed cell runs backward (measured -15.7 mm/s)
    assert drag > 1.2 * drag0 > 0  # the top row no longer sheltered by it (measured 553 against 432 nN, whole row)
