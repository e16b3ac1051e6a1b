"""The gap model's Brinkman closure (``fluid.gap_closure = "brinkman"``, docs/gap_model.md).

Fully developed flow across the gap ``y in [-h, h]``, ``h = b/2``, grains at rest (``v = 0``) spread evenly
across it with drag coefficient per unit volume ``beta``, fluid fraction ``alpha``, ``G = -dp/dx``:

    alpha mu w'' - beta w + alpha G = 0,   w(+-h) = 0                                        (Brinkman 1947)
    delta = sqrt(alpha mu / beta), lam = h / delta, T = tanh(lam) / lam
    w(y) = (alpha G / beta) (1 - cosh(y/delta) / cosh lam),   w_mean = (alpha G / beta) (1 - T)
    friction per unit gap volume alpha G - beta w_mean = (12 alpha mu / b²) phi(lam) w_mean,
    phi = lam² T / (3 (1 - T))

The laws are checked against 40-digit mpmath evaluations, their series and large-lam limits, and a
finite-difference solve of the ODE that knows nothing of the closed form; the flow, at beta = 0, against
the parabolic closure bit for bit, and for a frozen uniform bed against ``w_mean`` above.
"""

from pathlib import Path

import mpmath
import numpy as np
import pytest
from scipy.linalg import solve_banded

from transport.gap import (
    GapFlow,
    Pressure,
    Velocity,
    brinkman_friction_factor,
    brinkman_lambda,
    brinkman_shear,
    brinkman_velocity,
    brinkman_vorticity,
    parabolic_velocity,
    parabolic_vorticity,
    slot_mesh,
)
from transport.fluid_models import GapModel

MU, RHO = 5e-3, 1000.0  # 5 cP, the settling case's fluid
LAMS = [0.0, 1e-8, 1e-4, 9.99e-4, 1.001e-3, 0.01, 0.0499, 0.0501, 0.3, 1.0, 2.0, 5.5, 19.0, 20.0, 50.0, 300.0]

mpmath.mp.dps = 40


def _phi_mp(lam):
    lam = mpmath.mpf(lam)
    t = mpmath.tanh(lam) / lam
    return lam**2 * t / (3 * (1 - t))


def _shape_mp(s, lam):
    lam, s = mpmath.mpf(lam), mpmath.mpf(s)
    t = mpmath.tanh(lam) / lam
    return (1 - mpmath.cosh(lam * s) / mpmath.cosh(lam)) / (1 - t)


def _slope_mp(s, lam):
    # d(w / w_mean)/ds of the shape above: -lam sinh(lam s) / (cosh(lam) (1 - T))
    lam, s = mpmath.mpf(lam), mpmath.mpf(s)
    t = mpmath.tanh(lam) / lam
    return -lam * mpmath.sinh(lam * s) / (mpmath.cosh(lam) * (1 - t))


def test_friction_factor_against_mpmath_series_and_limits():
    lam = np.array(LAMS)
    phi = brinkman_friction_factor(lam)
    assert phi[0] == 1.0  # the cubic law exactly
    want = np.array([1.0] + [float(_phi_mp(x)) for x in LAMS[1:]])
    # 40-digit reference; the direct formula loses ~1e-16 / (1 - T) relative just above the series switch
    # at lam = 0.05 (1 - T = 8.3e-4): 1.3e-13, so 1e-12 is asserted
    np.testing.assert_allclose(phi, want, rtol=1e-12, atol=0)
    # series 1 + lam²/15 - lam⁴/525 at small lam (next term 2 lam⁶/23625: < 1e-15 at lam = 0.01)
    small = lam[(lam > 0) & (lam <= 0.01)]
    np.testing.assert_allclose(brinkman_friction_factor(small), 1 + small**2 / 15 - small**4 / 525, rtol=1e-15)
    # large lam: tanh = 1 in double from lam = 19.06, so phi = lam² (1/lam) / (3 (1 - 1/lam)) = lam² / (3 (lam - 1))
    big = np.array([20.0, 50.0, 300.0, 1e4, 1e8])
    np.testing.assert_allclose(brinkman_friction_factor(big), big**2 / (3 * (big - 1)), rtol=1e-14)
    # monotone increasing (friction grows with the loading)
    fine = np.linspace(0, 30, 3001)
    assert np.all(np.diff(brinkman_friction_factor(fine)) > 0)


