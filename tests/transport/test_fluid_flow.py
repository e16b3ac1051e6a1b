"""Fluid solver against analytic flows: plane Poiseuille (order, cubic law), PISO start-up, continuity,
the flow split of an X-junction, and a tetrahedral slot (slow tier)."""

import numpy as np
import pytest

from transport.fluid import FluidSolver, slot_mesh
from transport.fluid.verify import (
    FLUID_CASES, cubic_law, cubic_law_ratios, junction_split, poiseuille_convergence, poiseuille_flow_rate,
    startup_flow_rate,
)


def test_poiseuille_second_order():
    """Q_h / Q - 1 = 2 / N^2 exactly (derivation in transport.fluid.verify's docstring: the wall-cell offset
    G h^2 / 8 mu plus the midpoint-rule excess G w h^2 / 24 mu, times 12 mu / (G w^3))."""
    slope, err = poiseuille_convergence((4, 8, 16))
    assert abs(slope - 2.0) <= 0.2  # issue: slope 2 +- 0.2 over N = 4, 8, 16
    assert np.allclose(err, 2.0 / np.array([4, 8, 16]) ** 2, rtol=1e-9, atol=0)


def test_poiseuille_n10_is_two_percent():
    """At N = 10 the scheme's error is 2 / 10^2 = 2.0 % (the issue's 'within 2 %' is met with no margin)."""
    ratio, cont = poiseuille_flow_rate(10)
    assert ratio - 1.0 == pytest.approx(0.02, rel=1e-9)
    assert cont < 1e-8


def test_cubic_law_three_apertures():
    """w = 0.8, 1.2, 1.6 mm at a 0.08 mm cell (N = 10, 15, 20): each within 3 % of w^3 dp H / (12 mu L), and
    log Q against log w has slope 3 to within the spread of the 2/N^2 errors."""
    w = np.array([0.8e-3, 1.2e-3, 1.6e-3])
    ratios = cubic_law_ratios(tuple(w))
    assert np.all(np.abs(ratios - 1) <= 0.03)
    # Q per unit height ~ ratio * w^3; the fitted exponent deviates by d ln(ratio) / d ln(w) (< 0.04 here)
    exponent = np.polyfit(np.log(w), np.log(ratios * w**3), 1)[0]
    assert abs(exponent - 3.0) < 0.04


def test_velocity_inlet_gives_its_flow_rate_and_linear_pressure():
    """A flow-rate inlet: Q is imposed to round-off; downstream of the entrance the pressure falls as
    12 mu Q / (w^3 H) per metre (cubic law, corrected by the scheme's 1 + 2/N^2)."""
    w, n = 1e-3, 8
    h = w / n
    m = slot_mesh(60 * h, w, n, n_along=60)
    q = 2e-11
    s = FluidSolver(m, 1000.0, 1e-3, inlet_flow_rate=q)
    r = s.solve_steady()
    assert r.converged and r.continuity < 1e-8
    rates = s.flow_rates()
    assert rates["inlet"] == pytest.approx(-q, rel=1e-12)
    assert rates["outlet_main"] == pytest.approx(q, rel=1e-10)
    x = m.cell_centre[:, 0]
    tail = x > 30 * h  # the plug inflow develops within a few apertures
    slope = np.polyfit(x[tail], s.p[tail], 1)[0]
    expected = -12e-3 * q / (w**3 * h) / (1 + 2 / n**2)
    assert slope == pytest.approx(expected, rel=1e-3)


def test_piso_startup_against_series():
    """Pressure step from rest: PISO Q(0.1 tau) within 2 % of 1 - 96/pi^4 sum exp(-n^2 pi^2 t/tau)/n^4
    (implicit Euler with 100 steps: first-order error ~ dt pi^2 / tau / 2 = 0.5 %)."""
    ratio, cont = startup_flow_rate(0.1)
    assert abs(ratio - 1.0) < 0.02
    assert cont < 1e-8  # issue: continuity < 1e-8 relative, every step


def test_piso_continuity_every_step():
    check = FLUID_CASES["continuity_piso"]()
    assert check.ok, check


