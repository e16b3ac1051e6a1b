"""Grains poured into closed rough-wall containers built with roughfrac (pyramid and Gaussian walls).

The spec: no grain escapes; in a container at least 10 diameters wide the bulk packing fraction
lies between random loose and random close packing (0.55-0.64; Onoda & Liniger 1990 give 0.555
for the loosest stable packing of frictional spheres, Scott & Kilgour 1969 0.637 for the densest
random one). The fast tier pours 2000 grains; the full 5000-grain, 2e5-step pour is marked slow.
"""

import numpy as np
import pytest

from roughfrac.solids import segment_solid
from roughfrac.walls import pyramid_walls, rough_walls
from transport.bench.pour import bulk_packing_fraction, pour
from transport.config import Material
from transport.dem import TriangleWalls

R = 3e-4
APERTURE = 6e-3  # 10 grain diameters


def container(kind, length, height):
    if kind == "pyramid":
        walls = pyramid_walls(length, height, APERTURE, base=1e-3, pyramid_height=1e-3, pattern="checkerboard")
    else:
        walls = rough_walls(length, height, APERTURE, 0.5e-3, rng=np.random.default_rng(0), corr_length=1.5e-3,
                            rms=0.4e-3)
    solid = segment_solid(walls, start_patch="inlet", end_patch="outlet_main", wall_patch="wall_main")
    inner = (float(walls.front.max()), float(walls.back.min()))  # the fill box (random_fill insets by R)
    return TriangleWalls(solid.vertices, solid.faces), walls, inner


def material():
    return Material(density=2650, young=1e7, poisson=0.2, restitution=0.7, friction=0.5, rolling_friction=0.01,
                    rolling_model="cdt")


def test_bulk_packing_fraction_of_a_known_lattice():
    # simple cubic lattice of touching spheres: pi/6 = 0.5236 in any box of whole cells
    g = (np.stack(np.meshgrid(*[np.arange(12)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) * 2 * R
    phi = bulk_packing_fraction(g, np.full(len(g), R), [4 * R] * 3, [20 * R] * 3)
    assert phi == pytest.approx(np.pi / 6, rel=0.01)


def test_closed_mesh_contains():
    mesh, walls, (y0, y1) = container("pyramid", 4e-3, 4e-3)
    pts = np.array([[2e-3, 0, 2e-3], [2e-3, 0, 5e-3], [-1e-3, 0, 2e-3], [2e-3, 5e-3, 2e-3]])
    assert mesh.contains(pts).tolist() == [True, False, False, False]


@pytest.mark.parametrize("kind", ["pyramid", "gaussian"])
def test_pour_into_rough_slot_fast(kind):
    length, height = 8e-3, 36e-3
    mesh, walls, (y0, y1) = container(kind, length, height)
    res = pour(mesh, [R + 1e-5, y0, 1.2e-3], [length - R - 1e-5, y1, height - 1e-3], 2000, R, material(),
               steps=40000, rng=np.random.default_rng(1))
    assert res.escapes == 0
    assert 0.55 <= res.packing_fraction <= 0.64, res.packing_fraction


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["pyramid", "gaussian"])
def test_pour_5000_grains_2e5_steps(kind):
    length, height = 20e-3, 40e-3
    mesh, walls, (y0, y1) = container(kind, length, height)
    res = pour(mesh, [R + 1e-5, y0, 1.2e-3], [length - R - 1e-5, y1, height - 1e-3], 5000, R, material(),
               steps=200000, rng=np.random.default_rng(1))
    print(kind, res.escapes, res.packing_fraction, res.bed_height, res.kinetic_energy, res.particle_steps_per_s)
    assert res.escapes == 0
    assert 0.55 <= res.packing_fraction <= 0.64
