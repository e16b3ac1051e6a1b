"""The run's coupling step (``Simulation.couple`` / ``apply_fluid_forces``): momentum balance of the 3-D model,
lift and torque in the gap model (issue 5).

- volume model: the grains' fluid impulse over a fluid step is exactly minus the fluid's particle-source
  impulse (the drag taken implicitly by the fluid, seed 004 eqs. 4–5, and the grains' drag from the gathered
  velocity the fluid step ended with; ``transport.coupling.exchange``), with lift off and on;
- gap model: a grain held off the mid-plane of a planar slot, in the parabolic profile
  ``u = 1.5 ū (1 - 4ŷ²/b²)`` (vorticity ``12 ū ŷ / b²`` about the axis ``n × e_u``), gets the Saffman–Mei
  lift written out again here; a spinning grain at the mid-plane gets the Magnus lift and the rotational
  drag torque written out again here.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from transport.cli import _geometry
from transport.runconfig import load_config
from transport.runner import build_simulation

CONFIG = Path(__file__).parent / "data" / "tiny_run.toml"


def config(tmp_path, name, *, model="gap", lift=False, walls=None, spread=None):
    extra = "" if spread is None else f'\nspread = "{spread}"'
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"',
                                      f'inlet_velocity = "0.3 m/s"\nmodel = "{model}"\nlift = {str(lift).lower()}{extra}')
    if walls == "planar":
        text = text.replace('walls = "gaussian"\ncorr_length = "2 mm"\n', 'walls = "planar"\n')
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_config(path)


@pytest.fixture(scope="module")
def volume_geometry(tmp_path_factory):
    return _geometry(config(tmp_path_factory.mktemp("geo"), "volume", model="volume"))


@pytest.mark.parametrize("spread", ["gaussian", "diffusion"])
@pytest.mark.parametrize("lift", [False, True])
def test_volume_run_grain_impulse_is_minus_the_fluid_source_impulse(volume_geometry, tmp_path, lift, spread):
    # spread "diffusion": W = P S (coupling.diffusion), the spread M S M^-1 P^T its transpose, so the same
    # balance holds to rounding (free spheres without lift take the fused path, with lift the general one)
    sim = build_simulation(config(tmp_path, "volume", model="volume", lift=lift, spread=spread), volume_geometry)
    assert sim.fluid.implicit_drag and sim.fluid.spread_kind == spread
    while sim.dem.n_grains < 5:
        sim.step()
    # one coupling step, as Simulation.step does it (without the DEM run, outlets and injection, which
    # leave the external forces as they are but change the set of grains)
    sim.couple()
    sim.fluid.step(sim.dt)
    sim.apply_fluid_forces()
    d, s = sim.dem, sim.fluid.solver
    g = d.grains()
    buoyancy = -(sim.rho_f * 4.0 / 3.0 * np.pi * g["radius"] ** 3)[:, None] * d.gravity[None, :]
    held = np.concatenate([d.fext[d.body < 0], d.bfext[:, :3]])  # what the DEM applies over the sub-steps
    # the DEM applies an external force set before run() from the first half kick on: n_sub dt_DEM f exactly
    grains = sim.n_sub * d.dt * (held - buoyancy).sum(axis=0)
    V = s.mesh.cell_volume
    fluid = sim.dt * np.sum(V[:, None] * (s.source_explicit - s.source_implicit[:, None] * s.U), axis=0)
    scale = np.abs(grains).max()
    assert scale > 0 and grains[0] > 0  # the flow carries the grains along +x
    assert np.any(s.source_implicit > 0)  # the fluid took the drag implicitly
    # rounding only: sums over ~1e3 cells and a few grains, ~1e-15 relative; 1e-12 leaves room
    assert np.abs(grains + fluid).max() <= 1e-12 * scale
    assert np.allclose(sim.last_exchange, held - buoyancy, rtol=0, atol=1e-14 * np.abs(held).max())
    if lift:
        assert np.any(d.text != 0)  # the rotational drag torque reached the DEM


@pytest.fixture(scope="module")
def slot(tmp_path_factory):
    """A planar slot (b = 2 mm main aperture, mid-surface y = 0) with lift on, its steady flow (ū = 0.3 m/s)."""
    cfg = config(tmp_path_factory.mktemp("slot"), "slot", lift=True, walls="planar")
    return cfg, _geometry(cfg)


def held_grain(slot, pos, vel, omega):
    """The exchange force (n, 3) [N] on one grain with lift on and off, and the DEM's external torque on it."""
    cfg, geo = slot
    sim = build_simulation(cfg, geo)
    sim.fluid.flow.solve_steady()
    sim.dem.insert_spheres(np.array([pos]), np.array([vel]), np.array([omega]), np.array([0.3e-3]))
    out = {}
    for lift in (False, True):
        sim.lift = lift
        sim.couple()
        sim.apply_fluid_forces()
        out[lift] = sim.last_exchange[0].copy()
    loc = sim.fluid.locate(np.array([pos]))
    return out, sim.dem.text[0].copy(), sim.fluid.flow.velocity[loc.cell[0]], sim.fluid.flow.mesh.aperture[loc.cell[0]]


