"""Pour grains into a rough slot built with roughfrac and watch them settle in ParaView.

    python examples/pour_into_rough_slot.py                       # 5000 grains, pyramid walls
    python examples/pour_into_rough_slot.py --walls gaussian --n 2000 --steps 60000 -o pour_gauss

The slot (20 mm long, 40 mm tall, 6 mm = 10 grain diameters wide) is closed:
its two rough walls, the two ends, floor and roof are one triangle mesh, which
the DEM reads as plain arrays (transport never imports roughfrac). Grains of
0.6 mm (2650 kg/m³, E = 1e7 Pa reduced from quartz's, e = 0.7, mu = 0.5, cdt
rolling friction 0.01) are placed at random in the upper slot and fall. Written
to the output folder: ``walls.stl``, ``grains_NNNNNN.vtu`` snapshots (open the
series in ParaView, glyph by ``radius``) and ``summary.json`` (escapes, bulk
packing fraction, bed height, particle-steps per second).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from roughfrac.io.stl import write_stl
from roughfrac.solids import segment_solid
from roughfrac.walls import pyramid_walls, rough_walls
from transport.bench.pour import bulk_packing_fraction
from transport.config import Material, rayleigh_time
from transport.dem import DEM, TriangleWalls
from transport.dem.insertion import random_fill
from transport.io.vtk import write_particles_vtu

R = 3e-4
APERTURE = 6e-3
LENGTH, HEIGHT = 20e-3, 40e-3


def build_slot(kind: str, seed: int):
    if kind == "pyramid":
        walls = pyramid_walls(LENGTH, HEIGHT, APERTURE, base=1e-3, pyramid_height=1e-3, pattern="checkerboard")
    else:
        walls = rough_walls(LENGTH, HEIGHT, APERTURE, 0.5e-3, rng=np.random.default_rng(seed), corr_length=1.5e-3,
                            rms=0.4e-3)
    return segment_solid(walls, start_patch="inlet", end_patch="outlet_main", wall_patch="wall_main"), walls


def plot_bed(dem, path, *, title):
    """Side view (x-z) of the grains, coloured by their position across the aperture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 8))
    sc = ax.scatter(dem.pos[:, 0] * 1e3, dem.pos[:, 2] * 1e3, c=dem.pos[:, 1] * 1e3, s=4, cmap="viridis")
    ax.set_xlim(0, LENGTH * 1e3)
    ax.set_ylim(0, HEIGHT * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x along the slot [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(title, fontsize=9)
    fig.colorbar(sc, ax=ax, label="y across the aperture [mm]")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walls", choices=("pyramid", "gaussian"), default="pyramid")
    ap.add_argument("--n", type=int, default=5000, help="grains (default 5000)")
    ap.add_argument("--steps", type=int, default=200000, help="DEM steps (default 2e5; dt = 0.15 Rayleigh times)")
    ap.add_argument("--snapshots", type=int, default=10, help="VTK snapshots over the run (default 10)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("-o", "--out", default="pour_out", help="output folder (default pour_out)")
    ap.add_argument("--png", action="store_true", help="also save a side view of the bed (needs matplotlib)")
    args = ap.parse_args(argv)
    if args.n < 1 or args.steps < 1 or args.snapshots < 1:
        print("error: --n, --steps and --snapshots must be >= 1", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    solid, walls = build_slot(args.walls, args.seed)
    write_stl(solid, out / "walls.stl")
    mesh = TriangleWalls(solid.vertices, solid.faces)
    material = Material(density=2650, young=1e7, poisson=0.2, restitution=0.7, friction=0.5,
                        rolling_friction=0.01, rolling_model="cdt")
    y0, y1 = float(walls.front.max()), float(walls.back.min())  # clear of the wall roughness
    try:
        pos = random_fill([R, y0, 1.2e-3], [LENGTH - R, y1, HEIGHT - 1e-3], np.full(args.n, R),
                          rng=np.random.default_rng(args.seed))
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    dem = DEM(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(args.n, R), material, None,
              0.15 * rayleigh_time(R, material), mesh=mesh, skin=0.5 * R)
    chunk = max(1, args.steps // args.snapshots)
    done, t0 = 0, time.perf_counter()
    write_particles_vtu(out / "grains_000000.vtu", dem.state_by_id())
    while done < args.steps:
        k = min(chunk, args.steps - done)
        dem.run(k)
        done += k
        write_particles_vtu(out / f"grains_{done:06d}.vtu", dem.state_by_id())
        rate = dem.n * done / (time.perf_counter() - t0)
        print(f"\r{done}/{args.steps} steps  t = {dem.time * 1e3:.1f} ms  KE = {sum(dem.kinetic_energy()):.3g} J  "
              f"{rate / 1e6:.2f} M particle-steps/s", end="", flush=True)
    print()
    loop_s = time.perf_counter() - t0
    escapes = int(np.sum(~mesh.contains(dem.pos)))
    bed = float(np.percentile(dem.pos[:, 2] + R, 99))
    phi = bulk_packing_fraction(dem.pos, dem.radius, [4 * R, y0 + 4 * R, 4 * R], [LENGTH - 4 * R, y1 - 4 * R,
                                                                                 bed - 4 * R])
    summary = {"walls": args.walls, "grains": args.n, "steps": args.steps, "dt_s": dem.dt, "escapes": escapes,
               "bulk_packing_fraction": phi, "bed_height_m": bed, "kinetic_energy_J": sum(dem.kinetic_energy()),
               "particle_steps_per_s": dem.n * args.steps / loop_s, "note": "rate includes VTK writing"}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if args.png:
        plot_bed(dem, out / "bed.png", title=f"{args.n} grains in a {args.walls}-walled slot after {args.steps} steps")
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