def test_piso_reaches_the_steady_solution():
    """dt-independence of the steady state (Rhie–Chow with the ddt correction): PISO marched to steady
    matches the coupled steady solve's flow rate to 1e-6."""
    w, n, mu = 1e-3, 6, 0.1
    h = w / n
    m = slot_mesh(8 * h, w, n, n_along=8)
    a = FluidSolver(m, 1000.0, mu, inlet_pressure=1.0)
    a.solve_steady()
    b = FluidSolver(m, 1000.0, mu, inlet_pressure=1.0)
    tau = 1000.0 * w**2 / mu
    for _ in range(60):
        b.step(tau / 4)  # 15 tau: exp(-pi^2 15) transient left
    assert b.flow_rates()["outlet_main"] == pytest.approx(a.flow_rates()["outlet_main"], rel=1e-6)


def test_x_junction_split_matches_resistor_network():
    """Equal plane slots at Re = 0.04: the outlets share the inflow as 1/L_i / sum 1/L_j within 3 %."""
    measured, predicted, cont, re = junction_split()
    assert re < 0.1
    assert np.all(np.abs(measured / predicted - 1) <= 0.03)
    assert measured.sum() == pytest.approx(1.0, rel=1e-9)  # all the inflow leaves through the outlets
    assert cont < 1e-8


def test_unstable_dt_is_an_error():
    m = slot_mesh(8e-4, 1e-3, 4, n_along=4)
    s = FluidSolver(m, 1000.0, 1e-3, inlet_velocity=1.0, max_courant=1.0)
    with pytest.raises(ValueError, match="Courant"):
        s.step(1.0)


def _tet_box(path, L, w, H, size):
    """A gmsh tetrahedral box: inlet x = 0, outlet_main x = L, wall_main y = 0, w, symmetry z = 0, H."""
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("box")
        gmsh.model.occ.addBox(0, 0, 0, L, w, H)
        gmsh.model.occ.synchronize()
        groups = {}
        for dim, tag in gmsh.model.getEntities(2):
            c = gmsh.model.occ.getCenterOfMass(dim, tag)
            name = ("inlet" if abs(c[0]) < 1e-12 else "outlet_main" if abs(c[0] - L) < 1e-12 else
                    "wall_main" if abs(c[1]) < 1e-12 or abs(c[1] - w) < 1e-12 else "symmetry")
            groups.setdefault(name, []).append(tag)
        for k, (name, tags) in enumerate(groups.items()):
            gmsh.model.addPhysicalGroup(2, tags, k + 1, name)
        gmsh.model.addPhysicalGroup(3, [1], 100, "fluid")
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.model.mesh.generate(3)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def test_piso_on_tetrahedra_damps_a_perturbation(tmp_path):
    """No driving, a random velocity field of 1e-6 m/s on tetrahedra with symmetry planes: the discrete
    Stokes operator is dissipative, so PISO must damp it: two correctors at a largest viscous number
    mu dt/(rho h^2) of 1 and four at 5 (h = cube root of the smallest cell volume). Both held only once
    the symmetry planes' normal term went implicit into the predictor."""
    pytest.importorskip("gmsh")
    from transport.fluid import read_fv_mesh

    path = tmp_path / "box.msh"
    _tet_box(path, 2e-3, 1e-3, 1e-3, 0.25e-3)
    m = read_fv_mesh(path)
    h_min = np.cbrt(m.cell_volume.min())
    for n_corr, viscous in ((2, 1.0), (4, 5.0)):
        s = FluidSolver(m, 1000.0, 0.1, inlet_pressure=0.0, n_correctors=n_corr, max_courant=1e9)
        s.U = np.random.default_rng(0).standard_normal(s.U.shape) * 1e-6
        dt = viscous * 1000.0 * h_min**2 / 0.1
        for _ in range(30):
            info = s.step(dt)
        assert info.viscous == pytest.approx(viscous, rel=1e-9)
        # measured: 1e-8 (two correctors) and 2e-12 (four) after 30 steps; two correctors at a viscous
        # number of 2 grew from 7e-8 to 4e-7 over the last 20 steps instead (the PISO splitting limit)
        assert np.abs(s.U).max() < 5e-8  # decayed 20-fold from its start
        assert info.continuity < 1e-8