def test_gap_saffman_lift_points_to_the_mid_plane_and_matches_the_law(slot):
    cfg, _ = slot
    rho, mu, d = cfg.fluid.density, cfg.fluid.viscosity, 0.6e-3
    y = 0.4e-3  # above the mid-plane y = 0
    u_bar = 0.3
    g_hand = 12.0 * u_bar * y / 2e-3**2  # 360 1/s, vorticity along +z (-du_x/dy)
    # the grain spins with the fluid (omega_p = curl u / 2: no relative rotation, so no Magnus, no torque)
    # and moves at 0.35 m/s along x, lagging the local fluid 1.5 * 0.3 * (1 - 4 * 0.16) = 0.378 m/s
    f, torque, u_cell, b = held_grain(slot, [8e-3, y, 5e-3], [0.35, 0.0, 0.0], [0.0, 0.0, 0.5 * g_hand])
    assert b == 2e-3 and np.allclose(u_cell, [u_bar, 0, 0], atol=1e-9)
    lift = f[True] - f[False]
    # the law by hand (seed 003 eq. 15, Mei 1992): slip s = 0.028 m/s, G = 360 1/s
    s = 1.5 * u_bar * (1 - (2 * y / 2e-3) ** 2) - 0.35
    re_p = rho * d * s / mu                       # 3.354
    re_s = rho * d**2 * g_hand / mu               # 25.87
    beta = re_s / (2 * re_p)
    f_mei = (1 - 0.3314 * math.sqrt(beta)) * math.exp(-re_p / 10) + 0.3314 * math.sqrt(beta)  # Re_p <= 40
    c_ls = 4.1126 / math.sqrt(re_s) * f_mei
    magnitude = c_ls * rho * math.pi / 8 * d**3 * s * g_hand
    # u_rel x omega = (s, 0, 0) x (0, 0, G) = (0, -s G, 0): at positive slip (the grain lags the fluid) the
    # lift points down the velocity gradient's opposite, to the faster fluid: towards the mid-plane, -y here
    assert lift[1] == pytest.approx(-magnitude, rel=1e-6)
    assert abs(lift[0]) < 1e-9 * magnitude and abs(lift[2]) < 1e-9 * magnitude
    assert np.abs(torque).max() < 1e-12 * magnitude * d
    # mirrored below the mid-plane, the lift mirrors: again towards y = 0
    f, _, _, _ = held_grain(slot, [8e-3, -y, 5e-3], [0.35, 0.0, 0.0], [0.0, 0.0, -0.5 * g_hand])
    assert (f[True] - f[False])[1] == pytest.approx(magnitude, rel=1e-6)


