"""The diffusion kernel (``transport.coupling.diffusion``): conservation, shape, adjointness, bad input.

Each grain goes into its cell; the cell field is smoothed by ``m`` explicit sweeps ``S_1 = I - delta M^-1 A``
(``A`` the two-point-flux Laplacian of the internal faces, ``M = diag(V)``), ``m delta = T = sigma² / 2``.
"""

import math

import numpy as np
import pytest

from transport.coupling.diffusion import SAFETY, DiffusionKernel, DiffusionWeights
from transport.fluid.blocks import hex_grid_mesh


def box_mesh(n, h):
    xs = np.linspace(0.0, n * h, n + 1)
    return hex_grid_mesh(xs, xs, xs, lambda c, nrm: np.full(len(c), "wall", dtype=object),
                         require_inlet_outlet=False)


def box_kernel(n, h, sigma):
    """The kernel of an n³ box of cubes h by its arrays (no FVMesh: a 51³ box builds in milliseconds): cell
    ``(i, j, k)`` is ``(i n + j) n + k``, a face between each pair of neighbours, weight ``h² / h = h``."""
    idx = np.arange(n**3).reshape(n, n, n)
    pairs = [(idx[:-1].ravel(), idx[1:].ravel()), (idx[:, :-1].ravel(), idx[:, 1:].ravel()),
             (idx[:, :, :-1].ravel(), idx[:, :, 1:].ravel())]
    own = np.concatenate([p[0] for p in pairs])
    nb = np.concatenate([p[1] for p in pairs])
    return DiffusionKernel(np.full(n**3, h**3), own, nb, np.full(len(own), h), sigma), idx


def test_sweeps_and_bound_on_a_uniform_box():
    # cubes h: an interior cell has six faces of weight h, so delta_+ = h³ / (6 h) = h² / 6; T = sigma² / 2,
    # m = ceil(T / (SAFETY delta_+)) = ceil(4 sigma² / h²) at SAFETY 3/4; the face weights from the mesh agree
    h, sigma = 1e-3, 1.5e-3
    k = DiffusionKernel.from_mesh(box_mesh(6, h), sigma)
    assert SAFETY == 0.75
    assert k.bound == pytest.approx(h * h / 6, rel=1e-12)
    assert k.n_sweeps == math.ceil(4 * sigma**2 / h**2) == 9
    assert k.step * k.n_sweeps == pytest.approx(sigma**2 / 2, rel=1e-15)
    assert k.step <= SAFETY * k.bound * (1 + 1e-12)  # (an integer ratio but for rounding: m sweeps, not m + 1)
    a, _ = box_kernel(6, h, sigma)
    assert a.n_sweeps == k.n_sweeps and a.bound == pytest.approx(k.bound, rel=1e-12)