def test_profile_and_shear_against_mpmath_and_the_parabola():
    s = np.linspace(-1, 1, 41)
    for lam in LAMS[1:]:
        w = brinkman_velocity(1.0, 0.5 * s * 2e-3, 2e-3, lam)
        want = np.array([float(_shape_mp(x, lam)) for x in s])
        # absolute: the profile is O(1) in the core and 0 at the walls
        np.testing.assert_allclose(w, want, rtol=0, atol=2e-13)
        g = brinkman_shear(1.0, 0.5 * s * 2e-3, 2e-3, lam)  # dw/dy = (2/b) d(shape)/ds [1/m]
        want_g = np.array([float(_slope_mp(x, lam)) for x in s]) * 2 / 2e-3
        scale = max(1.0, lam) * 2 / 2e-3
        np.testing.assert_allclose(g, want_g, rtol=0, atol=2e-13 * scale)
    # no overflow where cosh(lam) would (lam = 1000): a plug, 0 at the walls, 1/(1 - 1/lam) in the core
    w = brinkman_velocity(1.0, np.array([-1e-3, 0.0, 0.5e-3, 1e-3]), 2e-3, 1000.0)
    assert np.all(np.isfinite(w)) and w[0] == 0 and w[3] == 0
    assert w[1] == pytest.approx(1 / (1 - 1 / 1000), rel=1e-14)
    # lam = 0 is the parabola to the bit (scalars and vectors, inside and outside the gap)
    y = np.array([-1.2e-3, -1e-3, -3e-4, 0.0, 7e-4, 1e-3, 2e-3])
    u = np.tile([0.1, 0.0, -0.02], (len(y), 1))
    normal = np.tile([0.0, 1.0, 0.0], (len(y), 1))
    assert np.array_equal(brinkman_velocity(u, y, 2e-3, np.zeros(len(y))), parabolic_velocity(u, y, 2e-3))
    assert np.array_equal(brinkman_vorticity(u, y, 2e-3, np.zeros(len(y)), normal),
                          parabolic_vorticity(u, y, 2e-3, normal))
    # outside the gap: zero at any lam
    assert np.all(brinkman_velocity(u, y, 2e-3, np.full(len(y), 3.0))[[0, 6]] == 0)
    assert np.all(brinkman_shear(u, y, 2e-3, np.full(len(y), 3.0))[[0, 6]] == 0)


def test_profile_mean_is_the_gap_mean_and_wall_shear_is_phi_times_the_parabola():
    # mean over the gap by Gauss-Legendre on 64 panels of 20 points (exact to rounding for these smooth
    # profiles: the boundary layer at lam = 300 is 1/300 of the half gap, ~5 panels)
    b = 2e-3
    xg, wg = np.polynomial.legendre.leggauss(20)
    edges = np.linspace(-b / 2, b / 2, 65)
    y = (0.5 * (edges[1:] - edges[:-1])[:, None] * xg + 0.5 * (edges[1:] + edges[:-1])[:, None]).ravel()
    wq = (0.5 * (edges[1:] - edges[:-1])[:, None] * wg).ravel()
    for lam in LAMS:
        mean = np.sum(wq * brinkman_velocity(0.37, y, b, lam)) / b
        assert mean == pytest.approx(0.37, rel=1e-13)
        # wall shear mu |dw/dy| at y = b/2 is 6 mu phi u / b (the closure's friction 2 tau_w / b = 12 mu phi u / b²)
        g = brinkman_shear(0.37, b / 2, b, lam)
        assert -MU * g == pytest.approx(6 * MU * brinkman_friction_factor(lam) * 0.37 / b, rel=1e-12)


