"""Injection: loading units, the inlet check, stages, sequences and the injector's mass ledger."""

import math

import numpy as np
import pytest

from transport.injection import (
    PPG,
    RSA_JAMMING_FRACTION,
    SHAPES,
    Injector,
    Stage,
    build_sequence,
    check_inlet_loading,
    clean_rate,
    grain_mass,
    kg_per_m3_from_ppg,
    loading_from_volume_fraction,
    ppg_from_kg_per_m3,
    slurry_rate,
    solid_volume_fraction,
)

RHO = 2650.0  # kg/m³, quartz: an explicit choice (003 gives no density; notes 003 §5.1 assume the same)


def test_ppg_from_the_unit_definitions():
    # 1 lb = 0.45359237 kg; 1 US gal = 231 in³ with 1 in = 0.0254 m (both exact by definition)
    per_ppg = 0.45359237 / (231 * 0.0254**3)
    assert PPG == pytest.approx(per_ppg, rel=1e-15)
    # 003 Table 3: 0.84 lb/gal; notes 003 §5.1 give 100.65 kg/m³ (4 significant figures)
    assert kg_per_m3_from_ppg(0.84) == pytest.approx(0.84 * per_ppg, rel=1e-15)
    assert round(kg_per_m3_from_ppg(0.84), 2) == 100.65
    assert ppg_from_kg_per_m3(kg_per_m3_from_ppg(0.84)) == pytest.approx(0.84, rel=1e-15)
    with pytest.raises(ValueError, match=r"loading_ppg = -1.0 must be .* >= 0 \[lb/gal\]"):
        kg_per_m3_from_ppg(-1)


def test_volume_fraction_and_rates_of_pounds_added_per_clean_gallon():
    c = kg_per_m3_from_ppg(0.84)
    # proppant added to 1 m³ of clean fluid occupies c/rho more: phi = (c/rho) / (1 + c/rho)
    phi = solid_volume_fraction(c, RHO)
    assert phi == pytest.approx((c / RHO) / (1 + c / RHO), rel=1e-15)
    assert round(phi, 4) == 0.0366  # notes 003 §5.1 table, ppa column at 2650 kg/m³
    q_c = 4e-5  # m³/s: 0.2 m/s through the 0.1 m x 2 mm inlet (notes 003 §5.2)
    q_s = slurry_rate(q_c, c, RHO)
    assert (q_s - q_c) / q_s == pytest.approx(phi, rel=1e-12)  # solids volume / slurry volume
    assert clean_rate(q_s, c, RHO) == pytest.approx(q_c, rel=1e-15)
    assert loading_from_volume_fraction(phi, RHO) == pytest.approx(c, rel=1e-12)


def test_inlet_check_passes_the_reference_loading_and_names_an_excess():
    c = kg_per_m3_from_ppg(0.84)
    assert check_inlet_loading(c, RHO, max_volume_fraction=RSA_JAMMING_FRACTION) == solid_volume_fraction(c, RHO)
    c_max = loading_from_volume_fraction(0.3, RHO)  # 1135.7 kg/m³ = 9.48 lb/gal
    check_inlet_loading(c_max * (1 - 1e-12), RHO, max_volume_fraction=0.3)
    with pytest.raises(ValueError, match=r"cannot carry loading = 1200 kg/m³ \(10.01 lb/gal\).*"
                                         r"exceeds the maximum 0.3; allowed loading range \[0, 1135.7\d*\] kg/m³"):
        check_inlet_loading(1200.0, RHO, max_volume_fraction=0.3)
    with pytest.raises(ValueError, match="max_volume_fraction = 1.5 must lie in"):
        check_inlet_loading(c, RHO, max_volume_fraction=1.5)


def test_shapes_are_the_clump_builtins():
    from transport.dem.clumps import BUILTIN_SPHERICITY

    assert set(SHAPES) == set(BUILTIN_SPHERICITY)


def test_stage_validation_names_the_field():
    with pytest.raises(ValueError, match=r"size_fractions = \(0.5, 0.6\) must sum to 1"):
        Stage(100.0, (4e-4, 6e-4), (0.5, 0.6))
    with pytest.raises(ValueError, match=r"shapes = .*'S4'.* must be distinct names among \('S1', 'S2', 'S3'\)"):
        Stage(100.0, (6e-4,), shapes=("S4",))
    with pytest.raises(ValueError, match=r"give duration \(1.0 s\) or clean_volume \(0.001 m³\), not both"):
        Stage(100.0, (6e-4,), duration=1.0, clean_volume=1e-3)
    with pytest.raises(ValueError, match=r"diameters = .* must be one or more finite numbers > 0 \[m\]"):
        Stage(100.0, (-6e-4,))
    with pytest.raises(ValueError, match="stage 0 .* is open-ended; only the last stage may be"):
        Injector([Stage(100.0, (6e-4,)), Stage(100.0, (8e-4,))], RHO)
    with pytest.raises(TypeError):  # the density is never defaulted
        Injector([Stage(100.0, (6e-4,))])  # type: ignore[call-arg]


