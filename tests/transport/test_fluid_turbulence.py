"""k-epsilon: the wall-function laws by hand, decaying homogeneous turbulence against its analytic decay,
and the (not met) relaminarisation of laminar slot flow, measured."""

import numpy as np
import pytest

from transport.fluid import FluidSolver, hex_grid_mesh
from transport.fluid.turbulence import KAPPA, E_WALL, RNG, STANDARD, YPLUS_LAM, KEpsilon, log_law_viscosity, wall_yplus


def test_wall_function_laws():
    """u+ = y+ meets the log law ln(E y+)/kappa at y+ = 11.225 (to 0.05 %), so the wall viscosity
    mu y+ / u+ is continuous there; y+ = rho C_mu^(1/4) sqrt(k) y / mu by hand."""
    assert np.log(E_WALL * YPLUS_LAM) / KAPPA == pytest.approx(YPLUS_LAM, rel=5e-4)
    assert log_law_viscosity(np.array([YPLUS_LAM * 1.0001]), 1e-3)[0] == pytest.approx(1e-3, rel=5e-3)
    assert log_law_viscosity(np.array([5.0]), 1e-3)[0] == 1e-3  # viscous sublayer: molecular
    # y+ = 100: mu_w = mu 100 kappa / ln(100 E), kappa = 0.4187, E = 9.793
    assert log_law_viscosity(np.array([100.0]), 1e-3)[0] == pytest.approx(1e-3 * 41.87 / np.log(979.3), rel=1e-12)
    assert wall_yplus(0.01, 1e-3, 1000.0, 1e-3, 0.09) == pytest.approx(1000 * 0.09**0.25 * 0.1 * 1e-3 / 1e-3)


def _box():
    """A box of fluid at rest: pressure faces at both x ends (p = 0), symmetry planes elsewhere (no walls)."""
    x = np.linspace(0, 4e-3, 5)
    y = np.linspace(0, 2e-3, 3)

    def label(c, n):
        out = np.full(len(c), "symmetry", dtype=object)
        out[(n[:, 0] < 0)] = "inlet"
        out[(n[:, 0] > 0)] = "outlet_main"
        return out

    return hex_grid_mesh(x, y, y, label)


@pytest.mark.parametrize("consts", [STANDARD, RNG])
def test_decaying_homogeneous_turbulence(consts):
    """No mean flow: dk/dt = -eps, d eps/dt = -C2 eps^2/k, so k = k0 (1 + (C2 - 1) eps0 t / k0)^(-1/(C2 - 1))
    (Launder & Spalding 1974; RNG: no strain, so C2* = C2). Implicit Euler over 200 steps of
    0.005 k0/eps0 to t = k0/eps0: measured +0.09 % (standard) and +0.15 % (RNG); asserted within 1 %."""
    s = FluidSolver(_box(), 1000.0, 1e-3, inlet_pressure=0.0)
    ke = KEpsilon(s, consts, length_scale=1e-3)
    k0, e0 = 1e-4, 1e-4
    ke.k[:] = k0
    ke.eps[:] = e0
    t_end = k0 / e0
    for _ in range(200):
        ke.update(dt=t_end / 200)
    expected = k0 * (1 + (consts.c2 - 1) * e0 * t_end / k0) ** (-1 / (consts.c2 - 1))
    assert np.allclose(ke.k, ke.k.mean(), rtol=1e-9)  # stays homogeneous
    assert ke.k.mean() == pytest.approx(expected, rel=0.01)


def test_k_in_the_vtu(tmp_path):
    import meshio

    s = FluidSolver(_box(), 1000.0, 1e-3, inlet_pressure=0.0)
    ke = KEpsilon(s, STANDARD, length_scale=1e-3)
    s.write_vtu(tmp_path / "t.vtu", extra=ke.fields())
    back = meshio.read(tmp_path / "t.vtu")
    assert np.allclose(back.cell_data["k"][0], ke.k) and "epsilon" in back.cell_data


@pytest.mark.slow
def test_laminar_slot_relaminarisation_is_not_reached():
    """Issue: k-epsilon on laminar plane Poiseuille flow at Re_Dh = 400 should relaminarise (k/U^2 < 1e-4).
    Measured here (10 cells across a 1 mm slot, 40 mm long, 5 % inlet intensity, l = 0.07 Dh, 60 outer
    iterations): k/U^2 = 0.024 (standard), 0.017 (RNG) in the outlet half: NOT met. These high-Re models
    have no low-Re damping; the first cells sit at y+ < 1, where the wall function only fixes eps.
    The test pins the measured state so that a change shows (with low_re=True it is met: below)."""
    w, U = 1e-3, 0.2
    from transport.fluid import slot_mesh

    m = slot_mesh(40 * w, w, 10, n_along=80)
    s = FluidSolver(m, 1000.0, 1e-3, inlet_velocity=U)
    ke = KEpsilon(s, STANDARD, intensity=0.05, length_scale=0.07 * 2 * w)
    for _ in range(60):
        s.solve_steady(tol=1e-8, max_iterations=5)
        ke.update()
    ratio = ke.k[m.cell_centre[:, 0] > 20 * w].max() / U**2
    assert ratio > 1e-4  # the target is missed (measured 0.024)
    assert ke.yplus().max() < 11.225  # all wall cells in the viscous sublayer


@pytest.mark.slow
@pytest.mark.parametrize("consts", [STANDARD, RNG])
def test_low_re_damping_relaminarises_the_slot(consts):
    """The same slot with low_re=True (Launder & Sharma's f_mu and f_2, without their D and E terms):
    the inlet turbulence decays along the slot; measured k/U^2 near the outlet 6e-5 (standard) and
    7.5e-7 (RNG). Asserted: below the issue's 1e-4 in the last 2.5 mm and falling along x."""
    w, U = 1e-3, 0.2
    from transport.fluid import slot_mesh

    m = slot_mesh(40 * w, w, 10, n_along=80)
    s = FluidSolver(m, 1000.0, 1e-3, inlet_velocity=U)
    ke = KEpsilon(s, consts, intensity=0.05, length_scale=0.07 * 2 * w, low_re=True)
    for _ in range(60):
        s.solve_steady(tol=1e-8, max_iterations=5)
        ke.update()
    x = m.cell_centre[:, 0]
    assert ke.k[x > 37.5 * w].max() / U**2 < 1e-4
    stations = [ke.k[np.abs(x - xx) < 0.3 * w].max() for xx in np.arange(2.25, 40, 5) * w]
    assert np.all(np.diff(stations) < 0)
