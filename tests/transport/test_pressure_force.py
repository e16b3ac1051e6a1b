"""Model A's pressure-gradient force of the dynamic pressure, ``-V_p grad p``, in the run (``[fluid] pressure_force``).

In model A (docs/physics.md, "Coupling model") the fluid carries ``-alpha grad p`` and each grain gets
``-V_p grad p`` besides the drag; the pressure here is dynamic (no hydrostatic head), so the buoyancy
``-rho_f V_p g`` is added once, explicitly. The run adds the force after the fluid step, from the pressure the
step ended with, at the grain's cell (or the kernel mean). It is not part of the exchange: the fluid's source
stays the drag (and lift) only. The fused paths give the general path's numbers to the bit
(``test_run_coupling.py``'s ``bit_for_bit`` tests, with and without the force).
"""

from __future__ import annotations

import numpy as np
import pytest

from transport.cli import _geometry
from transport.runconfig import load_config
from transport.runner import build_simulation

from test_run_coupling import CONFIG, config


def test_gap_pressure_gradient_is_the_cubic_law_in_a_slot(tmp_path):
    # a planar slot's steady gap flow: -dp/dx = 12 mu u / b² in every cell of the main fracture upstream of the
    # branch (Green–Gauss on the cells' edges is exact for the linear pressure there), nothing across the flow
    cfg = config(tmp_path, "slot", walls="planar")
    sim = build_simulation(cfg, _geometry(cfg))
    flow = sim.fluid.flow
    assert np.array_equal(flow.pressure_gradient(), np.zeros((flow.mesh.n_cells, 3)))  # before any solve
    flow.solve_steady()
    g = flow.pressure_gradient()
    c = flow.mesh.centre
    up = (c[:, 0] < 30e-3) & (np.abs(c[:, 1]) < 1e-9)  # the main fracture's mid-plane, well before the branch
    assert up.sum() >= 20
    u = flow.velocity[up, 0]
    b = flow.mesh.aperture[up]
    expected = -12.0 * cfg.fluid.viscosity * u / b**2
    assert np.allclose(g[up, 0], expected, rtol=1e-9, atol=0)
    assert np.abs(g[up, 1:]).max() <= 1e-9 * np.abs(expected).max()


def _forces(sim, pos):
    """One grain at rest at ``pos``: the DEM's external force and the exchange with the pressure force off and on,
    and the pressure gradient at the grain (the fluid left as it is between the passes)."""
    sim.dem.insert_spheres(np.array([pos]), np.zeros((1, 3)), np.zeros((1, 3)), np.array([0.3e-3]))
    out = {}
    for on in (False, True):
        sim.pressure_force = on
        sim.couple()
        sim.apply_fluid_forces()
        out[on] = (sim.dem.fext[0].copy(), sim.last_exchange[0].copy())
    return out, sim.fluid.pressure_gradient_at(sim.fluid.locate(np.array([pos])))[0]


def test_gap_grain_gets_minus_its_volume_times_the_pressure_gradient(tmp_path):
    cfg = config(tmp_path, "slotp", walls="planar")
    sim = build_simulation(cfg, _geometry(cfg))
    sim.fluid.flow.solve_steady()
    out, gp = _forces(sim, [8e-3, 0.0, 5e-3])
    volume = 4.0 / 3.0 * np.pi * 0.3e-3**3
    push = out[True][0] - out[False][0]
    # the clean slot's gradient at u = 0.3 m/s, b = 2 mm: 12 mu u / b² along -x, so the force points downstream
    by_hand = volume * 12.0 * cfg.fluid.viscosity * 0.3 / 2e-3**2
    assert push[0] == pytest.approx(by_hand, rel=1e-6)
    assert np.allclose(push, -volume * gp, rtol=1e-12, atol=1e-12 * by_hand)
    assert np.array_equal(out[True][1], out[False][1])  # not part of the exchange: the fluid's source is the same


def test_volume_grain_gets_minus_its_volume_times_the_kernel_mean_gradient(tmp_path):
    # the planar slot on the layered mesh (4 prisms across the 2 mm gap), as benchmarks/coupling_overhead.py builds it
    config(tmp_path, "volp0", model="volume", walls="planar")
    path = tmp_path / "volp.toml"
    path.write_text((tmp_path / "volp0.toml").read_text().replace('mesh = "tet"\n', 'mesh = "layered"\nlayers = 4\n'))
    cfg = load_config(path)
    assert cfg.geometry.mesh == "layered"
    sim = build_simulation(cfg, _geometry(cfg))
    sim.fluid.solver.solve_steady()
    out, gp = _forces(sim, [8e-3, 0.0, 10e-3])
    volume = 4.0 / 3.0 * np.pi * 0.3e-3**3
    push = out[True][0] - out[False][0]
    assert np.allclose(push, -volume * gp, rtol=1e-12, atol=1e-15)
    # the 3-D duct (20 mm tall, 2 mm wide, 0.3 m/s): steeper than the plates' 12 mu u / b² (the floor and ceiling,
    # and the under-resolved wall layer of 4 cells across), downstream, along the flow
    plates = volume * 12.0 * cfg.fluid.viscosity * 0.3 / 2e-3**2
    assert 0.9 * plates < push[0] < 1.5 * plates
    assert abs(push[1]) < 0.01 * push[0]  # nothing across the gap at its mid-plane (the flow turns in z towards
    assert np.array_equal(out[True][1], out[False][1])  # the branch, so z carries a part)


def test_pressure_force_is_validated(tmp_path):
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\npressure_force = true')
    (tmp_path / "on.toml").write_text(text)
    assert load_config(tmp_path / "on.toml").fluid.pressure_force is True
    assert load_config(CONFIG).fluid.pressure_force is False
    (tmp_path / "bad.toml").write_text(text.replace("pressure_force = true", 'pressure_force = "yes"'))
    with pytest.raises(ValueError, match="fluid.pressure_force"):
        load_config(tmp_path / "bad.toml")
