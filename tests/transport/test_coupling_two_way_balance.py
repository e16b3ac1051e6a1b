"""Momentum balance of the two-way coupling over one fluid step with DEM sub-steps (issue 5).

Set-up: a 6 x 6 x 6 mm box of 1 mm hexahedra (inlet at x = 0, outlet at x = 6 mm, symmetry planes
elsewhere) carrying a steady plug flow of 20 mm/s; eight grains (d = 0.2 mm) at rest, placed at random
in the middle; no gravity, so the only forces on the grains are the fluid's (no contacts: the grains are
apart and there are no DEM walls).

What must hold (transport/coupling/two_way.py, exchange.py):

- grains: the DEM applies an external force set before ``run(k)`` from the first half kick on, so a
  force held over the k sub-steps changes the momentum by exactly ``k dt_DEM f``; starting from rest,
  ``sum_p m_p v_p`` after the step *is* the impulse received;
- fluid: the momentum source the solver assembled is ``V_c (S_exp,c - K_imp,c U_c)`` with ``U`` the
  velocity the PISO step ended with (the implicit term sits in the matrix diagonal, which multiplies
  the final corrector's velocity), so its time integral over the step is ``dt sum_c V_c (S_exp - K_imp U)``;
- balance: explicit split, the fluid gets ``-W.T exchange`` and the grains ``exchange``; implicit
  split (seed 004 eqs. 4–5), ``sum_c V_c K_imp,c U_c = sum_p K_p (W U)_p``, so the grains, which see the
  gathered velocity ``W U`` of the same ``U``, get exactly minus the fluid's source. Both hold to
  rounding: the tolerance 1e-12 relative leaves three orders above the ~1e-15 that summation order gives.
"""

import numpy as np
import pytest

from transport.config import Material
from transport.coupling import ForceModel
from transport.coupling.exchange import kernel_weights, momentum_split, void_fraction
from transport.coupling.two_way import TwoWayCoupling
from transport.dem import DEM
from transport.fluid import FluidSolver
from transport.fluid.blocks import hex_grid_mesh

H = 1e-3  # cell [m]


def box(n=6):
    """An n-cell cube of hexahedra: inlet at x = 0, outlet at x = n H, symmetry on the sides."""
    from transport.coupling.verify_two_way import bed_channel

    return bed_channel(n * H, n * H, H)


@pytest.fixture(scope="module")
def mesh():
    return box()


def coupled(mesh, split, model, n_sub=10, spread="gaussian"):
    s = FluidSolver(mesh, 1000.0, 1e-3, inlet_velocity=0.02)
    s.solve_steady()
    rng = np.random.default_rng(1)
    pos = rng.uniform(1.5e-3, 4.5e-3, (8, 3))
    mat = Material(density=2650.0, young=1e3, poisson=0.3, restitution=0.5)  # no contacts: sets the DEM dt limit
    dem = DEM(pos, np.zeros((8, 3)), np.zeros((8, 3)), np.full(8, 1e-4), mat, None, 1e-4, gravity=(0.0, 0.0, 0.0))
    return TwoWayCoupling(dem, s, kernel_width=1e-3, n_sub=n_sub, model=model, split=split, spread=spread), s, dem


@pytest.mark.parametrize("spread", ["gaussian", "diffusion"])
@pytest.mark.parametrize("split", ["explicit", "implicit"])
def test_grain_impulse_is_minus_the_fluid_source_integral(mesh, split, spread):
    # drag + Saffman + Magnus; the pressure-gradient force (model A: not exchanged) is off here. The diffusion
    # kernel (coupling.diffusion) gathers with W = P S and spreads with M S M^-1 P^T = W^T: the same balance
    model = ForceModel(drag="di_felice", pressure_gradient=False)
    c, s, dem = coupled(mesh, split, model, spread=spread)
    c.step()
    grains = (dem.mass[:, None] * dem.vel).sum(axis=0)       # momentum received from rest [kg m/s]
    V = s.mesh.cell_volume
    fluid = c.dt * np.sum(V[:, None] * (s.source_explicit - s.source_implicit[:, None] * s.U), axis=0)
    scale = np.abs(grains).max()
    assert scale > 0 and grains[0] > 0  # the flow drags the grains along +x
    assert np.abs(grains + fluid).max() <= 1e-12 * scale
    # the ledger the coupling keeps says the same
    assert np.abs(c.last_balance["grains"] - grains).max() <= 1e-12 * scale
    assert np.abs(c.last_balance["fluid"] - fluid).max() <= 1e-12 * scale
    if split == "implicit":
        assert np.any(s.source_implicit > 0)