def test_gap_magnus_lift_and_torque_of_a_spinning_grain(slot):
    cfg, _ = slot
    rho, mu, d = cfg.fluid.density, cfg.fluid.viscosity, 0.6e-3
    w = 200.0  # spin about +z [rad/s]; at the mid-plane the profile has no vorticity, so Omega = -w z
    f, torque, _, _ = held_grain(slot, [8e-3, 0.0, 5e-3], [0.0, 0.0, 0.0], [0.0, 0.0, w])
    lift = f[True] - f[False]
    s = 1.5 * 0.3                                 # the grain at rest on the mid-plane: slip 0.45 m/s along +x
    re_p = rho * d * s / mu                       # 53.9
    re_r = rho * d**2 * w / mu                    # 14.4
    c_lr = 0.45 + (re_r / re_p - 0.45) * math.exp(-0.05684 * re_r**0.4 * re_p**0.3)
    magnitude = math.pi / 8 * d**2 * rho * c_lr * s * s  # |Omega x u_rel| / |Omega| = s
    # Omega x u_rel = (0, 0, -w) x (s, 0, 0) = (0, -w s, 0): the grain moves along -x relative to the fluid
    # and spins about +z, so it is lifted along omega_p x (u_p - u_f) = -y (Rubinow & Keller's sense)
    assert lift[1] == pytest.approx(-magnitude, rel=1e-6)
    assert abs(lift[0]) < 1e-9 * magnitude and abs(lift[2]) < 1e-9 * magnitude
    # rotational drag torque, Stokes below Re_r = 32: pi mu d³ Omega, against the spin
    assert torque == pytest.approx([0.0, 0.0, -math.pi * mu * d**3 * w], rel=1e-12, abs=1e-30)


def test_clump_lift_acts_at_the_centre_with_the_body_spin(tmp_path):
    # lift on a clump: the volume-equivalent sphere at its centre, spinning with the body; the torque goes to
    # the body's external torque (DEM.bfext[:, 3:]), the force with the drag to bfext[:, :3]
    from transport.coupling.lift import rotational_drag_torque

    config(tmp_path, "clumps", lift=True)
    text = (tmp_path / "clumps.toml").read_text().replace('shapes = ["S3"]', 'shapes = ["S1"]')
    (tmp_path / "clumps.toml").write_text(text)
    cfg = load_config(tmp_path / "clumps.toml")
    sim = build_simulation(cfg, _geometry(cfg))
    while len(sim.dem.bmass) < 3:
        sim.step()
    for _ in range(5):
        sim.step()  # let the clumps pick up some spin on the walls and in the flow
    d = sim.dem
    spin = d.omega[d.bmember[d.bstart[:-1]]]
    for b in range(len(d.bmass)):  # the members of a body share its angular velocity
        assert np.all(d.omega[d.bmember[d.bstart[b]:d.bstart[b + 1]]] == spin[b])
    loc = sim.fluid.locate(d.grains()["position"])
    sim.couple()
    sim.apply_fluid_forces()
    r_eq = np.cbrt(3.0 * d.bvolume / (4.0 * np.pi))
    nf = int(np.sum(d.body < 0))
    vort = sim.fluid.vorticity_at(loc)[nf:]
    expected = rotational_drag_torque(2 * r_eq, vort, spin, cfg.fluid.density, cfg.fluid.viscosity)
    assert np.abs(expected).max() > 0
    assert np.array_equal(d.bfext[:, 3:], expected)


