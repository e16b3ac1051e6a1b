"""The coupling hooks of the fluid: void fraction in the equations (model A) and the momentum source."""

import numpy as np
import pytest

from transport.fluid import FluidSolver, slot_mesh
from transport.fluid.verify import cubic_law

W, MU, RHO = 1e-3, 1e-3, 1000.0


def _slot(n, **bc):
    h = W / n
    m = slot_mesh(4 * h, W, n, n_along=4)
    return FluidSolver(m, RHO, MU, **bc), h


def test_uniform_void_fraction_scales_the_fluid_flux():
    """Model A with uniform alpha: -alpha grad p + div(alpha mu grad U) = 0 gives the same U as alpha = 1,
    and the fluid flux rho alpha U . S carries alpha: Q(alpha = 0.4) = 0.4 Q(1)."""
    s1, _ = _slot(8, inlet_pressure=1.0)
    s1.solve_steady()
    s2, _ = _slot(8, inlet_pressure=1.0)
    s2.set_void_fraction(np.full(s2.mesh.n_cells, 0.4))
    s2.solve_steady()
    assert s2.flow_rates()["outlet_main"] == pytest.approx(0.4 * s1.flow_rates()["outlet_main"], rel=1e-10)
    assert np.allclose(s2.U, s1.U, rtol=1e-9, atol=1e-15)
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        s2.set_void_fraction(np.zeros(s2.mesh.n_cells))


def test_explicit_source_drives_poiseuille():
    """A uniform body force f along x with no pressure drop is the same flow as dp/L = f:
    Q = w^3 f H / (12 mu) (1 + 2/N^2) (the scheme's exact error, see transport.fluid.verify)."""
    n = 10
    s, h = _slot(n, inlet_pressure=0.0)
    f = 250.0  # N/m³
    src = np.zeros((s.mesh.n_cells, 3))
    src[:, 0] = f
    s.set_momentum_source(explicit=src)
    s.solve_steady()
    expected = cubic_law(W, f, h, 1.0, MU) * (1 + 2 / n**2)
    assert s.flow_rates()["outlet_main"] == pytest.approx(expected, rel=1e-9)


def _brinkman(n, K):
    s, h = _slot(n, inlet_pressure=0.0)
    G = 250.0
    src = np.zeros((s.mesh.n_cells, 3))
    src[:, 0] = G
    s.set_momentum_source(explicit=src, implicit=np.full(s.mesh.n_cells, K))
    s.solve_steady()
    # Brinkman slot: mu u'' - K u + G = 0, u(0) = u(w) = 0 ->
    # u = (G/K) [1 - cosh(k (y - w/2)) / cosh(k w/2)], k = sqrt(K/mu); Q/H = (G/K) [w - (2/k) tanh(k w/2)]
    k = np.sqrt(K / MU)
    q = (G / K) * (W - 2 / k * np.tanh(k * W / 2)) * h
    return s.flow_rates()["outlet_main"] / q - 1


def test_implicit_source_matches_brinkman_at_second_order():
    """K = 16 mu / w^2 (k w = 4): error against the Brinkman profile falls by 4 per halving of h."""
    K = 16 * MU / W**2
    e8, e16 = _brinkman(8, K), _brinkman(16, K)
    assert abs(e16) < 0.01
    assert np.log2(e8 / e16) == pytest.approx(2.0, abs=0.1)
    with pytest.raises(ValueError, match=">= 0"):
        FluidSolver(slot_mesh(4e-4, W, 4, n_along=4), RHO, MU, inlet_pressure=0.0).set_momentum_source(
            implicit=-np.ones(16))
