"""The anisotropic diffusion kernel: ``D = I - (1 - eps) g g^T``, ``eps = (sigma_across / sigma)²``, with ``g``
the local gap normal (``coupling.diffusion.anisotropic_weights``, ``coupling.gap_normal``,
``fluid.kernel_width_across``)."""

from pathlib import Path

import numpy as np
import pytest
import tomllib

from transport.coupling.diffusion import DiffusionKernel, anisotropic_weights
from transport.coupling.gap_normal import gap_normals, mesh_gap_normals
from transport.fluid.blocks import hex_grid_mesh


def _walls(c, nrm):
    return np.full(len(c), "wall", dtype=object)


def box_arrays(n, h):
    """The faces of an n³ box of cubes h as arrays (a 31³ box without an FVMesh): cell ``(i, j, k)`` is
    ``(i n + j) n + k``, ``d_f = h e_axis``, ``|S_f| = h²``."""
    idx = np.arange(n**3).reshape(n, n, n)
    pairs = [(idx[:-1].ravel(), idx[1:].ravel()), (idx[:, :-1].ravel(), idx[:, 1:].ravel()),
             (idx[:, :, :-1].ravel(), idx[:, :, 1:].ravel())]
    own = np.concatenate([p[0] for p in pairs])
    nb = np.concatenate([p[1] for p in pairs])
    delta = np.concatenate([np.tile(h * np.eye(3)[a], (len(p[0]), 1)) for a, p in enumerate(pairs)])
    return idx, own, nb, np.full(len(own), h * h), delta


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_point_deposit_has_sigma_across_squared_across_and_sigma_squared_in_the_plane(axis):
    # With g = e_axis the faces across carry eps |S_f| / |d_f| = eps h and the others h: a sweep's stencil has
    # neighbour weights lam = delta / h² in the plane and eps lam across, so second moments 2 delta in the
    # plane and 2 eps delta across per sweep; m delta = T = sigma² / 2 gives sigma² and eps sigma² =
    # sigma_across² (variances add under convolution), exactly while the support (m cells) stays off the walls:
    # 31 cells, the source in the middle, m = ceil(T / (3/4 h² / (4 + 2 eps))) = 12 < 15. Rounding only.
    h, sigma, across, n = 0.5e-3, 1e-3, 0.3e-3, 31
    eps = (across / sigma) ** 2
    idx, own, nb, mag, delta = box_arrays(n, h)
    g = np.zeros((n**3, 3))
    g[:, axis] = -1.0  # the sign does not matter
    w = anisotropic_weights(mag, delta, own, nb, g, eps)
    on_axis = delta[:, axis] > 0
    assert np.allclose(w[on_axis], eps * h, rtol=1e-14) and np.allclose(w[~on_axis], h, rtol=1e-14)
    kern = DiffusionKernel(np.full(n**3, h**3), own, nb, w, sigma)
    assert kern.n_sweeps == 12 and kern.n_sweeps < n // 2
    c = idx[n // 2, n // 2, n // 2]
    q = kern.spread(np.array([c]), np.array([1.0]))
    assert q.sum() == pytest.approx(1.0, abs=1e-14)  # sums conserved
    assert q.min() >= 0.0
    grid = (np.arange(n) - n // 2) * h
    xyz = [a.ravel() for a in np.meshgrid(grid, grid, grid, indexing="ij")]
    for a in range(3):
        want = across**2 if a == axis else sigma**2
        assert np.sum(q * xyz[a] ** 2) / want == pytest.approx(1.0, abs=1e-12)
        assert abs(np.sum(q * xyz[a])) < 1e-15 * h
    assert abs(np.sum(q * xyz[0] * xyz[1])) < 1e-14 * sigma**2


def test_ratio_one_is_the_isotropic_kernel_bit_for_bit():
    # eps = 1: D = I and the weights are from_mesh's |S_f| / |d_f| to the bit, whatever g is
    mesh = hex_grid_mesh(np.linspace(0, 4e-3, 5), np.linspace(0, 2e-3, 5), np.linspace(0, 3e-3, 4), _walls,
                         require_inlet_outlet=False)
    ni = mesh.n_internal_faces
    g = np.random.default_rng(3).normal(size=(mesh.n_cells, 3))
    g /= np.linalg.norm(g, axis=1)[:, None]
    w = anisotropic_weights(mesh.face_mag[:ni], mesh.delta[:ni], mesh.owner[:ni], mesh.neighbour, g, 1.0)
    iso = DiffusionKernel.from_mesh(mesh, 1e-3)
    ani = DiffusionKernel(mesh.cell_volume, mesh.owner[:ni], mesh.neighbour, w, 1e-3)
    assert np.array_equal(ani.nb_coef, iso.nb_coef) and ani.n_sweeps == iso.n_sweeps


def l_slot():
    """An L of two slots, 2 mm thick, 4 mm tall (z), walls all round: the main one along x (thin in y, x 0-8,
    y 0-2 mm) and a branch along y (thin in x, x 6-8, y 0-8 mm); cubes of 0.5 mm."""
    def keep(c):
        return (c[:, 1] < 2e-3) | (c[:, 0] > 6e-3)

    return hex_grid_mesh(np.linspace(0, 8e-3, 17), np.linspace(0, 8e-3, 17), np.linspace(0, 4e-3, 9), _walls,
                         keep=keep, require_inlet_outlet=False)


def test_gap_normal_is_local_and_ignores_the_floor():
    # Away from the corner, main cells have g = ±y and branch cells ±x, next to the floor and ceiling too,
    # where the nearest wall face is the floor (normal z): the chord across the slot (2 mm) is shorter than
    # from floor to ceiling (4 mm)
    mesh = l_slot()
    g = mesh_gap_normals(mesh)
    x, y, z = mesh.cell_centre.T
    main = x < 4e-3
    branch = y > 4e-3
    assert main.sum() == 8 * 4 * 8 and branch.sum() == 8 * 4 * 8
    assert np.allclose(np.abs(g[main]), [0, 1, 0], atol=1e-12)
    assert np.allclose(np.abs(g[branch]), [1, 0, 0], atol=1e-12)
    floor = main & (z < 0.5e-3) & (np.abs(y - 1e-3) < 0.5e-3)  # the floor's cells off the side walls
    ni = mesh.n_internal_faces
    walls = np.arange(ni, mesh.n_faces)
    nearest = walls[np.argmin(np.linalg.norm(mesh.face_centre[walls][None] - mesh.cell_centre[floor][:, None],
                                             axis=2), axis=1)]
    assert np.allclose(np.abs(mesh.face_area[nearest, 2]), mesh.face_mag[nearest])  # the floor is nearest there
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0, rtol=1e-14)


def test_anisotropic_spread_conserves_and_gather_is_its_transpose():
    mesh = l_slot()
    ni = mesh.n_internal_faces
    w = anisotropic_weights(mesh.face_mag[:ni], mesh.delta[:ni], mesh.owner[:ni], mesh.neighbour,
                            mesh_gap_normals(mesh), (0.3 / 0.9) ** 2)
    kern = DiffusionKernel(mesh.cell_volume, mesh.owner[:ni], mesh.neighbour, w, 0.9e-3)
    rng = np.random.default_rng(5)
    cells = rng.integers(0, mesh.n_cells, 40)
    v = rng.normal(size=(40, 3))
    q = kern.spread(cells, v)
    assert np.allclose(q.sum(axis=0), v.sum(axis=0), rtol=0, atol=1e-13)
    phi = rng.normal(size=mesh.n_cells)
    assert kern.gather(cells, phi) @ v[:, 0] == pytest.approx(phi @ q[:, 0], rel=1e-12)
    assert np.allclose(kern.smooth(np.ones(mesh.n_cells)), 1.0, rtol=0, atol=1e-14)


@pytest.mark.parametrize("ratio", [0.0, -0.1, 1.5, float("nan")])
def test_bad_ratio_is_named(ratio):
    with pytest.raises(ValueError, match=f"ratio = {ratio!r}"):
        anisotropic_weights([1e-6], [[1e-3, 0, 0]], [0], [1], np.eye(3)[:2], ratio)


def test_gap_normals_bad_input_is_named():
    with pytest.raises(ValueError, match="reach = -1.0"):
        gap_normals(np.zeros((1, 3)), np.ones((2, 3)), np.ones((2, 3)), reach=-1.0)
    with pytest.raises(ValueError, match="same number"):
        gap_normals(np.zeros((1, 3)), np.ones((2, 3)), np.ones((1, 3)))


EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "quick_90deg_jrc31.toml"


def _fluid(**fluid):
    data = tomllib.loads(EXAMPLE.read_text())
    data["fluid"].update(fluid)
    return data


def test_config_reads_kernel_width_across():
    from transport.runconfig import parse_config

    cfg = parse_config(_fluid(model="volume", spread="diffusion", kernel_width_across="0.3 mm"))
    assert cfg.fluid.kernel_width_across == pytest.approx(3e-4, rel=1e-15)
    assert parse_config(_fluid(model="volume", spread="diffusion")).fluid.kernel_width_across is None


@pytest.mark.parametrize("fluid, match", [
    (dict(model="volume", spread="diffusion", kernel_width_across="0 mm"), "kernel_width_across = '0 mm'"),
    (dict(model="volume", spread="diffusion", kernel_width_across="-1 mm"), "kernel_width_across = '-1 mm'"),
    (dict(model="volume", spread="diffusion", kernel_width_across="1 mm"), "kernel_width_across = 0.001 m must be at"),
    (dict(model="volume", spread="gaussian", kernel_width_across="0.3 mm"), "is for model = 'volume' with spread"),
    (dict(model="gap", kernel_width_across="0.3 mm"), "kernel_width_across = '0.3 mm' is for model = 'volume'"),
])
def test_config_rejects_bad_kernel_width_across(fluid, match):
    from transport.runconfig import parse_config

    with pytest.raises(ValueError, match=match):
        parse_config(_fluid(**fluid))


def test_volume_model_names_a_bad_kernel_width_across():
    from transport.coupling.verify_two_way import bed_channel
    from transport.fluid import FluidSolver
    from transport.fluid_models import VolumeModel

    s = FluidSolver(bed_channel(3e-3, 3e-3, 1e-3), 1000.0, 1e-3, inlet_velocity=0.01)
    with pytest.raises(ValueError, match="kernel_width_across = 0.0003 is for spread = 'diffusion'"):
        VolumeModel(s, kernel_width=1e-3, kernel_width_across=3e-4)
    with pytest.raises(ValueError, match=r"kernel_width_across = 0.002 must lie in \(0, kernel_width = 0.001\]"):
        VolumeModel(s, kernel_width=1e-3, spread="diffusion", kernel_width_across=2e-3)
    with pytest.raises(ValueError, match="no wall patch"):  # bed_channel's sides are symmetry planes: no gap
        VolumeModel(s, kernel_width=1e-3, spread="diffusion", kernel_width_across=3e-4)