def test_gap_model_gaussian_spread_keeps_totals_and_balances(tmp_path):
    # fluid.spread = "gaussian": the gap model spreads with the 3-D model's kernel (rows of W sum to 1, so the
    # totals are kept) and gathers the gap-averaged velocity with the same weights
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\nspread = "gaussian"')
    path = tmp_path / "spread.toml"
    path.write_text(text)
    cfg = load_config(path)
    sim = build_simulation(cfg, _geometry(cfg))
    assert sim.fluid.kernel_width == pytest.approx(1.5 * 0.6e-3)
    while sim.dem.n_grains < 5:
        sim.step()
    g = sim.dem.grains()
    loc = sim.fluid.locate(g["position"])
    assert loc.weights is not None and np.allclose(np.asarray(loc.weights.sum(axis=1)).ravel(), 1.0, atol=1e-14)
    assert (loc.weights > 0).sum(axis=1).min() > 1  # spread over more than the grain's own cell
    vals = np.random.default_rng(0).normal(size=(len(g["mass"]), 3))
    assert np.allclose(sim.fluid.spread(loc, vals).sum(axis=0), vals.sum(axis=0), rtol=0, atol=1e-14)
    # a uniform cell field gathers to itself; the profile uses the kernel-mean velocity
    u = sim.fluid.flow.velocity
    assert np.allclose(sim.fluid.gather(loc, np.ones(sim.fluid.n_cells)), 1.0, atol=1e-14)
    from transport.gap.laws import parabolic_velocity
    expect = parabolic_velocity(loc.weights @ u, loc.y_hat, sim.fluid.flow.mesh.aperture[loc.cell])
    assert np.array_equal(sim.fluid.velocity_at(loc), expect)


def test_spread_is_validated(tmp_path):
    text = CONFIG.read_text().replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\nspread = "wide"')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match="fluid.spread"):
        load_config(path)


def _held_numbers(sim):
    h = sim._held
    return (sim.fluid.flow.alpha.copy(), sim.fluid.flow.particle_force.copy(), h["exchange"].copy(), h["k"].copy(),
            h["loc"].cell.copy(), h["loc"].y_hat.copy())


@pytest.mark.parametrize("pressure_force", [False, True])
def test_fused_gap_coupling_is_the_general_path_bit_for_bit(tmp_path, pressure_force):
    # free spheres in their own cells, no lift: Simulation.couple takes GapModel.cell_exchange (three passes
    # over arrays); the numbers are those of locate / spread / gather / velocity_at / drag_coefficients, to the bit,
    # and so are the DEM's external forces apply_fluid_forces sets (with model A's -V_p grad p too)
    import numba

    cfg = config(tmp_path, "fused", walls="planar")
    sim = build_simulation(cfg, _geometry(cfg))
    sim.pressure_force = pressure_force
    while sim.dem.n_grains < 40:
        sim.step()
    rng = np.random.default_rng(2)
    sim.dem.vel[:] += rng.normal(0, 0.02, sim.dem.vel.shape)
    # radii of a spread (numpy's r ** 3 and libm's pow differ in the last bit for some: the volumes come from numpy)
    sim.dem.radius[:] *= rng.uniform(0.8, 1.2, len(sim.dem.radius))
    assert sim._fused()
    runs = {}
    for name, fused, threads in (("general", False, None), ("fused", True, 1), ("fused2", True, 2)):
        sim._fused = lambda fused=fused: fused
        if threads:
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        sim._hint = None if name != "fused2" else sim._hint  # the second fused run starts from a hint
        sim.couple()
        numbers = _held_numbers(sim)
        sim.apply_fluid_forces()
        runs[name] = numbers + (sim.dem.fext.copy(),)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b, c in zip(runs["general"], runs["fused"], runs["fused2"]):
        assert np.array_equal(a, b) and np.array_equal(b, c)
    assert np.abs(runs["fused"][2]).max() > 0


