"""The gap model's in-plane viscous stress with no-slip wall edges (``fluid.gap_edges = "no_slip"``).

Brinkman–Hele-Shaw flow in a slot of height H between no-slip floor and ceiling, driven by ``G = -dp/dx``
(steady, fully developed along x; Zeng et al. 2003, J. Fluid Mech. 490, 97):

    mu u'' - (12 mu / b²) u + G = 0,   u(0) = u(H) = 0
    u(z) = (G b² / 12 mu) (1 - cosh((z - H/2) / l) / cosh(H / 2l)),   l = b / sqrt(12)
    mean  = (G b² / 12 mu) (1 - (2 l / H) tanh(H / 2l))

The discrete model solves the two-point (cell-centred) version of the same ODE, with the wall at half a
cell from the first centre; it is checked against that tridiagonal system to rounding, and against the
closed form at the scheme's second order.
"""

import numpy as np
import pytest
from scipy.linalg import solve_banded

from transport.gap import GapFlow, Pressure, slot_mesh

MU, RHO, B, H, L, DP = 5e-3, 1000.0, 2e-3, 0.01, 0.006, 3.0


def _steady(nz, edges="no_slip", nx=3):
    flow = GapFlow(slot_mesh(np.linspace(0, L, nx + 1), np.linspace(0, H, nz + 1), B), mu=MU, rho=RHO,
                   bc={"inlet": Pressure(DP), "outlet_main": Pressure(0.0)}, edges=edges)
    # the slowest mode decays at >= 12 mu / (rho b²) = 15 /s: 1.5 s reaches e^-22
    for _ in range(750):
        flow.step(2e-3)
    return flow


def _discrete(nz):
    # (mu / dz²) (u[j+1] - 2 u[j] + u[j-1]) - kappa u[j] + G = 0; at a wall the ghost is the wall value 0
    # at dz / 2: (mu / dz) ((u[1] - u[0]) / dz - u[0] / (dz / 2))
    dz = H / nz
    kappa = 12 * MU / B**2
    ab = np.zeros((3, nz))
    ab[0, 1:] = MU / dz**2
    ab[2, :-1] = MU / dz**2
    ab[1, :] = -2 * MU / dz**2 - kappa
    ab[1, [0, -1]] = -3 * MU / dz**2 - kappa
    return solve_banded((1, 1), ab, np.full(nz, -DP / L))


def _mean_exact():
    ell = B / np.sqrt(12)
    return DP / L * B**2 / (12 * MU) * (1 - 2 * ell / H * np.tanh(H / (2 * ell)))


def test_no_slip_edges_give_the_discrete_brinkman_hele_shaw_profile():
    for nz in (10, 40):
        flow = _steady(nz)
        u = flow.velocity[:, 0].reshape(nz, 3)
        want = _discrete(nz)
        # uniform along x (pressure-driven, same cells in every column), the tridiagonal solve to rounding
        np.testing.assert_allclose(u, np.tile(want[:, None], (1, 3)), rtol=1e-9)
        assert np.abs(flow.velocity[:, 2]).max() < 1e-12 * want.max()


def test_no_slip_edges_converge_to_the_closed_form_at_second_order():
    # the flow rate's error against the closed form shrinks ~4x per halving of dz (cell-centred scheme, wall
    # at half a cell): measured 1.07e-2, 2.96e-3, 7.6e-4 at 20, 40, 80 cells (and 3.2e-2 at 10, the settling
    # case's 1 mm cells: there the floor's layer, l = 0.58 mm, is under-resolved)
    errs = []
    for nz in (20, 40, 80):
        u = _discrete(nz)
        errs.append(abs(u.mean() / _mean_exact() - 1))
    assert errs[0] / errs[1] == pytest.approx(4, rel=0.1) and errs[1] / errs[2] == pytest.approx(4, rel=0.1)
    assert errs[2] < 1e-3
    # and the model at 40 cells is the discrete solution (previous test), so it is within errs[1] of the closed form
    flow = _steady(40)
    assert flow.velocity[:, 0].mean() == pytest.approx(_mean_exact(), rel=1.01 * errs[1])
    # the floor and ceiling take 11.5 % of the plates' flow here: 1 - (2 l / H) tanh(H / 2 l) = 0.8845
    plates = DP / L * B**2 / (12 * MU)
    assert _mean_exact() / plates == pytest.approx(0.8845, abs=1e-4)


def test_free_slip_default_is_unchanged_and_edges_are_validated():
    # free slip: the plates' cubic law in every cell, up to the start-up left after 750 implicit steps,
    # (1 + dt 12 mu / (rho b²))^-750 = 2.4e-10
    flow = _steady(10, edges="free_slip")
    np.testing.assert_allclose(flow.velocity[:, 0], DP / L * B**2 / (12 * MU), rtol=5e-10)
    with pytest.raises(ValueError, match=r"edges = 'sticky' must be one of \('free_slip', 'no_slip'\)"):
        GapFlow(slot_mesh([0, L], [0, H], B), mu=MU, rho=RHO, bc={"outlet_main": Pressure(0.0)}, edges="sticky")
    f = GapFlow(slot_mesh(np.linspace(0, L, 4), np.linspace(0, H, 81), B), mu=MU, rho=RHO,
                bc={"inlet": Pressure(DP), "outlet_main": Pressure(0.0)}, edges="no_slip")
    with pytest.raises(ValueError, match="explicit in-plane viscous limit"):
        f.step(0.1)


def test_config_gap_edges(tmp_path):
    from pathlib import Path

    from transport.runconfig import load_config

    base = (Path(__file__).parent / "data" / "tiny_run.toml").read_text()

    def cfg(name, extra):
        path = tmp_path / f"{name}.toml"
        path.write_text(base.replace('inlet_velocity = "0.3 m/s"', f'inlet_velocity = "0.3 m/s"\n{extra}'))
        return load_config(path)

    assert cfg("default", "").fluid.gap_edges == "free_slip"
    assert cfg("ns", 'gap_edges = "no_slip"').fluid.gap_edges == "no_slip"
    with pytest.raises(ValueError, match=r"fluid.gap_edges = 'wet' must be one of \('free_slip', 'no_slip'\)"):
        cfg("bad", 'gap_edges = "wet"')
    with pytest.raises(ValueError, match=r"fluid.gap_edges = 'no_slip' is for model = 'gap'"):
        cfg("vol", 'model = "volume"\ngap_edges = "no_slip"')