def _fd_slot(lam, n):
    """Second-order finite differences of alpha mu w'' - beta w + alpha G = 0, w(+-h) = 0 on n intervals:
    (nodes y, w, trapezoid mean), with alpha = 0.8, mu = 5 cP, h = 1 mm, G = 1000 Pa/m."""
    alpha, h, G = 0.8, 1e-3, 1000.0
    beta = alpha * MU * (lam / h) ** 2
    y = np.linspace(-h, h, n + 1)
    dy = y[1] - y[0]
    m = n - 1  # interior nodes
    ab = np.zeros((3, m))
    ab[0, 1:] = alpha * MU / dy**2
    ab[1, :] = -2 * alpha * MU / dy**2 - beta
    ab[2, :-1] = alpha * MU / dy**2
    w = np.zeros(n + 1)
    w[1:-1] = solve_banded((1, 1), ab, np.full(m, -alpha * G))
    mean = np.sum(0.5 * (w[1:] + w[:-1])) * dy / (2 * h)
    return y, w, mean, alpha, beta, G


@pytest.mark.parametrize("lam", [0.3, 2.0, 5.5, 20.0])
def test_closure_matches_a_finite_difference_solve_of_the_slot(lam):
    # Richardson extrapolation of the O(dy²) scheme and trapezoid mean from n and 2n intervals; the
    # remaining error is O(dy⁴) ~ (dy / delta)⁴ = (20 / 4000)⁴ ~ 1e-9 at lam = 20 (measured: 4e-12; the plain
    # 8000-interval solve is 1.6e-7 off there); 1e-9 is asserted.
    y1, w1, m1, alpha, beta, G = _fd_slot(lam, 4000)
    y2, w2, m2, *_ = _fd_slot(lam, 8000)
    mean = (4 * m2 - m1) / 3
    w = (4 * w2[::2] - w1) / 3
    # the mean velocity the closure gives for this pressure gradient: from the gap-mean balance
    # alpha G = (12 alpha mu / b²) phi w_mean + beta w_mean
    b = 2e-3
    phi = brinkman_friction_factor(brinkman_lambda(beta, alpha, MU, b))
    closure_mean = alpha * G / (12 * alpha * MU / b**2 * phi + beta)
    assert closure_mean == pytest.approx(mean, rel=1e-9)
    # the friction the FD profile exerts, alpha G - beta w_mean, over the clean gap's at that mean
    assert (alpha * G - beta * mean) / (12 * alpha * MU / b**2 * mean) == pytest.approx(float(phi), rel=1e-9)
    # the profile in terms of its mean
    np.testing.assert_allclose(brinkman_velocity(mean, y1, b, lam), w, rtol=0, atol=1e-9 * mean)


def _slot(closure, nx=12, nz=5, b=2e-3, bc=None):
    x = np.linspace(0, 0.012, nx + 1)
    z = np.linspace(0, 0.005, nz + 1)
    bc = bc or {"inlet": Velocity(0.05), "outlet_main": Pressure(0.0)}
    return GapFlow(slot_mesh(x, z, b), mu=MU, rho=RHO, bc=bc, closure=closure)


