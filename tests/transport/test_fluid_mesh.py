"""FV mesh: geometry of every cell type, face topology, patches, errors, reading a roughfrac .msh."""

import numpy as np
import pytest

from transport.fluid import FVMesh, read_fv_mesh, slot_mesh

# gmsh reference elements (node order as gmsh / meshio)
TET = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
PYR = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0], [0, 0, 1.0]])
WEDGE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1.0]])
HEX = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1.0]])


def _single(ctype, pts):
    from transport.fluid.mesh import CELL_FACES

    conn = np.arange(len(pts))[None, :]
    tris = [f for f in CELL_FACES[ctype] if len(f) == 3]
    quads = [f for f in CELL_FACES[ctype] if len(f) == 4]
    boundary = []
    if tris:
        boundary.append(("triangle", conn[0][np.array(tris)], 0))
    if quads:
        boundary.append(("quad", conn[0][np.array(quads)], 0))
    return FVMesh.from_cells(pts, [(ctype, conn)], boundary, ["wall"], require_inlet_outlet=False)


@pytest.mark.parametrize("ctype, pts, volume, centroid", [
    ("tetra", TET, 1 / 6, [0.25, 0.25, 0.25]),           # V = 1/6, centroid = mean of the 4 nodes
    ("pyramid", PYR, 4 / 3, [0, 0, 0.25]),               # V = base 4 x height 1 / 3, centroid h/4 above the base
    ("wedge", WEDGE, 0.5, [1 / 3, 1 / 3, 0.5]),          # triangle area 1/2 x height 1; triangle centroid
    ("hexahedron", HEX, 1.0, [0.5, 0.5, 0.5]),
])
def test_reference_cells(ctype, pts, volume, centroid):
    m = _single(ctype, pts)
    assert m.cell_volume[0] == pytest.approx(volume, rel=1e-12)
    assert np.allclose(m.cell_centre[0], centroid, atol=1e-12)
    # closed cell: the outward area vectors sum to zero (divergence theorem of a constant)
    assert np.abs(m.face_area.sum(axis=0)).max() < 1e-12
    # and sum_f x_f . S_f / 3 = V (divergence theorem of x)
    assert np.einsum("ij,ij->", m.face_centre, m.face_area) / 3 == pytest.approx(volume, rel=1e-12)


def test_mixed_hex_and_wedges_share_faces():
    """A 2 x 1 x 1 box: a hexahedron beside two wedges that split the second cube along a diagonal."""
    pts = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1, 2)], float)
    idx = {tuple(p): i for i, p in enumerate(pts.astype(int).tolist())}
    i = lambda x, y, z: idx[(x, y, z)]  # noqa: E731
    hexa = [[i(0, 0, 0), i(1, 0, 0), i(1, 1, 0), i(0, 1, 0), i(0, 0, 1), i(1, 0, 1), i(1, 1, 1), i(0, 1, 1)]]
    wedges = [[i(1, 0, 0), i(2, 0, 0), i(2, 1, 0), i(1, 0, 1), i(2, 0, 1), i(2, 1, 1)],
              [i(1, 0, 0), i(2, 1, 0), i(1, 1, 0), i(1, 0, 1), i(2, 1, 1), i(1, 1, 1)]]
    # boundary: the faces that occur once (found here by brute force, independently of the builder)
    from transport.fluid.mesh import CELL_FACES
    faces = []
    for conn, ct in ((hexa, "hexahedron"), (wedges, "wedge")):
        for c in conn:
            for lf in CELL_FACES[ct]:
                faces.append(tuple(c[k] for k in lf))
    keys = [tuple(sorted(f)) for f in faces]
    bnd = [f for f, k in zip(faces, keys) if keys.count(k) == 1]
    tris = [f for f in bnd if len(f) == 3]
    quads = [f for f in bnd if len(f) == 4]
    m = FVMesh.from_cells(pts, [("hexahedron", hexa), ("wedge", wedges)],
                          [("triangle", tris, 0), ("quad", quads, 0)], ["wall"], require_inlet_outlet=False)
    assert m.n_cells == 3 and m.n_internal_faces == 2  # hex|wedge quad, wedge|wedge diagonal quad
    assert m.cell_volume.sum() == pytest.approx(2.0, rel=1e-12)
    assert m.quality().closed < 1e-12


