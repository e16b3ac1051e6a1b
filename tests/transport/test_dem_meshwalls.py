"""Triangle-mesh walls: equal to the analytic plane, no double count at edges and vertices, bad input."""

import numpy as np
import pytest

from transport.config import Material, rayleigh_time
from transport.dem import DEM, PlaneWalls, TriangleWalls
from transport.dem._mesh_kernels import closest_point_on_triangle

R = 3e-4


def grid_plane(half=3e-3, n=7, z=0.0):
    """The square [-half, half]² at height z as 2 (n-1)² triangles (shared edges and vertices)."""
    xs = np.linspace(-half, half, n)
    x, y = np.meshgrid(xs, xs, indexing="ij")
    v = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return TriangleWalls(v, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]))


def material(e=0.5, mu=0.5):
    return Material(density=2650, young=1e7, poisson=0.2, restitution=e, friction=mu)


def drop(x, y, *, mesh, e=0.5):
    """A sphere falling at 0.2 m/s onto z = 0 at (x, y), no gravity: (rebound speed, steps in contact)."""
    m = material(e)
    dt = 0.01 * rayleigh_time(R, m)
    plane = None if mesh else PlaneWalls([[0, 0, 0]], [[0, 0, 1]])
    d = DEM([[x, y, R + 1e-7]], [[0, 0, -0.2]], [[0, 0, 0]], [R], m, plane, dt, gravity=(0, 0, 0),
            mesh=grid_plane() if mesh else None)
    steps = 0
    for _ in range(5000):
        d.run(1)
        if d.pos[0, 2] < R:
            steps += 1
        elif steps:
            break
    return d.vel[0, 2], steps


@pytest.mark.parametrize("x, y, where", [(0.2e-3, 0.1e-3, "face"), (0.25e-3, 0.25e-3, "diagonal edge"),
                                         (1e-3, 0.3e-3, "grid edge"), (1e-3, 1e-3, "vertex of 6 triangles")])
def test_impact_on_triangulated_plane_equals_analytic_plane(x, y, where):
    # the spec asks for 1 %; one contact per impact makes the two identical to round-off
    v_plane, n_plane = drop(x, y, mesh=False)
    v_mesh, n_mesh = drop(x, y, mesh=True)
    assert n_mesh == n_plane, where
    assert v_mesh == pytest.approx(v_plane, rel=1e-9), where
    assert v_plane == pytest.approx(0.5 * 0.2, rel=0.01)  # e = 0.5 reproduced (module docstring of contact.py)


def test_rolling_across_shared_edges_has_no_force_spike():
    # a sphere resting on the mesh under gravity rolls across ~4 grid edges and many diagonal edges:
    # the normal force stays m g (the spec: < 1 % change; a double count would double it)
    m = material(e=0.3, mu=0.5)
    dt = 0.02 * rayleigh_time(R, m)
    d = DEM([[-2e-3, -1.1e-3, R - 1e-6]], [[0, 0, 0]], [[0, 0, 0]], [R], m, None, dt, mesh=grid_plane())
    d.run(20000)  # settle
    weight = d.mass[0] * 9.81
    assert d.fadd[0, 2] == pytest.approx(weight, rel=1e-3)
    v = 0.5
    d.vel[0] = [v, 0.6 * v, 0]
    d.omega[0] = [-0.6 * v / R, v / R, 0]  # rolling without slip: v = w x (r e_z)
    fz = []
    for _ in range(1600):  # sampled every 10 steps; a double count would last ~200 steps per edge
        d.run(10)
        fz.append(d.fadd[0, 2])
    travelled = d.pos[0, 0] + 2e-3
    assert travelled > 3.5e-3  # crossed grid lines x = -1, 0, 1 mm and diagonals
    fz = np.array(fz)
    assert np.max(np.abs(fz / weight - 1)) < 0.01  # measured 1.3e-11