def test_pressure_gradient_force_is_the_only_difference(mesh):
    # with -V_p grad p on, the grains get exchange + pressure force; the exchange still balances the fluid
    c, s, dem = coupled(mesh, "implicit", ForceModel(drag="di_felice"))
    c.step()
    grains = (dem.mass[:, None] * dem.vel).sum(axis=0)
    b = c.last_balance
    scale = np.abs(grains).max()
    assert np.abs(b["pressure"]).max() > 1e-6 * scale  # the grains' drag builds a pressure gradient
    assert np.abs(grains - b["grains"] - b["pressure"]).max() <= 1e-12 * scale
    assert np.abs(b["grains"] + b["fluid"]).max() <= 1e-12 * scale


def test_kernel_conserves_and_gathers_the_adjoint(mesh):
    rng = np.random.default_rng(3)
    pos = rng.uniform(0.0, 6e-3, (40, 3))
    own = np.floor(pos / H).astype(int) @ np.array([1, 6, 36])
    W = kernel_weights(pos, mesh.cell_centre, mesh.cell_volume, 1e-3, own)
    assert np.allclose(np.asarray(W.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-14)
    q = rng.normal(size=(40, 3))
    assert np.allclose((W.T @ q).sum(axis=0), q.sum(axis=0), rtol=0, atol=1e-13)
    # a narrow kernel (no centre within 3 sigma) puts everything into the grain's own cell
    Wn = kernel_weights(pos, mesh.cell_centre, mesh.cell_volume, 1e-5, own)
    far = np.linalg.norm(mesh.cell_centre[own] - pos, axis=1) > 3e-5
    assert np.all(Wn[np.nonzero(far)[0]].toarray()[np.arange(far.sum()), own[far]] == 1.0)
    # gather of a linear field is the kernel mean of it: exact for a uniform field
    assert np.allclose(W @ np.full(mesh.n_cells, 0.7), 0.7, rtol=1e-14)
    # void fraction: the solid volume spread sums to the grains' volume
    vol = np.full(40, 1e-10)
    alpha = void_fraction(W, vol, mesh.cell_volume, floor=0.01)
    assert np.sum((1 - alpha) * mesh.cell_volume) == pytest.approx(vol.sum(), rel=1e-12)
    k = rng.uniform(1e-5, 2e-5, 40)
    imp, exp = momentum_split(W, k, q, 0.1 * q, mesh.cell_volume)
    assert np.sum(imp * mesh.cell_volume) == pytest.approx(k.sum(), rel=1e-12)
    assert np.allclose((exp * mesh.cell_volume[:, None]).sum(axis=0), (k[:, None] * q - 0.1 * q).sum(axis=0),
                       rtol=1e-12, atol=1e-18)


def _brute_kernel(pos, centre, cw, sigma, own):
    """The module docstring's W by the definition: every pair's distance, no bins."""
    r2 = ((pos[:, None, :] - centre[None, :, :]) ** 2).sum(axis=2)
    w = np.where(r2 <= (3.0 * sigma) ** 2, cw[None, :] * np.exp(-0.5 * r2 / sigma**2), 0.0)
    lonely = w.sum(axis=1) == 0
    w[np.nonzero(lonely)[0], np.asarray(own)[lonely]] = 1.0
    return w / w.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("sigma", [1e-5, 4e-4, 1e-3, 5e-3])
def test_kernel_rows_equal_the_brute_force(mesh, sigma):
    """The compiled bin search (``_kernel_rows``) finds every cell within 3 sigma, grains outside the cells
    included (a kernel much narrower or wider than the cells, and one wider than the box)."""
    from transport.coupling.exchange import kernel_grid, kernel_locate

    rng = np.random.default_rng(7)
    pos = rng.uniform(-1e-3, 7e-3, (300, 3))
    own = kernel_grid(mesh.cell_centre, sigma).nearest(pos)
    brute_own = np.argmin(((pos[:, None, :] - mesh.cell_centre[None]) ** 2).sum(axis=2), axis=1)
    assert np.array_equal(own, brute_own)
    cw = rng.uniform(0.5, 1.5, mesh.n_cells)
    W = kernel_weights(pos, mesh.cell_centre, mesh.cell_volume, sigma, own, cell_factor=cw).toarray()
    ref = _brute_kernel(pos, mesh.cell_centre, mesh.cell_volume * cw, sigma, own)
    assert np.array_equal(W != 0, ref != 0)
    assert np.allclose(W, ref, rtol=1e-13, atol=0)
    # one search for both: the own cells and the same matrix
    own2, W2 = kernel_locate(pos, mesh.cell_volume, sigma, kernel_grid(mesh.cell_centre, sigma), cell_factor=cw)
    assert np.array_equal(own2, brute_own)
    assert np.array_equal(W2.toarray(), W)


@pytest.mark.parametrize("sigma", [1e-5, 4e-4, 1e-3])
def test_kernel_candidate_lists_are_only_a_shortcut(mesh, sigma):
    """Rows from candidate lists kept across calls (``exchange.kernel_candidates``) are those of the full bin
    search, to the bit, whichever slots were listed afresh: none kept, all kept (grains moved less than the
    skin), some moved beyond it, slots added and removed, grains that changed places."""
    from transport.coupling.exchange import _kernel_csr, kernel_candidates, kernel_grid

    rng = np.random.default_rng(11)
    g = kernel_grid(mesh.cell_centre, sigma)
    cw = rng.uniform(0.5, 1.5, mesh.n_cells)
    skin = 0.3 * sigma
    pos = rng.uniform(-1e-3, 7e-3, (600, 3))
    steps = [pos,
             pos + rng.uniform(-0.5, 0.5, pos.shape) * skin / np.sqrt(3),       # all within the skin: all kept
             pos + rng.normal(0, 1, pos.shape) * skin,                           # some beyond it
             np.concatenate([pos, rng.uniform(-1e-3, 7e-3, (50, 3))]),          # 50 new slots
             pos[:400],                                                          # slots removed
             pos[::-1].copy()]                                                   # grains in other slots
    c = None
    kept = []
    for x in steps:
        c = kernel_candidates(x, sigma, g, skin, c)
        kept.append(len(x) - c.stale)
        full = _kernel_csr(x, g, mesh.cell_volume, sigma, cw, None)
        listed = _kernel_csr(x, g, mesh.cell_volume, sigma, cw, None, c)
        for a, b in zip(full, listed):
            assert np.array_equal(a, b)
    assert kept[0] == 0 and kept[1] == len(pos) and 0 < kept[2] < len(pos) and kept[3] <= len(pos)  # new: listed
    assert kept[4] > 0 and kept[5] < len(pos) // 2
    with pytest.raises(ValueError, match="skin"):
        kernel_candidates(pos, sigma, g, 0.0)


def test_kernel_grid_must_fit_the_kernel(mesh):
    from transport.coupling.exchange import kernel_grid

    with pytest.raises(ValueError, match="reach"):
        kernel_weights(np.zeros((1, 3)), mesh.cell_centre, mesh.cell_volume, 1e-3, [0],
                       grid=kernel_grid(mesh.cell_centre, 1e-4))


@pytest.mark.parametrize("bad, match", [(dict(kernel_width=0.0), "kernel_width"), (dict(n_sub=0), "n_sub"),
                                        (dict(split="semi"), "split"), (dict(min_void_fraction=1.5), "min_void")])
def test_bad_input_is_named(mesh, bad, match):
    s = FluidSolver(mesh, 1000.0, 1e-3, inlet_velocity=0.02)
    mat = Material(density=2650.0, young=1e3, poisson=0.3, restitution=0.5)
    dem = DEM(np.full((1, 3), 3e-3), np.zeros((1, 3)), np.zeros((1, 3)), [1e-4], mat, None, 1e-4)
    kw = dict(kernel_width=1e-3, n_sub=1) | bad
    with pytest.raises(ValueError, match=match):
        TwoWayCoupling(dem, s, **kw)
    with pytest.raises(ValueError, match="sigma"):
        kernel_weights(np.zeros((1, 3)), mesh.cell_centre, mesh.cell_volume, -1.0, [0])
    with pytest.raises(ValueError, match="spread = 'wide'"):
        TwoWayCoupling(dem, s, kernel_width=1e-3, n_sub=1, spread="wide")
    with pytest.raises(ValueError, match="kernel = 'truncated' is for spread = 'gaussian'"):
        TwoWayCoupling(dem, s, kernel_width=1e-3, n_sub=1, spread="diffusion", kernel="truncated")
    with pytest.raises(ValueError, match="floor"):
        void_fraction(kernel_weights(np.zeros((1, 3)), mesh.cell_centre, mesh.cell_volume, 1e-3, [0]), [1e-10],
                      mesh.cell_volume, floor=0.0)


def test_balanced_kernel_spreads_a_uniform_suspension_uniformly():
    # grains on a fine lattice fill a box of 1 mm cells; sigma = 1 mm reaches 3 cells past every wall.
    # Truncated (renormalised per grain), the cells range from 0.72 to 1.21 of the bulk solid (a wall cell
    # gets about ln 2 = 0.69 in the continuum, cells a sigma in more); balanced (exchange.kernel_balance),
    # 0.978 to 1.028 (measured; the factors are set at the cell centres, the grains sit between them).
    from transport.coupling.exchange import kernel_balance

    xs = np.linspace(0.0, 8e-3, 9)
    mesh = hex_grid_mesh(xs, xs, xs, lambda c, n: np.full(len(c), "wall", dtype=object),
                         require_inlet_outlet=False)
    g = (np.arange(32) + 0.5) * 8e-3 / 32
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    own = np.argmin(((pos[:, None, :] - mesh.cell_centre[None]) ** 2).sum(-1), axis=1)
    vol = np.ones(len(pos))
    bulk = len(pos) / mesh.n_cells
    a = kernel_balance(mesh.cell_centre, mesh.cell_volume, 1e-3)
    assert a.min() == pytest.approx(1.0) and a.max() > 1.8  # the corner cells weigh most
    for factor, worst in ((None, 0.2), (a, 0.04)):
        W = kernel_weights(pos, mesh.cell_centre, mesh.cell_volume, 1e-3, own, cell_factor=factor)
        solid = W.T @ vol
        assert solid.sum() == pytest.approx(vol.sum(), rel=1e-13)  # rows sum to 1: conserved either way
        dev = np.abs(solid / bulk - 1).max()
        assert (dev > worst) if factor is None else (dev < worst), dev
    with pytest.raises(ValueError, match="cell_factor"):
        kernel_weights(pos, mesh.cell_centre, mesh.cell_volume, 1e-3, own, cell_factor=-a)
    # built a few cells at a time (the memory-bounded path for large meshes), the same factors
    for block in (1, 37, 10**6):
        assert np.array_equal(kernel_balance(mesh.cell_centre, mesh.cell_volume, 1e-3, block=block), a)
    with pytest.raises(ValueError, match="block = 0 must be an integer >= 1"):
        kernel_balance(mesh.cell_centre, mesh.cell_volume, 1e-3, block=0)


def test_permuted_candidate_lists_follow_their_grains(mesh):
    """``KernelCandidates.permuted`` carries each grain's list to its new slot (the DEM's re-sorts): the rows
    are still the full search's, and only the new slots are listed afresh."""
    from transport.coupling.exchange import _kernel_csr, kernel_candidates, kernel_grid

    sigma = 1e-3
    rng = np.random.default_rng(12)
    g = kernel_grid(mesh.cell_centre, sigma)
    pos = rng.uniform(-1e-3, 7e-3, (500, 3))
    c = kernel_candidates(pos, sigma, g, 0.3 * sigma)
    slot = rng.permutation(500)
    slot[::50] = -1  # ten new grains
    x = np.where(slot[:, None] >= 0, pos[np.maximum(slot, 0)], rng.uniform(-1e-3, 7e-3, (500, 3)))
    moved = kernel_candidates(x, sigma, g, 0.3 * sigma, c.permuted(slot))
    assert moved.stale == 10
    for a, b in zip(_kernel_csr(x, g, mesh.cell_volume, sigma, None, None),
                    _kernel_csr(x, g, mesh.cell_volume, sigma, None, None, moved)):
        assert np.array_equal(a, b)
    assert kernel_candidates(x, sigma, g, 0.3 * sigma, c).stale > 400  # unpermuted: nearly all listed afresh