def test_slot_topology_and_patches():
    m = slot_mesh(10e-3, 1e-3, 4, n_along=10)
    nx, ny = 10, 4
    assert m.n_cells == nx * ny
    # internal faces of a 10 x 4 x 1 grid: (nx-1) ny + nx (ny-1)
    assert m.n_internal_faces == (nx - 1) * ny + nx * (ny - 1)
    q = m.quality()
    assert q.volume == pytest.approx(10e-3 * 1e-3 * 0.25e-3, rel=1e-12)
    assert q.max_nonorthogonality < 1e-6
    assert q.patches["inlet"][1] == ny and q.patches["wall_main"][1] == 2 * nx
    assert q.patches["inlet"][2] == pytest.approx(1e-3 * 0.25e-3, rel=1e-12)
    # owner-outward orientation on boundary faces: S_f . (x_f - x_P) > 0
    ni = m.n_internal_faces
    assert np.all(np.einsum("ij,ij->i", m.face_area[ni:], m.face_centre[ni:] - m.cell_centre[m.owner[ni:]]) > 0)
    assert "patch inlet" in q.report()


def test_inverted_cell_is_an_error():
    pts = TET.copy()
    with pytest.raises(ValueError, match="inverted"):
        FVMesh.from_cells(pts, [("tetra", [[0, 2, 1, 3]])], [], ["wall"], require_inlet_outlet=False)


def test_missing_outlet_and_unlabelled_faces_are_errors():
    from transport.fluid.mesh import CELL_FACES

    conn = np.arange(8)
    quads = conn[np.array(CELL_FACES["hexahedron"])]
    with pytest.raises(ValueError, match="no outlet"):
        FVMesh.from_cells(HEX, [("hexahedron", [conn])], [("quad", quads, [0, 0, 0, 0, 0, 1])], ["inlet", "wall"])
    with pytest.raises(ValueError, match="belong to no physical group"):
        FVMesh.from_cells(HEX, [("hexahedron", [conn])], [("quad", quads[:5], 0)], ["wall"],
                          require_inlet_outlet=False)
    with pytest.raises(ValueError, match="must start with"):
        FVMesh.from_cells(HEX, [("hexahedron", [conn])], [("quad", quads, 0)], ["side"])


def test_read_roughfrac_layered_msh(tmp_path):
    """roughfrac's layered prism mesh of a smooth slot, through its .msh: volume and patches survive."""
    from roughfrac.layered import layered_segment_mesh, write_layered_msh
    from roughfrac.walls import planar_walls

    walls = planar_walls(0.01, 0.004, 0.001, 0.0005)
    lm = layered_segment_mesh(walls, 4)
    path = tmp_path / "slot.msh"
    write_layered_msh(lm, path)
    m = read_fv_mesh(path)
    assert m.cell_type_counts() == {"wedge": lm.n_cells}
    assert m.cell_volume.sum() == pytest.approx(lm.volume(), rel=1e-12)
    assert set(m.patch_names) == {"inlet", "outlet_main", "wall_main"}
    q = m.quality()
    assert q.patches["inlet"][2] == pytest.approx(0.004 * 0.001, rel=1e-9)  # height x aperture
    assert q.closed < 1e-12


def test_small_cells_warn_with_counts():
    """Cells of (0.25 mm)^3 = 1.56e-11 m3 against a 0.6 mm grain (1.13e-10 m3): all 40 are smaller."""
    m = slot_mesh(10e-3, 1e-3, 4, n_along=10)
    with pytest.warns(UserWarning, match="40 of 40 cells"):
        assert m.warn_small_cells(np.pi / 6 * 0.6e-3**3) == 40
    assert m.warn_small_cells(1e-12) == 0
    with pytest.raises(ValueError, match="particle_volume"):
        m.warn_small_cells(-1.0)