def _run(injector, rates, dts, seed):
    rng = np.random.default_rng(seed)
    return [injector.insert(q, dt, rng=rng) for q, dt in zip(rates, dts)]


def test_cumulative_mass_within_one_grain_at_every_time():
    """Three sizes mixed, three shapes, random intervals and rates (shut-ins included).

    Target: loading x clean volume, summed here independently of the injector
    (math.fsum of rate x dt). Grain k is inserted at time t_k: the target at t_k
    (linear within its interval) is at least the mass inserted up to and
    including k, and less than that plus the largest grain (the injector's rule
    keeps 0 <= target - inserted < next grain). Rounding allowance: 1e-12 of
    the target (sums of ~1e4 terms in a different order).
    """
    c = kg_per_m3_from_ppg(0.84)
    d = (4e-4, 6e-4, 8e-4)
    inj = Injector([Stage(c, d, (0.2, 0.5, 0.3), SHAPES, (0.3, 0.3, 0.4))], RHO)
    m_max = grain_mass(max(d), RHO)
    rng = np.random.default_rng(7)
    n_calls = 3000
    dts = rng.uniform(0, 2e-3, n_calls)
    rates = rng.uniform(0, 8e-5, n_calls) * (rng.random(n_calls) > 0.1)
    out = _run(inj, rates, dts, seed=11)
    t_start, volume_before, cum = 0.0, 0.0, 0.0
    for q, dt, ins in zip(rates, dts, out):
        assert np.all(np.diff(ins.time) >= 0) and np.all((ins.time >= t_start) & (ins.time <= t_start + dt))
        for m, t in zip(ins.mass, ins.time):
            cum += m
            target_t = c * (volume_before + q * (t - t_start))
            assert -1e-12 * target_t <= target_t - cum < m_max
        t_start = math.fsum([t_start, dt])
        volume_before = math.fsum([volume_before, q * dt])
        target = c * volume_before
        assert -1e-12 * target <= target - cum < m_max
    n = sum(i.n for i in out)
    assert n > 5000  # the ledger was exercised over many grains
    assert inj.n_inserted == n and inj.inserted_mass == pytest.approx(cum, rel=1e-12)


def test_reference_rate_in_grains_per_second():
    """003 at 0.2 m/s: Q = 0.2 x 0.1 x 0.002 m³/s, 0.84 lb/gal, 0.6 mm at 2650 kg/m³.

    Grains per second = c Q / m_p; notes 003 §5.2 give 1.34e4 /s. In 1 s the
    injector inserts floor(c Q / m_p) grains (the remainder < one grain).
    """
    c, q, m = kg_per_m3_from_ppg(0.84), 0.2 * 0.1 * 0.002, grain_mass(6e-4, RHO)
    inj = Injector([Stage(c, (6e-4,))], RHO)
    ins = inj.insert(q, 1.0, rng=np.random.default_rng(0))
    assert ins.n == math.floor(c * q / m)
    assert round(ins.n, -2) == 13400
    assert np.all(ins.diameter == 6e-4) and np.all(ins.shape == SHAPES.index("S3"))
    # spread over the second: grain k at the moment the target reached k grains, t_k = k m / (c Q)
    k = np.arange(1, ins.n + 1)
    assert np.allclose(ins.time, k * m / (c * q), rtol=1e-12, atol=0)


def test_class_fractions_follow_mass_fractions():
    """Mass fraction w_i of size d_i -> number probability p_i = (w_i/m_i) / sum(w/m); shapes split by
    their fractions. Counts of N draws are multinomial: |n_i - N p_i| < 5 sqrt(N p_i (1 - p_i))."""
    d = np.array([4e-4, 6e-4, 8e-4])
    w = np.array([0.2, 0.5, 0.3])
    sf = np.array([0.25, 0.25, 0.5])
    st = Stage(50.0, tuple(d), tuple(w), SHAPES, tuple(sf))
    inj = Injector([st], RHO)
    ins = inj.insert(1e-4, 20.0, rng=np.random.default_rng(3))
    n = ins.n
    p = (w / grain_mass(d, RHO)) / np.sum(w / grain_mass(d, RHO))
    assert np.allclose(st.class_number_probabilities(RHO).sum(axis=1), p, rtol=1e-12)
    counts = np.array([np.sum(ins.diameter == di) for di in d])
    assert np.all(np.abs(counts - n * p) < 5 * np.sqrt(n * p * (1 - p)))
    shape_counts = np.bincount(ins.shape, minlength=3)
    assert np.all(np.abs(shape_counts - n * sf) < 5 * np.sqrt(n * sf * (1 - sf)))
    assert st.mean_grain_mass(RHO) == pytest.approx(1 / np.sum(w / grain_mass(d, RHO)), rel=1e-12)