def _volume_grains_and_pass(sim, *, csr: bool):
    """3000 grains of mixed radii near the 3-D model's cell centres, with random velocities, and the fluid's
    velocity a non-uniform field, another after the "step" (set by hand, so that every run sees the same):
    ``(once, rng)``, ``once(fused)`` one couple / apply pass by the fused or the general path, returning the
    numbers it made (``csr``: the kernel matrix's arrays too)."""
    s = sim.fluid.solver
    rng = np.random.default_rng(7)
    n = 3000
    centre = s.mesh.cell_centre
    pos = centre[rng.integers(0, len(centre), n)] + rng.normal(0, 0.3e-3, (n, 3))
    radius = rng.uniform(0.25e-3, 0.35e-3, n)
    sim.dem.insert_spheres(pos, rng.normal(0, 0.05, (n, 3)), np.zeros((n, 3)), radius)
    assert sim._fused() and sim.dem.n == n
    u0 = 0.3 * rng.uniform(0.5, 1.5, s.U.shape)
    u1 = u0 + rng.normal(0, 0.02, s.U.shape)
    p1 = 100.0 * rng.uniform(size=len(centre))  # the pressure after the "step": a gradient for -V_p grad p

    def once(fused):
        sim._fused = lambda: fused
        s.U = u0.copy()
        sim.couple()
        loc = sim._held["kernel"].loc if fused else sim._held["loc"]
        k = sim._held["kernel"].k if fused else sim._held["k"]
        numbers = (s.alpha.copy(), s.source_implicit.copy(), s.source_explicit.copy(), k.copy(), loc.cell.copy())
        if csr:
            numbers += (loc.weights.indptr.copy(), loc.weights.indices.copy(), loc.weights.data.copy())
        s.U = u1.copy()
        s.p = p1.copy()
        sim.apply_fluid_forces()
        return numbers + (sim.dem.fext.copy(), sim.last_exchange.copy())

    return once, rng


@pytest.mark.parametrize("pressure_force", [False, True])
def test_fused_volume_coupling_is_the_general_path_bit_for_bit(volume_geometry, tmp_path, pressure_force):
    # free spheres, no lift, the 3-D model: Simulation.couple takes VolumeModel.kernel_exchange (the kernel rows,
    # a transpose and three passes) and apply_fluid_forces VolumeModel.kernel_forces; the numbers are those of
    # locate / spread / gather / velocity_at / drag_coefficients / momentum_split and scipy's sparse products,
    # to the bit, at one thread and at two. 3000 grains (above SERIAL_BELOW, so the passes run in parallel)
    # near the cell centres, with random velocities; the fluid's velocity a non-uniform field, another one
    # after the "step" (set by hand, so that every run sees the same)
    sim = build_simulation(config(tmp_path, "fusedv", model="volume"), volume_geometry)
    sim.pressure_force = pressure_force  # model A's -V_p grad p in the forces (the same bits in both paths)
    once, rng = _volume_grains_and_pass(sim, csr=True)

    import numba

    general = once(False)
    fused = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):  # two where numba has them
        numba.set_num_threads(threads)
        try:
            fused.append(once(True))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    del sim._fused
    for a, b, c in zip(general, *fused):
        assert np.array_equal(a, b) and np.array_equal(b, c)
    assert general[0].min() < 1.0 and general[1].max() > 0 and np.abs(general[-1]).max() > 0


@pytest.mark.parametrize("pressure_force", [False, True])
def test_fused_volume_diffusion_coupling_is_the_general_path_bit_for_bit(volume_geometry, tmp_path, pressure_force):
    # spread = "diffusion": VolumeModel.kernel_exchange / kernel_forces (the grains' cells, deposits, sweeps, the
    # drag at S alpha and S U) against Simulation.couple's general path through DiffusionWeights (locate, spread,
    # gather, velocity_at, drag_coefficients, momentum_split), to the bit, at one thread and at two; the fused
    # runs with the track of the cells (the last call's, with some grains moved past their margins) and without
    sim = build_simulation(config(tmp_path, "fusedd", model="volume", spread="diffusion"), volume_geometry)
    sim.pressure_force = pressure_force  # model A's -V_p grad p in the forces (the same bits in both paths)
    once, rng = _volume_grains_and_pass(sim, csr=False)
    centre = sim.fluid.solver.mesh.cell_centre

    import numba

    general = once(False)
    fused = []
    for threads, track in ((1, None), (min(2, numba.config.NUMBA_NUM_THREADS), "kept"), (1, "moved")):
        numba.set_num_threads(threads)
        if track is None:
            sim._candidates = None
        elif track == "moved":  # the track was made at other positions: some grains moved past their margins
            t = sim._candidates
            sim._candidates = type(t)(t.ref + rng.normal(0, 0.4e-3, t.ref.shape), t.cell, t.margin, t.grid)
        try:
            fused.append(once(True))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    del sim._fused
    for a, *b in zip(general, *fused):
        assert all(np.array_equal(a, x) for x in b)
    assert general[0].min() < 1.0 and general[1].max() > 0 and np.abs(general[-1]).max() > 0
    # the cells are the nearest centres (brute force)
    own = np.argmin(((sim.dem.pos[:, None, :] - centre[None]) ** 2).sum(axis=2), axis=1)
    assert np.array_equal(general[4], own)