def test_one_contact_in_a_convex_and_two_in_a_concave_corner():
    m = material()
    dt = 0.02 * rayleigh_time(R, m)
    # a ridge: two faces meeting at the x axis at 160° (convex); a sphere on the ridge line touches the edge once
    s = np.sin(np.radians(10))
    c = np.cos(np.radians(10))
    v = np.array([[-2e-3, 0, 0], [2e-3, 0, 0], [-2e-3, 2e-3 * c, -2e-3 * s], [2e-3, 2e-3 * c, -2e-3 * s],
                  [-2e-3, -2e-3 * c, -2e-3 * s], [2e-3, -2e-3 * c, -2e-3 * s]])
    f = np.array([[0, 1, 3], [0, 3, 2], [0, 4, 5], [0, 5, 1]])
    ridge = TriangleWalls(v, f)
    d = DEM([[0, 0, R - 1e-6]], [[0, 0, 0]], [[0, 0, 0]], [R], m, None, dt, gravity=(0, 0, 0), mesh=ridge)
    assert d.run(1).mesh_contacts == 1
    # a valley (the same mesh flipped): a sphere resting in it touches both faces
    valley = TriangleWalls(v * [1, 1, -1], f)
    z = R / c - 1e-6  # centre above the crease at which both faces are at distance R - 1e-6 c
    d = DEM([[0, 0, z]], [[0, 0, 0]], [[0, 0, 0]], [R], m, None, dt, gravity=(0, 0, 0), mesh=valley)
    assert d.run(1).mesh_contacts == 2
    assert abs(d.fadd[0, 1]) < 1e-12 * abs(d.fadd[0, 2])  # the two pushes cancel sideways


def test_closest_point_features():
    a, b, c = (0, 0, 0), (1, 0, 0), (0, 1, 0)
    assert closest_point_on_triangle(0.2, 0.2, 1, *a, *b, *c)[3] == 0
    assert closest_point_on_triangle(0.5, -1, 0, *a, *b, *c)[3] == 1  # edge AB
    assert closest_point_on_triangle(1, 1, 0, *a, *b, *c)[3] == 2  # edge BC
    assert closest_point_on_triangle(-1, 0.5, 0, *a, *b, *c)[3] == 3  # edge CA
    assert closest_point_on_triangle(-1, -1, 0, *a, *b, *c)[3] == 4
    assert closest_point_on_triangle(2, -0.1, 0, *a, *b, *c)[3] == 5
    q = closest_point_on_triangle(1, 1, 5, *a, *b, *c)
    assert q[:3] == pytest.approx((0.5, 0.5, 0))


def test_bad_meshes_are_refused():
    with pytest.raises(ValueError, match="zero area"):
        TriangleWalls([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
    with pytest.raises(ValueError, match="face indices"):
        TriangleWalls([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]])
    assert grid_plane().open_edges() == 4 * 6  # an open patch: its border edges


def test_mesh_from_stl_file(tmp_path):
    import meshio

    g = grid_plane()
    path = tmp_path / "plane.stl"
    meshio.write(path, meshio.Mesh(g.vertices, [("triangle", g.faces)]))
    back = TriangleWalls.from_file(path)
    assert back.n_faces == g.n_faces


def test_a_domain_that_does_not_close_is_refused():
    m = material()
    with pytest.raises(ValueError, match="do not close the domain: 24 edges"):
        DEM([[0, 0, 1e-3]], [[0, 0, 0]], [[0, 0, 0]], [R], m, None, 1e-6, mesh=grid_plane(), domain=grid_plane())


def test_mesh_contact_slots_grow_in_a_fine_pit():
    # a sphere in a shallow conical pit of 16 triangles touches all 16 faces: more than the 8 slots a
    # grain starts with, so the slots grow (and the 16 pushes add up to a vertical force only)
    m = material()
    k = 16
    ang = 2 * np.pi * np.arange(k) / k
    slope = np.tan(np.radians(10))
    ring = np.column_stack([2e-3 * np.cos(ang), 2e-3 * np.sin(ang), np.full(k, 2e-3 * slope)])
    v = np.vstack([[0, 0, 0], ring])
    f = np.array([[0, 1 + i, 1 + (i + 1) % k] for i in range(k)])
    pit = TriangleWalls(v, f)
    z = (R - 1e-6) / np.cos(np.radians(10))  # centre height at which the cone is R - 1e-6 away
    d = DEM([[0, 0, z]], [[0, 0, 0]], [[0, 0, 0]], [R], m, None, 0.02 * rayleigh_time(R, m), gravity=(0, 0, 0),
            mesh=pit)
    assert d.run(1).mesh_contacts == k
    assert d.mkey.shape[1] >= k
    assert abs(d.fadd[0, 0]) < 1e-12 * d.fadd[0, 2] and d.fadd[0, 2] > 0