def test_zero_drag_brinkman_is_the_parabolic_flow_bit_for_bit():
    # beta = 0: lam = 0, phi = 1.0 exactly, the same link friction and pressure matrices, the same profile
    flows = {c: _slot(c) for c in ("parabolic", "brinkman")}
    k = flows["parabolic"].mesh.n_cells
    rng = np.random.default_rng(4)
    cells = rng.integers(0, k, 30)
    y_hat = rng.uniform(-1e-3, 1e-3, 30)
    for n in range(12):
        alpha = 1.0 - 0.02 * rng.uniform(size=k) * (n > 3)
        force = rng.normal(0, 1e-9, (k, 3))
        for c, f in flows.items():
            f.set_void_fraction(alpha)
            f.set_particle_force(force)
            if c == "brinkman":
                f.set_drag_density(np.zeros(k))
            f.step(2e-4)
        a, b = flows["parabolic"], flows["brinkman"]
        for name in ("pressure", "velocity", "u_link", "q_link"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(a.wall_shear(), b.wall_shear()) and np.array_equal(a.friction(), b.friction())
        assert np.array_equal(a.velocity_at(cells, y_hat), b.velocity_at(cells, y_hat))
        assert np.array_equal(a.vorticity_at(cells, y_hat), b.vorticity_at(cells, y_hat))
    flows["brinkman"].solve_steady()
    flows["parabolic"].solve_steady()
    assert np.array_equal(flows["brinkman"].velocity, flows["parabolic"].velocity)


@pytest.mark.parametrize("lam", [0.5, 3.0, 12.0])
def test_frozen_uniform_bed_in_a_smooth_slot_gives_the_brinkman_mean(lam):
    # grains at rest everywhere (v = 0), beta uniform, alpha = 0.8; a pressure drop dp over L. The fluid's
    # force from the grains is the gap-mean drag -beta V u per cell (the bed's), set from the current
    # velocity before each step. Steady: alpha G = (12 alpha mu / b²) phi u + beta u, i.e. the Brinkman
    # mean u = (alpha G / beta) (1 - T). The cells are uniform and the flow is along x only, so the
    # discrete steady state is that balance to rounding: the per-step contraction is
    # (1 - dt beta / (alpha rho)) / (1 + dt kappa phi / rho) <= 0.86 here (lam = 0.5), 250 steps reach 4e-17.
    b, alpha, dp, length = 2e-3, 0.8, 5.0, 0.012
    h = b / 2
    beta = alpha * MU * (lam / h) ** 2
    flow = _slot("brinkman", b=b, bc={"inlet": Pressure(dp), "outlet_main": Pressure(0.0)})
    k = flow.mesh.n_cells
    vol = flow.mesh.area * flow.mesh.aperture
    dt = min(1e-2, alpha * RHO / beta)
    flow.set_void_fraction(np.full(k, alpha))
    flow._alpha_prev = flow.alpha.copy()
    for _ in range(250):
        flow.set_void_fraction(np.full(k, alpha))
        flow.set_drag_density(np.full(k, beta))
        flow.set_particle_force(-beta * vol[:, None] * flow.velocity)
        flow.step(dt)
    g = dp / length
    t = np.tanh(lam) / lam
    want = alpha * g / beta * (1 - t)
    np.testing.assert_allclose(flow.velocity[:, 0], want, rtol=1e-9)
    assert np.abs(flow.velocity[:, 1:]).max() < 1e-12 * want
    np.testing.assert_allclose(flow.lam, lam, rtol=1e-14)
    # the wall shear output is (b/2) * friction * u = 6 mu phi u / b; the profile's mean is u
    phi = lam**2 * t / (3 * (1 - t))
    np.testing.assert_allclose(flow.wall_shear()[:, 0], 6 * MU * phi * want / b, rtol=1e-9)
    np.testing.assert_allclose(flow.friction(), 12 * MU * phi / b**2, rtol=1e-12)
    # the parabolic closure in the same bed passes more: its friction is the clean gap's
    par = _slot("parabolic", b=b, bc={"inlet": Pressure(dp), "outlet_main": Pressure(0.0)})
    par.set_void_fraction(np.full(k, alpha))
    par._alpha_prev = par.alpha.copy()
    for _ in range(250):
        par.set_particle_force(-beta * vol[:, None] * par.velocity)
        par.step(dt)
    assert np.all(par.velocity[:, 0] > flow.velocity[:, 0])


def test_grain_drag_spreads_like_the_source_and_state_resumes_bit_for_bit():
    # GapModel.set_grain_drag: beta = spread(K) / V per cell: three grains of K = 2e-5 kg/s in cell c give
    # beta_c = 6e-5 / V_c
    flow = _slot("brinkman")
    model = GapModel(flow)
    m = flow.mesh
    c = 7
    loc = model.locate(np.tile(m.centre[c], (3, 1)) + np.array([[0, 0.3e-3, 0], [0, -0.3e-3, 0], [0, 0, 0]]))
    assert np.all(loc.cell == c)
    model.set_grain_drag(loc, np.full(3, 2e-5))
    assert flow.drag_density[c] == pytest.approx(6e-5 / (m.area[c] * m.aperture[c]), rel=1e-15)
    assert np.count_nonzero(flow.drag_density) == 1
    model.set_grain_drag(None, None)
    assert not np.any(flow.drag_density)
    # a run with a changing beta, cut by state()/restore() (with the factorisation dropped at the same moment
    # in the uninterrupted run, as the run's checkpoints do), repeats itself bit for bit
    rng = np.random.default_rng(1)
    k = m.n_cells
    inputs = [(1 - 0.02 * rng.uniform(size=k), rng.uniform(0, 1e5, k), rng.normal(0, 1e-9, (k, 3)))
              for _ in range(10)]

    def advance(f, chunk):
        for alpha, beta, force in chunk:
            f.set_void_fraction(alpha)
            f.set_drag_density(beta)
            f.set_particle_force(force)
            f.step(2e-4)

    advance(flow, inputs[:5])
    saved = flow.state()
    flow.drop_factorisation()
    advance(flow, inputs[5:])
    other = _slot("brinkman")
    other.restore(saved)
    advance(other, inputs[5:])
    for name in ("pressure", "velocity", "u_link", "lam", "drag_density"):
        assert np.array_equal(getattr(flow, name), getattr(other, name)), name
    assert np.all(flow.lam > 0)


def test_closure_is_validated():
    with pytest.raises(ValueError, match=r"closure = 'plug' must be one of \('parabolic', 'brinkman'\)"):
        _slot("plug")
    with pytest.raises(ValueError, match="set_drag_density is for closure = 'brinkman'"):
        _slot("parabolic").set_drag_density(np.zeros(60))
    f = _slot("brinkman")
    with pytest.raises(ValueError, match=r"drag density of cell 3 is -1.0; it must be finite and >= 0"):
        beta = np.zeros(f.mesh.n_cells)
        beta[3] = -1.0
        f.set_drag_density(beta)
    with pytest.raises(ValueError, match="cell_exchange has the parabolic profile built in"):
        GapModel(f).cell_exchange(np.zeros((1, 3)), np.zeros((1, 3)), np.full(1, 3e-4), rho_f=RHO, mu_f=MU,
                                  floor=0.4, gravity=[0, 0, -9.81])


CONFIG = Path(__file__).parent / "data" / "tiny_run.toml"


def _config(tmp_path, name, extra):
    from transport.runconfig import load_config

    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', f'inlet_velocity = "0.3 m/s"\n{extra}')
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_config(path)


def test_config_gap_closure(tmp_path):
    assert _config(tmp_path, "default", "").fluid.gap_closure == "parabolic"
    assert _config(tmp_path, "b", 'gap_closure = "brinkman"').fluid.gap_closure == "brinkman"
    with pytest.raises(ValueError, match=r"fluid.gap_closure = 'plug' must be one of \('parabolic', 'brinkman'\)"):
        _config(tmp_path, "bad", 'gap_closure = "plug"')
    with pytest.raises(ValueError, match=r"fluid.gap_closure = 'brinkman' is for model = 'gap'"):
        _config(tmp_path, "vol", 'model = "volume"\ngap_closure = "brinkman"')


def test_brinkman_run_resumes_to_the_same_metrics(tmp_path):
    # the tiny run with the Brinkman closure (its grains in their own cells take the general coupling path):
    # a checkpoint carries beta and lam, so a resumed run ends as the uninterrupted one; and the closure acts
    from transport.cli import _geometry
    from transport.runner import run

    cfg = _config(tmp_path, "brinkman", 'gap_closure = "brinkman"')
    geo = _geometry(cfg)
    full = run(cfg, geo, tmp_path / "full", progress=False)
    run(cfg, geo, tmp_path / "cut", progress=False, duration=0.002)
    assert run(cfg, geo, tmp_path / "cut", progress=False, resume=True) == full
    run(_config(tmp_path, "parabolic", ""), geo, tmp_path / "par", progress=False)
    import csv

    def drops(folder):
        with open(folder / "timeseries.csv") as f:
            return [float(r["pressure_drop_Pa"]) for r in csv.DictReader(f)]

    assert drops(tmp_path / "full") != drops(tmp_path / "par")
