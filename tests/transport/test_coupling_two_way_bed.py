"""Fixed packed bed of real DEM grains, frozen, in a channel: the pressure drop through the full coupled path.

Packs: spheres of 1 mm poured by the DEM (friction 0.3, restitution 0.1) along -x onto x = 6 mm, periodic
in y, z over 8 mm, 12 mm deep (880 grains) and 24 mm deep (1760 grains) (``benchmarks/frozen_pack.py
[--height 24]`` wrote tests/transport/data/frozen_pack_seed0.npz and frozen_pack_24mm_seed0.npz, with their
config, seed and commit; pouring takes minutes on a busy machine). Channel: 1 mm hexahedra, symmetry
sides, water at U = 0.1 mm/s (Re_p = 0.1); kernel sigma = 1.5 mm; implicit split, 12 PISO steps of 0.05 s
(steady). Measured: -dp/dx between cross-sections 3 sigma inside the bed's ends, alpha the mean cell void
fraction between them.

Expected, two ways:

1. the law with the resistance the fluid actually carries, cell by cell: ``-alpha dp/dx = K_imp u`` with
   ``U = alpha u`` gives ``-dp/dx = U K_imp / alpha²`` per cell; slabs across the flow in series, each
   slab's cells in parallel. The coupled path must reproduce it (3 %): it checks the kernel, the split
   and the pressure solve together.
2. the law at the bed's *mean* alpha (Ergun's equation; Di Felice's fixed-bed value), the issue's 3 %.
   The kernel is the balanced one (``exchange.kernel_balance``): cut at the side planes, the plain kernel
   made the cell void fraction vary with the distance from them (std 0.084 over the cells; a wall cell
   receives ``ln 2`` of the bulk solid), and the resistance, convex in alpha, came out 18 % (Ergun) and
   20 % (Di Felice) below the mean-alpha law. Balanced, the std is 0.016 (the pack's own fluctuation at
   this sigma) and, in the 24 mm bed, the coupled path is 2.0 % (Ergun) and 2.8 % (Di Felice) below it:
   met. In the 12 mm bed it is 8 % and 12 % below: the grains' alpha is the kernel mean of the cell
   alpha, smoothed twice (a Gaussian of sqrt(2) sigma, reach 6.4 mm), so near both ends of a 12 mm bed
   every grain in the measured slabs gathers some of the open fluid beyond the bed (0.42 against the
   cells' 0.395 at 1.5 mm inside the window). Pinned, not a tolerance, so that a change shows.

The diffusion kernel (``spread="diffusion"``, ``coupling.diffusion``: each grain into its nearest cell, the
cell fields smoothed by 9 explicit sweeps to the same sigma, zero flux at the walls) through the same
path: 24 mm bed Ergun -2.0 %, Di Felice -2.9 % against the mean-alpha law (met), +0.8 % / +1.1 % against the
cell-resolved law; cell alpha std 0.018 (the Gaussian's 0.016: the grain sits at its cell's centre, a
displacement of up to half a cell); 12 mm bed -9.2 % / -12.8 % (the Gaussian's -8.3 / -11.6 %), pinned.

Ratio Di Felice / Ergun in the 24 mm bed: measured 0.987; the laws at its alpha = 0.387, Re_p = 0.1: 0.994.
Darcy permeability ``mu U / (-dp/dx)`` = 1.05e-9 m², against Kozeny–Carman ``d² alpha³ / (180 (1 - alpha)²)``
= 8.57e-10 m² (x 1.22: Ergun's viscous term is Kozeny–Carman with 150 for 180, a permeability 1.2 times
larger, and the coupled path's gradient is 2 % below Ergun's).
"""

from pathlib import Path

import numpy as np
import pytest

from transport.coupling.verify_two_way import fixed_bed

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def packs():
    return {depth: np.load(DATA / name)["position"]
            for depth, name in ((12, "frozen_pack_seed0.npz"), (24, "frozen_pack_24mm_seed0.npz"))}


@pytest.fixture(scope="module")
def beds(packs):
    return {(law, depth): fixed_bed(law, positions=packs[depth]) for law in ("ergun", "di_felice") for depth in packs}


@pytest.mark.parametrize("depth", [12, 24])
@pytest.mark.parametrize("law", ["ergun", "di_felice"])
def test_pressure_gradient_is_the_law_of_the_resistance_field(beds, law, depth):
    r = beds[law, depth]
    assert r["re_p"] == pytest.approx(0.1)
    assert abs(r["gradient"] / r["expected_slabs"] - 1) < 0.03, r


@pytest.mark.parametrize("law", ["ergun", "di_felice"])
@pytest.mark.parametrize("kernel_beds", ["beds", "diffusion_beds"])
def test_pressure_gradient_is_the_mean_alpha_law_in_the_deep_bed(request, kernel_beds, law):
    # either kernel (the Gaussian's beds, the diffusion kernel's): the 24 mm bed meets both laws
    r = request.getfixturevalue(kernel_beds)[law, 24]
    assert r["alpha"] == pytest.approx(0.387, abs=0.005)
    assert r["alpha_std"] < 0.02
    assert abs(r["gradient"] / r["expected"] - 1) < 0.03, r
    assert abs(r["gradient"] / r["expected_slabs"] - 1) < 0.03, r


@pytest.mark.parametrize("law, low", [("ergun", -0.083), ("di_felice", -0.116)])
def test_short_bed_gathers_the_open_ends(beds, law, low):
    # measured, not a tolerance: the deviation of the coupled path from the law at the mean alpha in the
    # 12 mm bed, where no grain of the measured slabs is beyond the gathered alpha's reach from both ends
    r = beds[law, 12]
    assert r["alpha"] == pytest.approx(0.394, abs=0.005)
    assert r["alpha_std"] == pytest.approx(0.0155, abs=0.003)
    assert r["gradient"] / r["expected"] - 1 == pytest.approx(low, abs=0.01)


def test_truncated_kernel_makes_the_bed_heterogeneous(packs):
    # the kernel before the balance, cut at the side planes: the measured 18 % of issue 5, pinned
    r = fixed_bed("ergun", positions=packs[12], kernel="truncated")
    assert r["alpha_std"] == pytest.approx(0.0835, abs=0.005)
    assert r["gradient"] / r["expected"] - 1 == pytest.approx(-0.182, abs=0.01)


def test_di_felice_over_ergun_and_permeability(beds):
    e, f = beds["ergun", 24], beds["di_felice", 24]
    assert f["gradient"] / e["gradient"] == pytest.approx(0.987, abs=0.005)
    assert f["expected"] / e["expected"] == pytest.approx(0.994, abs=0.002)
    assert e["permeability"] == pytest.approx(1.047e-9, rel=0.01)
    assert e["permeability"] / e["kozeny_carman"] == pytest.approx(1.222, abs=0.02)


@pytest.fixture(scope="module")
def diffusion_beds(packs):
    return {(law, depth): fixed_bed(law, positions=packs[depth], spread="diffusion") for law in ("ergun", "di_felice")
            for depth in packs}


@pytest.mark.parametrize("law, low", [("ergun", -0.092), ("di_felice", -0.128)])
def test_diffusion_kernel_short_bed_gathers_the_open_ends(diffusion_beds, law, low):
    # measured, pinned as for the Gaussian: the short bed's slabs gather the open ends
    r = diffusion_beds[law, 12]
    assert abs(r["gradient"] / r["expected_slabs"] - 1) < 0.03, r
    assert r["gradient"] / r["expected"] - 1 == pytest.approx(low, abs=0.01)