def test_volume_spread_is_validated(tmp_path):
    # [fluid] spread: "gaussian" (default) or "diffusion" for the volume model, "cell" or "gaussian" for the gap model
    assert config(tmp_path, "d", model="volume").fluid.spread == "gaussian"
    assert config(tmp_path, "d", model="volume", spread="diffusion").fluid.spread == "diffusion"
    for model, bad in (("volume", "cell"), ("volume", "wide"), ("gap", "diffusion")):
        with pytest.raises(ValueError, match=f"fluid.spread = '{bad}' must be one of .* for model = '{model}'"):
            config(tmp_path, "bad", model=model, spread=bad)


def test_locate_hint_is_only_a_shortcut(tmp_path):
    # any hint (right, wrong, out of range, none) gives the nearest centre by brute force (ties: lower index)
    cfg = config(tmp_path, "hint", walls="planar")
    sim = build_simulation(cfg, _geometry(cfg))
    m = sim.fluid.flow.mesh
    rng = np.random.default_rng(5)
    lo, hi = m.centre.min(axis=0) - 1e-3, m.centre.max(axis=0) + 1e-3
    p = rng.uniform(lo, hi, (4000, 3))
    p[:100] = m.centre[rng.integers(0, m.n_cells, 100)]  # on centres, and half-way between two (ties)
    p[100:200] = 0.5 * (m.centre[rng.integers(0, m.n_cells, 100)] + m.centre[rng.integers(0, m.n_cells, 100)])
    d2 = ((p[:, None, :] - m.centre[None, :, :]) ** 2).sum(axis=2)
    want = np.argmin(d2, axis=1)
    for hint in (None, want, rng.integers(-5, m.n_cells + 5, len(p)), np.roll(want, 1), want[:10]):
        assert np.array_equal(sim.fluid.locate(p, hint=hint).cell, want)
    # 4000 grains (above SERIAL_BELOW): the fused passes give the same bits on one thread and on two
    import numba

    u_p, radius = rng.normal(0, 0.01, p.shape), np.full(len(p), 0.3e-3)
    out = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        ex = sim.fluid.cell_exchange(p, u_p, radius, rho_f=1000.0, mu_f=1e-3, floor=0.35, gravity=[0, 0, -9.81],
                                     hint=want)
        out.append((ex.loc.cell, ex.loc.y_hat, ex.alpha, ex.k, ex.exchange, ex.force, ex.source))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert all(np.array_equal(a, b) for a, b in zip(*out))
    assert np.array_equal(out[0][0], want)


def test_lift_run_reports_its_out_of_range_share_and_resumes(tmp_path):
    # [fluid] lift = true: metrics.json says how many lift evaluations there were and which share of them fell
    # outside the Saffman-Mei, Oesterle-Bui Dinh and Dennis fitted ranges; the counts ride in the checkpoint,
    # so a resumed run reports the same numbers
    from transport.runner import run

    cfg = config(tmp_path, "lift", lift=True)
    geo = _geometry(cfg)
    full = run(cfg, geo, tmp_path / "full", progress=False)
    share = full["lift_out_of_range"]
    assert share["evaluations"] > 0
    assert all(0.0 <= share[k] <= 1.0 for k in ("saffman", "magnus", "torque"))
    run(cfg, geo, tmp_path / "cut", progress=False, duration=0.002)
    assert run(cfg, geo, tmp_path / "cut", progress=False, resume=True) == full
    off = run(config(tmp_path, "nolift"), geo, tmp_path / "off", progress=False)
    assert "lift_out_of_range" not in off