def test_small_to_large_stages_by_duration():
    """S:M:L over 3 s in equal thirds: each stage's grains are its size, inserted within its third, and
    its mass is within one grain of c Q T/3 (the deficit, 0 <= deficit < one grain, carries over)."""
    c, q = 100.0, 5e-5
    d = (4e-4, 6e-4, 8e-4)
    stages = build_sequence("small_to_large", d, loading=c, duration=3.0)
    assert [s.diameters for s in stages] == [(4e-4,), (6e-4,), (8e-4,)]
    assert [s.duration for s in stages] == pytest.approx([1.0, 1.0, 1.0], rel=1e-15)
    inj = Injector(stages, RHO)
    out = _run(inj, [q] * 400, [0.01] * 400, seed=5)  # 4 s: the last second is clean fluid
    assert inj.finished and inj.time == pytest.approx(4.0, rel=1e-12)
    stage = np.concatenate([o.stage for o in out])
    diam = np.concatenate([o.diameter for o in out])
    time = np.concatenate([o.time for o in out])
    mass = np.concatenate([o.mass for o in out])
    m_max = grain_mass(8e-4, RHO)
    for k in range(3):
        sel = stage == k
        assert np.all(diam[sel] == d[k])
        assert np.all((time[sel] >= k - 1e-12) & (time[sel] <= k + 1 + 1e-12))
        assert abs(mass[sel].sum() - c * q * 1.0) < m_max
    assert inj.target_mass == pytest.approx(c * q * 3.0, rel=1e-12)  # no proppant after the stages
    assert 0 <= inj.target_mass - inj.inserted_mass < m_max


def test_large_to_small_by_clean_volume_and_mixed():
    stages = build_sequence("large_to_small", (4e-4, 6e-4, 8e-4), loading=80.0, clean_volume=3e-4,
                            size_fractions=(0.5, 0.25, 0.25))
    assert [s.diameters[0] for s in stages] == [8e-4, 6e-4, 4e-4]
    assert [s.clean_volume for s in stages] == pytest.approx([0.75e-4, 0.75e-4, 1.5e-4], rel=1e-15)
    inj = Injector(stages, RHO)
    rng = np.random.default_rng(2)
    # 1e-4 m³/s: the first stage ends at 0.75 s, the second at 1.5 s, the third at 3 s
    first = inj.insert(1e-4, 0.7, rng=rng)
    assert inj.stage == 0 and set(first.diameter) == {8e-4}
    inj.insert(1e-4, 0.1, rng=rng)
    assert inj.stage == 1 and inj.clean_volume == pytest.approx(0.8e-4, rel=1e-12)
    inj.insert(1e-4, 5.0, rng=rng)
    assert inj.finished and inj.clean_volume == pytest.approx(5.8e-4, rel=1e-12)
    assert 0 <= 80.0 * 3e-4 - inj.inserted_mass < grain_mass(8e-4, RHO)
    (mixed,) = build_sequence("mixed", (4e-4, 8e-4), loading=80.0)
    assert mixed.open_ended and mixed.size_fractions == (0.5, 0.5)
    with pytest.raises(ValueError, match="needs a total duration or clean_volume"):
        build_sequence("small_to_large", (4e-4, 8e-4), loading=80.0)
    with pytest.raises(ValueError, match=r"sequence = 'random' must be one of"):
        build_sequence("random", (4e-4,), loading=80.0)


def test_same_grains_however_time_is_cut_and_after_restore():
    """One draw per grain: the grain sequence depends on the seed only, not on the intervals; a
    restored injector (ledger + rng state) continues exactly as the uninterrupted one."""
    stages = build_sequence("small_to_large", (4e-4, 6e-4), loading=100.0, duration=1.0, shapes=("S1", "S2"),
                            shape_fractions=(0.5, 0.5))
    one = Injector(stages, RHO).insert(4e-5, 1.5, rng=np.random.default_rng(9))
    inj = Injector(stages, RHO)
    rng = np.random.default_rng(9)
    parts = [inj.insert(4e-5, 1.5 / 700, rng=rng) for _ in range(350)]
    saved, rng_state = inj.state(), rng.bit_generator.state
    parts += [inj.insert(4e-5, 1.5 / 700, rng=rng) for _ in range(350)]
    again = Injector(stages, RHO)
    again.restore(saved)
    rng2 = np.random.default_rng()
    rng2.bit_generator.state = rng_state
    rest = [again.insert(4e-5, 1.5 / 700, rng=rng2) for _ in range(350)]
    cut_d = np.concatenate([p.diameter for p in parts])
    assert np.array_equal(cut_d, one.diameter)
    assert np.array_equal(np.concatenate([p.shape for p in parts]), one.shape)
    assert np.allclose(np.concatenate([p.time for p in parts]), one.time, rtol=0, atol=1e-12)
    assert np.array_equal(np.concatenate([p.diameter for p in rest]), np.concatenate([p.diameter for p in parts[350:]]))
    assert np.array_equal(np.concatenate([p.shape for p in rest]), np.concatenate([p.shape for p in parts[350:]]))
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        inj.insert(1e-5, 0.1, rng=np.random.RandomState(0))