def test_point_deposit_has_second_moment_sigma_squared_and_is_near_the_gaussian():
    # A sweep on cubes h convolves the field with the 7-point stencil (centre 1 - 6 lam, each neighbour lam,
    # lam = delta / h²): mass 1, mean 0, second moment 2 lam h² = 2 delta per axis. Variances add under
    # convolution, so m sweeps give 2 m delta = 2 T = sigma² exactly, while the deposit's support (m cells
    # each way) stays off the walls, which it does here (51 cells, the source in the middle, m = 16,
    # lam = (sigma² / 2) / (16 h²) = 1/8, 3/4 of the positivity bound 1/6):
    # rounding only, 1e-13. Mixed moments vanish (<xy> = 0) and odd ones too by symmetry.
    h, sigma, n = 0.5e-3, 1e-3, 51
    kern, idx = box_kernel(n, h, sigma)
    m = kern.n_sweeps
    assert m == 16 and m < n // 2
    c = idx[n // 2, n // 2, n // 2]
    q = kern.spread(np.array([c]), np.array([1.0]))
    assert q.sum() == pytest.approx(1.0, abs=1e-14)
    assert q.min() >= 0.0  # delta under the positivity bound: a non-negative kernel
    g = (np.arange(n) - n // 2) * h
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    for a in (x, y, z):
        assert np.sum(q * a * a) / sigma**2 == pytest.approx(1.0, abs=1e-13)
        assert abs(np.sum(q * a)) < 1e-15 * h
    assert abs(np.sum(q * x * y)) < 1e-14 * sigma**2
    # against the Gaussian of width sigma sampled at the cell centres (normalised over them): the L1
    # difference sum |q - G| is 0.0277 (measured; the discrete kernel is the m-fold power of the stencil,
    # a Gaussian as m -> infinity, and it has no mass past m cells)
    gauss = np.exp(-0.5 * (x * x + y * y + z * z) / sigma**2)
    gauss /= gauss.sum()
    l1 = np.abs(q - gauss).sum()
    assert l1 == pytest.approx(0.028, abs=0.003)


def test_spread_conserves_gather_is_its_transpose_and_uniform_stays_uniform():
    mesh = box_mesh(8, 1e-3)
    kern = DiffusionKernel.from_mesh(mesh, 1.5e-3)  # reaches the walls: zero flux keeps the sums
    rng = np.random.default_rng(4)
    cell = rng.integers(0, mesh.n_cells, 300)
    v = rng.normal(size=(300, 3))
    s = kern.spread(cell, v)
    assert np.abs(s.sum(axis=0) - v.sum(axis=0)).max() <= 1e-13 * np.abs(v).sum()
    # gather W = P S, spread W.T = M S M^-1 P^T: <W phi, v> = <phi, W.T v> (M-self-adjointness of S)
    W = DiffusionWeights(kern, cell)
    phi = rng.normal(size=mesh.n_cells)
    lhs, rhs = (W @ phi) @ v[:, 0], phi @ (W.T @ v[:, 0])
    assert lhs == pytest.approx(rhs, rel=1e-13)
    dense = W.toarray()
    assert np.allclose(dense.sum(axis=1), 1.0, rtol=0, atol=1e-14)  # S 1 = 1: rows sum to 1
    assert dense.min() >= 0.0
    assert np.allclose(dense @ phi, W @ phi, rtol=0, atol=1e-13)
    # a uniform field is a fixed point of every sweep, to the bit (the difference form), walls included
    assert np.array_equal(kern.smooth(np.full(mesh.n_cells, 0.37)), np.full(mesh.n_cells, 0.37))
    # columns are smoothed alike together or apart, to the bit (what the fused path relies on)
    f = rng.normal(size=(mesh.n_cells, 5))
    apart = np.column_stack([kern.smooth(f[:, j]) for j in range(5)])
    assert np.array_equal(kern.smooth(f), apart) and np.array_equal(kern.smooth(f[:, 1:4]), apart[:, 1:4])


def test_void_fraction_stays_in_floor_one():
    # a dense heap of grains in a few cells: the spread solid fraction exceeds 1 there and is floored; the
    # kernel is non-negative, so no cell gets negative solid (alpha > 1) anywhere
    from transport.coupling.exchange import void_fraction

    mesh = box_mesh(8, 1e-3)
    kern = DiffusionKernel.from_mesh(mesh, 0.6e-3)
    rng = np.random.default_rng(2)
    cell = np.concatenate([np.full(400, 0), rng.integers(0, mesh.n_cells, 200)])
    vol = np.full(len(cell), 0.5e-9)
    alpha = void_fraction(DiffusionWeights(kern, cell), vol, mesh.cell_volume, floor=0.35)
    assert alpha.min() == 0.35 and alpha.max() <= 1.0
    assert kern.spread(cell, vol).sum() == pytest.approx(vol.sum(), rel=1e-13)  # before the floor: all kept


def test_results_do_not_depend_on_the_thread_count():
    import numba

    mesh = box_mesh(12, 1e-3)  # 1728 cells: above SERIAL_BELOW, the sweeps run in parallel
    kern = DiffusionKernel.from_mesh(mesh, 1.5e-3)
    rng = np.random.default_rng(8)
    cell, v = rng.integers(0, mesh.n_cells, 3000), rng.normal(size=(3000, 4))
    out = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        try:
            out.append(kern.spread(cell, v))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(out[0], out[1])


@pytest.mark.parametrize("bad, match", [(dict(sigma=0.0), "sigma = 0.0"), (dict(sigma=float("nan")), "sigma = nan"),
                                        (dict(weight=-1.0), "weight"), (dict(volume=0.0), "cell_volume")])
def test_bad_input_is_named(bad, match):
    kw = dict(sigma=1e-3, weight=1e-3, volume=1e-9) | bad
    with pytest.raises(ValueError, match=match):
        DiffusionKernel(np.full(2, kw["volume"]), [0], [1], [kw["weight"]], kw["sigma"])
    kern = DiffusionKernel(np.full(2, 1e-9), [0], [1], [1e-3], 1e-3)
    with pytest.raises(ValueError, match="shape"):
        kern.smooth(np.zeros(3))
    with pytest.raises(ValueError, match="values"):
        kern.spread(np.array([0, 1]), np.zeros(3))


def test_volume_model_names_a_bad_spread():
    from transport.coupling.verify_two_way import bed_channel
    from transport.fluid import FluidSolver
    from transport.fluid_models import VolumeModel

    s = FluidSolver(bed_channel(3e-3, 3e-3, 1e-3), 1000.0, 1e-3, inlet_velocity=0.01)
    with pytest.raises(ValueError, match="spread = 'wide' must be one of"):
        VolumeModel(s, kernel_width=1e-3, spread="wide")
    with pytest.raises(ValueError, match="kernel = 'truncated' is for spread = 'gaussian'"):
        VolumeModel(s, kernel_width=1e-3, spread="diffusion", kernel="truncated")
    with pytest.raises(ValueError, match="kernel_width = -1.0"):
        VolumeModel(s, kernel_width=-1.0, spread="diffusion")


def test_tracked_nearest_centre_is_the_brute_force_one():
    # CentreGrid.nearest_tracked keeps a slot's centre while its point stays within the certified margin of
    # where it was found (half the gap to a lower bound of the second-nearest distance: no other centre can
    # overtake), else searches from it: the nearest centre by brute force at every step, whatever moved,
    # was added, removed or exchanged; most slots keep theirs when the points move little
    from transport.coupling.centres import CentreGrid

    rng = np.random.default_rng(12)
    g = np.stack(np.meshgrid(np.arange(20) * 1.6e-3, np.arange(4) * 0.5e-3, np.arange(10) * 1.6e-3,
                             indexing="ij"), -1).reshape(-1, 3)
    centres = g + rng.uniform(-0.1e-3, 0.1e-3, g.shape)  # anisotropic cells, as the layered mesh's
    grid = CentreGrid(centres, 0.9e-3)
    pos = rng.uniform(centres.min(0) - 0.5e-3, centres.max(0) + 0.5e-3, (3000, 3))
    steps = [pos, pos + rng.normal(0, 1e-6, pos.shape), pos + rng.normal(0, 0.3e-3, pos.shape),
             np.concatenate([pos, rng.uniform(0, 30e-3, (100, 3))]), pos[:2000], pos[::-1].copy()]
    track, kept = None, []
    for x in steps:
        own, new = grid.nearest_tracked(x, track)
        brute = np.argmin(((x[:, None, :] - centres[None]) ** 2).sum(axis=2), axis=1)
        assert np.array_equal(own, brute)
        if track is not None:
            kept.append(int(np.sum(np.all(new.ref[:min(len(x), len(track.ref))] == track.ref[:len(x)], axis=1))))
        track = new
    assert kept[0] > 0.95 * len(pos) and kept[1] < kept[0], kept  # moved by 1 µm: nearly all kept


def layered_box(nx, ny, nz, h, t):
    """An ``nx x ny`` plane of squares ``h`` with ``nz`` thin layers ``t`` across (the layered fracture mesh's
    shape): ``(volume, owner, neighbour, weight, centres)``; cell ``(i, j, l)`` is ``(i ny + j) nz + l``."""
    idx = np.arange(nx * ny * nz).reshape(nx, ny, nz)
    pairs = [(idx[:-1].ravel(), idx[1:].ravel(), t), (idx[:, :-1].ravel(), idx[:, 1:].ravel(), t),
             (idx[:, :, :-1].ravel(), idx[:, :, 1:].ravel(), h * h / t)]  # |S| / |d|: h t / h, h² / t
    own = np.concatenate([p[0] for p in pairs])
    nb = np.concatenate([p[1] for p in pairs])
    w = np.concatenate([np.full(len(p[0]), p[2]) for p in pairs])
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    centres = np.column_stack([i.ravel() * h, j.ravel() * h, (k.ravel() + 0.5) * t])
    return np.full(nx * ny * nz, h * h * t), own, nb, w, centres


def test_thin_layers_go_implicit_in_blocks_and_the_operator_is_the_split_one():
    # 1 mm squares, 8 layers of 0.25 mm (a 2 mm gap), sigma 0.6 mm, T = 0.18 mm². All explicit, the
    # across-gap faces (weight h²/t = 4 mm against t = 0.25 mm in plane) bound delta at V / sum w = 0.25 / 9
    # = 0.0278 mm²: ceil(0.18 / (3/4 0.0278)) = 9 sweeps. Split: the across faces are the stiff ones; without them a cell's sum is 4 t, V / (4 t) = h²/4
    # = 0.25 mm², so MIN_SWEEPS = 3 sweeps (delta = 0.06 mm², in-plane lam = 0.24 <= 3/4) and the stiff faces
    # join each column's 8 cells into one block.
    from transport.coupling.diffusion import MIN_SWEEPS

    nx, ny, nz, h, t, sigma = 5, 5, 8, 1e-3, 0.25e-3, 0.6e-3
    vol, own, nb, w, _ = layered_box(nx, ny, nz, h, t)
    kern = DiffusionKernel(vol, own, nb, w, sigma, split=True)
    flat = DiffusionKernel(vol, own, nb, w, sigma, split=False)
    assert flat.n_sweeps == 9 and flat.blocks is None
    assert DiffusionKernel(vol, own, nb, w, sigma).blocks is None  # the split is asked for, not the default
    assert kern.n_sweeps == MIN_SWEEPS == 3
    assert kern.n_stiff == nx * ny * (nz - 1) and kern.blocks.n_blocks == nx * ny and kern.blocks.largest == nz
    # the dense operator, built here from its definition: S = X (Z X)^(m-1),
    # X = I - delta M^-1 A_loose, Z = exp(-T/(m-1) M^-1 A_stiff)
    k, d = len(vol), kern.step
    stiff = w > 1e-3
    lap = {}
    for name, sel in (("loose", ~stiff), ("stiff", stiff)):
        a = np.zeros((k, k))
        np.add.at(a, (own[sel], nb[sel]), -w[sel])
        np.add.at(a, (nb[sel], own[sel]), -w[sel])
        a[np.diag_indices(k)] = -a.sum(axis=1)
        lap[name] = a
    x = np.eye(k) - d * lap["loose"] / vol[:, None]
    from scipy.linalg import expm

    z = expm(-kern.time / (kern.n_sweeps - 1) * lap["stiff"] / vol[:, None])
    s = x
    for _ in range(kern.n_sweeps - 1):
        s = x @ z @ s
    rng = np.random.default_rng(3)
    phi = rng.normal(size=(k, 4))
    assert np.abs(kern.smooth(phi) - s @ phi).max() < 1e-13 * np.abs(phi).max()
    assert s.min() > -1e-17 and np.abs(s.sum(axis=1) - 1).max() < 1e-14  # non-negative, S 1 = 1
    ms = vol[:, None] * s
    assert np.abs(ms - ms.T).max() < 1e-14 * ms.max()  # M-self-adjoint: the spread is the gather's transpose
    assert np.array_equal(kern.smooth(np.full(k, 0.37)), np.full(k, 0.37))  # uniform to the bit
    v = rng.normal(size=(50, 3))
    q = kern.spread(rng.integers(0, k, 50), v)
    assert np.abs(q.sum(axis=0) - v.sum(axis=0)).max() < 1e-13 * np.abs(v).sum()  # the spread keeps the sums


def test_split_kernel_in_plane_second_moment_is_sigma_squared():
    # in plane, only the explicit sweeps move mass and each adds 2 delta per axis (the 5-point stencil on
    # squares; the blocks mix within a column, the same (x, y)): 2 m delta = sigma² exactly while the support
    # (m columns each way: 3 split, 9 all explicit) stays off the edges (21 x 21 columns). Across the 2 mm gap the walls cap it:
    # a point deposit in the middle layers ends near a uniform column (variance (2 mm)²/12 = 0.33 mm²,
    # mean about the middle), and the split and the all-explicit kernels agree there (within 10 %).
    nx, nz, h, t, sigma = 21, 8, 1e-3, 0.25e-3, 0.6e-3
    vol, own, nb, w, xc = layered_box(nx, nx, nz, h, t)
    kern = DiffusionKernel(vol, own, nb, w, sigma, split=True)
    flat = DiffusionKernel(vol, own, nb, w, sigma, split=False)
    c = (10 * nx + 10) * nz + 3
    moments = []
    for kk in (kern, flat):
        q = kk.spread(np.array([c]), np.array([1.0]))
        assert q.sum() == pytest.approx(1.0, abs=1e-14) and q.min() >= 0.0
        r = xc - xc[c]
        moments.append([np.sum(q * r[:, a] ** 2) / sigma**2 for a in range(3)])
        assert abs(np.sum(q * r[:, 0] * r[:, 1])) < 1e-14 * sigma**2
    assert moments[0][0] == pytest.approx(1.0, abs=1e-13) and moments[0][1] == pytest.approx(1.0, abs=1e-13)
    assert moments[1][0] == pytest.approx(1.0, abs=1e-13)  # the all-explicit kernel too (9 sweeps)
    assert moments[0][2] == pytest.approx(moments[1][2], rel=0.1)


def test_split_kernel_bits_do_not_depend_on_the_thread_count():
    import numba

    vol, own, nb, w, _ = layered_box(16, 16, 8, 1e-3, 0.25e-3)  # 2048 cells: the passes run in parallel
    kern = DiffusionKernel(vol, own, nb, w, 0.6e-3, split=True)
    assert kern.blocks is not None
    rng = np.random.default_rng(9)
    cell, v = rng.integers(0, len(vol), 3000), rng.normal(size=(3000, 4))
    out = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        try:
            out.append((kern.spread(cell, v), kern.spread(cell, v[:, 0])))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    assert np.array_equal(out[0][0][:, 0], out[0][1])  # one column or four: the same bits


def test_tracked_margin_is_the_distance_to_the_voronoi_boundary():
    # the certified margin of a found point is its distance to the boundary of its centre's Voronoi cell, by
    # brute force min_j (d_j² - d_a²) / (2 |x_j - x_a|) over every other centre, where that boundary lies within
    # the centre's list (else the list's bound, smaller); at least half the nearest-to-second gap; and a point
    # moved by just under it, any way, keeps its centre (brute force)
    from transport.coupling.centres import CentreGrid

    rng = np.random.default_rng(13)
    g = np.stack(np.meshgrid(np.arange(12) * 1.6e-3, np.arange(4) * 0.5e-3, np.arange(8) * 1.6e-3,
                             indexing="ij"), -1).reshape(-1, 3)
    centres = g + rng.uniform(-0.1e-3, 0.1e-3, g.shape)
    grid = CentreGrid(centres, 0.9e-3)
    pos = rng.uniform(centres.min(0), centres.max(0), (2000, 3))
    own, track = grid.nearest_tracked(pos, None)
    d2 = ((pos[:, None, :] - centres[None]) ** 2).sum(axis=2)
    da2 = d2[np.arange(len(pos)), own]
    sep = np.sqrt(((centres[own][:, None, :] - centres[None]) ** 2).sum(axis=2))
    sep[np.arange(len(pos)), own] = 1.0
    t = (d2 - da2[:, None]) / (2 * sep)
    t[np.arange(len(pos)), own] = np.inf
    exact = t.min(axis=1)
    srt = np.sort(np.sqrt(d2), axis=1)
    m = track.margin
    assert np.all(m <= exact + 1e-15)
    assert np.all(m >= 0.5 * (srt[:, 1] - srt[:, 0]) - 1e-14)
    assert np.mean(m >= exact - 1e-14) > 0.9, np.mean(m >= exact - 1e-14)  # the list's bound binds seldom
    assert np.mean(m > 0.5 * (srt[:, 1] - srt[:, 0]) * 1.5) > 0.3  # and it is much larger than the gap
    u = rng.normal(size=pos.shape)
    moved = pos + 0.999 * m[:, None] * u / np.linalg.norm(u, axis=1)[:, None]
    brute = np.argmin(((moved[:, None, :] - centres[None]) ** 2).sum(axis=2), axis=1)
    assert np.array_equal(brute, own)
    again, _ = grid.nearest_tracked(moved, track)
    assert np.array_equal(again, own)


def test_a_permuted_track_follows_its_grains():
    # the DEM sorts its grains into cell order at each neighbour-list rebuild: NearestTrack.permuted carries
    # each grain's certified centre to its new slot, so nothing is searched afresh, and new slots (-1) are;
    # the centres are the brute-force ones either way
    from transport.coupling.centres import CentreGrid

    rng = np.random.default_rng(5)
    centres = rng.uniform(0, 10e-3, (400, 3))
    grid = CentreGrid(centres, 1.2e-3)
    pos = rng.uniform(0, 10e-3, (1000, 3))
    own, track = grid.nearest_tracked(pos, None)
    slot = rng.permutation(1000)
    slot[:7] = -1  # seven slots now hold new grains
    x = np.where(slot[:, None] >= 0, pos[np.maximum(slot, 0)], rng.uniform(0, 10e-3, (1000, 3)))
    again, new = grid.nearest_tracked(x, track.permuted(slot))
    brute = np.argmin(((x[:, None, :] - centres[None]) ** 2).sum(axis=2), axis=1)
    assert np.array_equal(again, brute)
    kept = np.all(new.ref == track.ref[np.maximum(slot, 0)], axis=1)
    assert kept[slot >= 0].all() and not kept[slot < 0].any()  # the carried slots kept their references
    unpermuted = grid.nearest_tracked(x, track)[1]  # the same points against the stale slots: most searched
    assert np.sum(np.all(unpermuted.ref == track.ref, axis=1)) < 50