@pytest.mark.slow
def test_tetrahedral_slot(tmp_path):
    """The same plane Poiseuille flow on ~4400 gmsh tetrahedra (about the cell count of the hexahedral
    N = 10 slot of the same box, 4000 cells): measured Q error -5.1 % (hex: +2.0 %); asserted below 10 %."""
    pytest.importorskip("gmsh")
    from transport.fluid import read_fv_mesh

    w, L, H = 1e-3, 4e-3, 1e-3
    path = tmp_path / "box.msh"
    _tet_box(path, L, w, H, 0.17 * w)
    m = read_fv_mesh(path)
    s = FluidSolver(m, 1000.0, 1e-3, inlet_pressure=1.0)
    r = s.solve_steady(method="simplec", tol=1e-8, max_iterations=3000)
    assert r.converged and r.continuity < 1e-8
    err = s.flow_rates()["outlet_main"] / cubic_law(w, 1.0, H, L, 1e-3) - 1
    print(f"tetrahedra {m.n_cells}: Q error {err:+.4f}")
    assert abs(err) < 0.10


def _duct_flow_rate(w, H, dp, L, mu):
    """Laminar flow rate of a w x H rectangular duct (w <= H), the exact series (White 2006,
    *Viscous Fluid Flow*, eq. 3-48): Q = w^3 H dp/(12 mu L) [1 - 192 w/(pi^5 H) sum_odd tanh(n pi H/2w)/n^5]."""
    n = np.arange(1, 400, 2)
    return cubic_law(w, dp, H, L, mu) * (1 - 192 * w / (np.pi**5 * H) * np.sum(np.tanh(n * np.pi * H / (2 * w)) / n**5))


def test_prism_duct_from_roughfrac_msh_converges(tmp_path):
    """roughfrac's layered prism mesh of a smooth 10 x 4 x 1 mm slot (walls at the z ends too: a duct),
    read from its .msh and solved with SIMPLEC, against the exact duct series. Halving the cells in
    every direction (1 mm / 4 layers -> 0.5 mm / 8 layers) cut the error from +21.2 % to +6.0 %:
    observed order 1.82 on these coarse prisms (asserted: 2 +- 0.3; the hex study's 2 +- 0.2 is
    the asymptotic case)."""
    from roughfrac.layered import layered_segment_mesh, write_layered_msh
    from roughfrac.walls import planar_walls

    from transport.fluid import read_fv_mesh

    L, H, w, mu = 0.01, 0.004, 0.001, 1e-3
    errors = []
    for spacing, layers in ((1e-3, 4), (0.5e-3, 8)):
        path = tmp_path / f"duct{layers}.msh"
        write_layered_msh(layered_segment_mesh(planar_walls(L, H, w, spacing), layers), path)
        m = read_fv_mesh(path)
        assert m.cell_type_counts() == {"wedge": m.n_cells}
        s = FluidSolver(m, 1000.0, mu, inlet_pressure=1.0)
        r = s.solve_steady(tol=1e-9, max_iterations=2000)
        assert r.converged and r.continuity < 1e-8
        errors.append(s.flow_rates()["outlet_main"] / _duct_flow_rate(w, H, 1.0, L, mu) - 1)
    order = np.log2(errors[0] / errors[1])
    assert abs(order - 2.0) <= 0.3


def test_diverging_piso_is_reported():
    """A Courant number that more than doubles past max_courant in one step (here: fluxes scaled by 10 after
    a step at Courant 0.02) is reported as divergence, not as a dt that is merely too large."""
    m = slot_mesh(8e-4, 1e-3, 4, n_along=4)
    s = FluidSolver(m, 1000.0, 1e-3, inlet_velocity=0.1, max_courant=0.1)
    s.step(1e-4)
    s.mass_flux *= 10  # as a diverging step would leave it
    with pytest.raises(FloatingPointError, match="diverging"):
        s.step(1e-4)
