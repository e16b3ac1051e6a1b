"""Gap model: bad meshes and bad settings give errors that name the place and the allowed range."""

import meshio
import numpy as np
import pytest

from transport.gap import GapFlow, GapMesh, Pressure, Velocity, read_gap_mesh, slot_mesh

MU, RHO = 1e-3, 1000.0


def cross_mesh(share_junction=True):
    """A crossing of two unit-square sheets along the z axis: 4 quads on the line x = y = 0, z in [0, 1]."""
    pts = [[0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [-1, 0, 0], [-1, 0, 1],
           [0, 1, 0], [0, 1, 1], [0, -1, 0], [0, -1, 1]]
    quads = [[0, 2, 3, 1], [4, 0, 1, 5], [0, 6, 7, 1], [8, 0, 1, 9]]
    if not share_junction:  # the second sheet has its own copy of the junction nodes
        pts += [[0, 0, 0], [0, 0, 1]]
        quads[2] = [10, 6, 7, 11]
        quads[3] = [8, 10, 11, 9]
    groups = {"inlet": [[4, 5]], "outlet_main": [[2, 3]], "outlet_branch_1": [[6, 7]],
              "outlet_branch_2": [[8, 9]], "junction": [[0, 1]]}
    return np.array(pts, float) * 0.01, np.array(quads), groups


def test_cross_mesh_is_a_junction_of_four():
    pts, quads, groups = cross_mesh()
    mesh = GapMesh.from_arrays(pts, quads, np.full(4, 1e-3), groups=groups)
    assert mesh.edge_n_cells[mesh.group_edges("junction")].tolist() == [4]
    flow = GapFlow(mesh, mu=MU, rho=RHO, bc={"inlet": Velocity(0.01), "outlet_main": Pressure(0.0),
                                              "outlet_branch_1": Pressure(0.0), "outlet_branch_2": Pressure(0.0)})
    flow.solve_steady()
    q = flow.flow_rates()
    # three equal arms from the junction: a third each
    assert [q[k] for k in ("outlet_main", "outlet_branch_1", "outlet_branch_2")] == pytest.approx(
        [-q["inlet"] / 3] * 3, rel=1e-12)


def test_junction_that_does_not_close():
    pts, quads, groups = cross_mesh(share_junction=False)
    with pytest.raises(ValueError, match=r"junction line 0 \(nodes \[0, 1\]\) at \(0, 0, 0.005\) m is shared by 2 "
                                         r"cell\(s\).*does not close"):
        GapMesh.from_arrays(pts, quads, np.full(4, 1e-3), groups=groups)
    # a junction line that is no edge at all
    pts, quads, groups = cross_mesh()
    groups["junction"] = [[0, 3]]
    with pytest.raises(ValueError, match="junction line 0 .* is not an edge of any cell: the junction does not close"):
        GapMesh.from_arrays(pts, quads, np.full(4, 1e-3), groups=groups)
    # an edge shared by four cells that nobody called a junction
    pts, quads, groups = cross_mesh()
    del groups["junction"]
    with pytest.raises(ValueError, match=r"edge \[0, 1\] at \(0, 0, 0.005\) m is shared by 4 cells but is not in "
                                         "the 'junction' line group"):
        GapMesh.from_arrays(pts, quads, np.full(4, 1e-3), groups=groups)


@pytest.mark.parametrize("bad", [0.0, -1e-4, np.nan, np.inf])
def test_non_positive_aperture_names_the_cell(bad):
    pts, quads, groups = cross_mesh()
    b = np.full(4, 1e-3)
    b[2] = bad
    with pytest.raises(ValueError, match=r"aperture of cell 2 at \(0, 0.005, 0.005\) m is .* apertures must be finite "
                                         r"and > 0 \(1 cells fail\)"):
        GapMesh.from_arrays(pts, quads, b, groups=groups)


def test_files_without_aperture_or_with_bad_aperture(tmp_path):
    pts, quads, groups = cross_mesh()
    plain = meshio.Mesh(pts, [("quad", quads)])
    plain.write(tmp_path / "plain.vtu")
    with pytest.raises(ValueError, match=r"plain.vtu: no cell data 'aperture' \(cell data: \[\]\)"):
        read_gap_mesh(tmp_path / "plain.vtu")
    neg = meshio.Mesh(pts, [("quad", quads)], cell_data={"aperture": [np.array([1e-3, 1e-3, 1e-3, -1e-3])]})
    neg.write(tmp_path / "neg.vtu")
    with pytest.raises(ValueError, match=r"neg.vtu: aperture of cell 3 at \(0, -0.005, 0.005\) m is -0.001 m"):
        read_gap_mesh(tmp_path / "neg.vtu")
    lines = meshio.Mesh(pts, [("line", np.array([[0, 1]]))])
    lines.write(tmp_path / "lines.vtu")
    with pytest.raises(ValueError, match=r"lines.vtu: no triangle or quad cells \(types: \['line'\]\)"):
        read_gap_mesh(tmp_path / "lines.vtu")
    with pytest.raises(FileNotFoundError, match="missing.msh"):
        read_gap_mesh(tmp_path / "missing.msh")


def test_bad_groups_and_conditions():
    mesh = slot_mesh(np.linspace(0, 0.01, 5), np.linspace(0, 0.004, 3), 1e-3)
    with pytest.raises(ValueError, match="at least one line group needs a Pressure condition"):
        GapFlow(mesh, mu=MU, rho=RHO, bc={"inlet": Velocity(0.1), "outlet_main": Velocity(-0.1)})
    with pytest.raises(ValueError, match=r"boundary condition for 'outlet_x': no such line group; groups: "
                                         r"\('inlet', 'outlet_main'\)"):
        GapFlow(mesh, mu=MU, rho=RHO, bc={"outlet_x": Pressure(0.0)})
    with pytest.raises(ValueError, match=r"boundary value of 'inlet' must be finite, a scalar or one per edge \(2\), "
                                         r"got shape \(3,\)"):
        GapFlow(mesh, mu=MU, rho=RHO, bc={"inlet": Velocity([0.1, 0.1, 0.1]), "outlet_main": Pressure(0.0)})
    with pytest.raises(ValueError, match="mu = -1.0 must be a finite number > 0"):
        GapFlow(mesh, mu=-1.0, rho=RHO, bc={"outlet_main": Pressure(0.0)})
    pts = mesh.points
    with pytest.raises(ValueError, match=r"line 0 of group 'inlet' \(nodes \[1, 6\]\) at \(0.0025, 0, 0.001\) m is "
                                         "shared by 2 cells; a boundary line must be an edge of exactly one cell"):
        GapMesh.from_arrays(pts, mesh.cells, mesh.aperture, groups={"inlet": [[1, 6]]})
    flow = GapFlow(mesh, mu=MU, rho=RHO, bc={"outlet_main": Pressure(0.0)})
    with pytest.raises(ValueError, match=r"void fraction of cell 1 is 0.0; it must lie in \(0, 1\]"):
        flow.set_void_fraction(np.array([1.0, 0.0, 1, 1, 1, 1, 1, 1]))
    with pytest.raises(ValueError, match=r"particle force must be a finite \(8, 3\) array"):
        flow.set_particle_force(np.zeros((8, 2)))
    with pytest.raises(ValueError, match=r"dt = 0.0 must be a finite number > 0 \[s\]"):
        flow.step(0.0)


def test_a_part_without_pressure_level():
    # two separate slots, only the first has an outlet
    a = slot_mesh(np.linspace(0, 0.01, 3), np.linspace(0, 0.004, 2), 1e-3)
    pts = np.concatenate([a.points, a.points + [0, 0.01, 0]])
    cells = np.concatenate([a.cells, a.cells + len(a.points)])
    mesh = GapMesh.from_arrays(pts, cells, np.full(4, 1e-3), groups={"outlet_main": a.groups["outlet_main"]})
    with pytest.raises(ValueError, match=r"the part of the mesh around cell 2 at \(0.0025, 0.01, 0.002\) m has no "
                                         "Pressure boundary"):
        GapFlow(mesh, mu=MU, rho=RHO, bc={"outlet_main": Pressure(0.0)})
