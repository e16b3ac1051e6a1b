"""Hydraulic aperture of rough slots in the gap model (local cubic law) against JRC and sigma/w (report only).

    python benchmarks/gap_hydraulic_aperture.py

A single fracture 100 x 50 mm, mean aperture w = 1 mm, independent Gaussian walls (seed 0) at
JRC 0, 24, 31, 46, 52 and rms heights sigma = 0.05, 0.1, 0.15 w (the aperture field then has
rms sqrt(2) sigma, less where the walls are pushed apart at 0.05 w). Mid-surface at the wall
spacing (0.5 mm), pressure drop along x, no-flow top and bottom. Prints the hydraulic aperture
b_h = (12 mu Q L / (H dp))^(1/3) over the mean of b and over the second-order estimate for a
Gaussian aperture field, b_h^3 = <b>^3 (1 - 1.5 s^2 / <b>^2) (s the rms of b; Zimmerman,
Kumar & Bodvarsson 1991, Int. J. Rock Mech. Min. Sci. 28, 325; Renshaw 1995, JGR 100, 24629).
The local cubic law is known to overpredict the flow of rough walls against 3-D (Stokes)
solutions; that comparison needs the 3-D solver on a layered mesh and is not made here.
"""

import numpy as np

from roughfrac.midsurface import build_midsurface
from roughfrac.solids import FractureSpec, build_fracture
from roughfrac.walls import wall_factory
from transport.gap import GapFlow, GapMesh, Pressure

MU, W, LEN, HEIGHT, DP = 1e-3, 1e-3, 0.1, 0.05, 10.0


def main():
    print("| JRC | σ/w | rms(b)/<b> | <b> [mm] | b_h [mm] | b_h/<b> | b_h / estimate | clipped nodes |")
    print("|---|---|---|---|---|---|---|---|")
    for frac in (0.05, 0.1, 0.15):
        for jrc in (0, 24, 31, 46, 52):
            spec = FractureSpec(main_length=LEN, height=HEIGHT, main_aperture=W, branch_length=0.0)
            fr = build_fracture(spec, wall_factory("gaussian" if jrc else "planar", 5e-4, seed=0, jrc=jrc or None,
                                                   rms_fraction=frac, mated=False))
            ms = build_midsurface(fr)
            mesh = GapMesh.from_arrays(ms.points, ms.quads, ms.aperture,
                                       groups={g: ms.group_lines(g) for g in ("inlet", "outlet_main")})
            flow = GapFlow(mesh, mu=MU, rho=1000.0, bc={"inlet": Pressure(DP), "outlet_main": Pressure(0.0)})
            flow.solve_steady()
            q = flow.flow_rates()["outlet_main"]
            bh = (12 * MU * q * LEN / (HEIGHT * DP)) ** (1 / 3)
            area = mesh.area
            bm = float(np.average(ms.aperture, weights=area))
            s = float(np.sqrt(np.average((ms.aperture - bm) ** 2, weights=area)))
            est = bm * (1 - 1.5 * s**2 / bm**2) ** (1 / 3)
            clipped = fr.main_walls.info.get("n_clipped", 0)
            print(f"| {jrc} | {frac if jrc else 0:g} | {s / bm:.3f} | {bm * 1e3:.4f} | {bh * 1e3:.4f} | {bh / bm:.4f} | "
                  f"{bh / est:.4f} | {clipped} |")


if __name__ == "__main__":
    main()
