"""The one-pass force kernel (transport.coupling.forces) against the separate laws' wrappers."""

import numpy as np
import pytest

from transport.coupling import (DRAG_LAWS, ForceModel, clump_drag_force, clump_fluid_forces, drag_force,
                                magnus_force, pressure_gradient_force, rotational_drag_torque, saffman_mei_force,
                                sphere_fluid_forces)

RHO, MU = 1000.0, 1e-3


def random_state(n, seed=3):
    rng = np.random.default_rng(seed)
    return dict(d=rng.uniform(0.2e-3, 1e-3, n), alpha=rng.uniform(0.45, 1.0, n),
                u_f=rng.normal(0, 0.1, (n, 3)), u_p=rng.normal(0, 0.1, (n, 3)),
                vorticity=rng.normal(0, 30, (n, 3)), omega_p=rng.normal(0, 30, (n, 3)),
                grad_p=rng.normal(0, 1e4, (n, 3)))


@pytest.mark.parametrize("law", DRAG_LAWS)
def test_one_pass_equals_the_separate_laws(law):
    s = random_state(200)
    out = sphere_fluid_forces(ForceModel(drag=law), s["d"], s["alpha"], s["u_f"], s["u_p"], s["vorticity"],
                              s["omega_p"], s["grad_p"], RHO, MU)
    u_rel = s["u_f"] - s["u_p"]
    exchange = (drag_force(law, s["d"], s["alpha"], u_rel, RHO, MU)
                + saffman_mei_force(s["d"], u_rel, s["vorticity"], RHO, MU)
                + magnus_force(s["d"], u_rel, s["vorticity"], s["omega_p"], RHO, MU))
    scale = np.abs(exchange).max()
    assert np.allclose(out["exchange"], exchange, rtol=1e-12, atol=1e-13 * scale)
    # force = exchange - V_p grad p (the pressure-gradient force stays out of the fluid's momentum source)
    pg = pressure_gradient_force(s["d"], s["grad_p"])
    assert np.allclose(out["force"] - out["exchange"], pg, rtol=1e-12, atol=1e-13 * np.abs(pg).max())
    torque = rotational_drag_torque(s["d"], s["vorticity"], s["omega_p"], RHO, MU)
    assert np.allclose(out["torque"], torque, rtol=1e-12, atol=1e-13 * np.abs(torque).max())
    # the drag part of exchange is k u_rel
    assert np.allclose(out["k"][:, None] * u_rel, drag_force(law, s["d"], s["alpha"], u_rel, RHO, MU),
                       rtol=1e-12, atol=1e-13 * scale)


def test_switches_turn_forces_off():
    s = random_state(50)
    args = (s["d"], s["alpha"], s["u_f"], s["u_p"], s["vorticity"], s["omega_p"], s["grad_p"], RHO, MU)
    off = sphere_fluid_forces(ForceModel(saffman=False, magnus=False, pressure_gradient=False, torque=False), *args)
    u_rel = s["u_f"] - s["u_p"]
    assert np.array_equal(off["force"], off["exchange"])
    assert np.allclose(off["force"], drag_force("di_felice", s["d"], s["alpha"], u_rel, RHO, MU), rtol=1e-12)
    assert np.all(off["torque"] == 0)
    with pytest.raises(ValueError, match="drag"):
        ForceModel(drag="stokes")
    with pytest.raises(ValueError, match="alpha"):
        sphere_fluid_forces(ForceModel(), s["d"], 1.5, *args[2:])


def test_clump_forces():
    rng = np.random.default_rng(5)
    n = 40
    d_eq = rng.uniform(0.3e-3, 0.8e-3, n)
    vol = np.pi * d_eq**3 / 6
    u_f, u_p, gp = rng.normal(0, 0.1, (n, 3)), rng.normal(0, 0.1, (n, 3)), rng.normal(0, 1e4, (n, 3))
    out = clump_fluid_forces(d_eq, vol, 0.7, u_f, u_p, gp, 0.8, 0.7, 0.6, RHO, MU)
    drag = clump_drag_force(d_eq, 0.7, u_f - u_p, RHO, MU, 0.8, 0.7, 0.6)
    assert np.allclose(out["exchange"], drag, rtol=1e-12, atol=1e-13 * np.abs(drag).max())
    assert np.allclose(out["force"] - out["exchange"], -vol[:, None] * gp, rtol=1e-12,
                       atol=1e-13 * np.abs(vol[:, None] * gp).max())
    nopg = clump_fluid_forces(d_eq, vol, 0.7, u_f, u_p, gp, 0.8, 0.7, 0.6, RHO, MU, pressure_gradient=False)
    assert np.array_equal(nopg["force"], nopg["exchange"])
