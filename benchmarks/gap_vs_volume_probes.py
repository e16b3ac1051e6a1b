"""Small probes of issue 7: grains placed by hand in the smooth settling slot, gap model or 3-D model.

    python benchmarks/gap_vs_volume_probes.py single MODEL          # one grain settling, y = 0 and 0.5 mm
    python benchmarks/gap_vs_volume_probes.py cloud MODEL           # 120 grains (5.6 % solids) settling to the floor
    python benchmarks/gap_vs_volume_probes.py dense MODEL           # 239 grains at 21 % solids (the case's loading)
    python benchmarks/gap_vs_volume_probes.py frozen MODEL          # the dense slug held in place, moving at 30 mm/s down
    python benchmarks/gap_vs_volume_probes.py force MODEL           # no grains: a body force on a 7 x 8 mm patch
    python benchmarks/gap_vs_volume_probes.py duct MODEL            # no grains: the slot's pressure drop at 0.1 m/s
    python benchmarks/gap_vs_volume_probes.py bedtop MODEL          # a packed bed held at rest, the flow over it

``MODEL`` is ``gap`` or ``volume``. The slot is the one of ``gap_vs_volume_settling.py`` (40 x 10 mm, 2 mm
aperture, planar walls, 5 cP; gap cells 1 mm, 3-D layered mesh with 4 prisms across and 1 mm in-plane), built
by its ``config_text``; the grains are the run's 0.6 mm spheres, and the coupled step is the run's
(``Simulation.step``). What differs from a run: no injection (``Simulation._inject`` is replaced by a no-op),
grains are inserted at t = 0 with zero velocity, and the fluid's previous void fraction is set to the one with
the grains (``GapFlow._alpha_prev``, ``FluidSolver.alpha_old``), so that the inserted volume does not drive a
one-step displacement surge through the storage term. The inlet speed defaults to 1e-4 m/s (the config needs
a positive one): quiescent for these purposes.

Options: ``--spread cell|gaussian`` (gap; default gaussian, the kernel of the 3-D model), ``--inflow "0.1 m/s"``,
``--spin-up S`` (fluid steps without grains first, [s]), ``--duration S``, ``--layers N`` (3-D), ``--cell-size MM``,
``--height MM`` (the slot's height), ``--viscosity CP`` (5), ``--x0 MM`` (where the cloud, slug or patch starts), ``--z0 MM`` (the force
patch's or the dense slug's offset from the floor), ``--width-columns N`` (the frozen slug's columns, 9 = 6.6 mm), ``--force-width MM`` (the force patch's, 7), ``--patch-alpha A`` (its void fraction, 1),
``--bed-height MM`` (the frozen bed's top, 5) and ``--bed-length MM`` (its length from ``--x0``, 30; ``bedtop``),
``--gap-ubar`` (gap only, a diagnostic: the grains see the cell's gap mean ū instead of the parabolic profile),
``--gap-closure brinkman`` (gap only: ``fluid.gap_closure``, the Brinkman profile and friction of the grains' drag),
``--gap-edges no_slip`` (gap only: ``fluid.gap_edges``, the in-plane viscous stress with no-slip floor and ceiling),
``--gap-drag implicit`` (gap only: ``fluid.gap_drag``, the drag on each cell's own velocity),
``--volume-spread diffusion`` (3-D only: ``fluid.spread``, default gaussian), ``--volume-width-across MM``
(3-D diffusion only: ``fluid.kernel_width_across``, the kernel's width across the gap).
Prints per sample: mean height, the fraction within 1.5 d of the floor, mean grain and fluid velocities.
Measures, does not assert.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from gap_vs_volume_settling import config_text  # noqa: E402

RADIUS = 0.3e-3


def make(args, model: str):
    from transport.cli import _geometry
    from transport.runconfig import parse_config
    from transport.runner import build_simulation

    text = config_text(model, 1.0, args.spread, args.cell_size, args.layers,
                       args.gap_closure if model == "gap" else "parabolic",
                       args.gap_edges if model == "gap" else "free_slip", args.volume_spread,
                       args.volume_width_across, gap_drag=args.gap_drag if model == "gap" else "explicit")
    text = re.sub(r'^cell_size = "1 mm"\n', f'cell_size = "{args.cell_size:g} mm"\n', text, flags=re.M)
    text = re.sub(r'^inlet_velocity = .*\n', f'inlet_velocity = "{args.inflow}"\n', text, flags=re.M)
    text = re.sub(r'^height = "0.01 m"\n', f'height = "{args.height * 1e-3:g} m"\n', text, flags=re.M)
    text = re.sub(r'^viscosity = "5 cP"\n', f'viscosity = "{args.viscosity:g} cP"\n', text, flags=re.M)
    cfg = parse_config(tomllib.loads(text))
    sim = build_simulation(cfg, _geometry(cfg))
    sim._inject = lambda dt: None
    if args.gap_ubar:
        if model != "gap":
            raise SystemExit("--gap-ubar is for the gap model")
        f = sim.fluid
        f.velocity_at = lambda loc: f._mean_velocity(loc)
    return sim


def spin_up(sim, t: float) -> None:
    for _ in range(int(round(t / sim.dt))):
        sim.step()
    sim.time = 0.0


def insert(sim, pos) -> None:
    """Grains at rest at ``pos``; the fluid's previous void fraction set to the one with them."""
    pos = np.asarray(pos, float)
    sim.dem.insert_spheres(pos, np.zeros_like(pos), np.zeros_like(pos), np.full(len(pos), RADIUS))
    sim.couple()
    f = sim.fluid
    if hasattr(f, "flow"):
        f.flow._alpha_prev = f.flow.alpha.copy()
    else:
        f.solver.alpha_old = f.solver.alpha.copy()
    sim._held = None


def lattice(x0_mm: float, spacing: float, columns: int, z0_mm: float, z_top: float, n: int, seed: int = 3,
            jitter=0.05):
    """Grains on a jittered lattice: ``columns`` in x from ``x0_mm``, rows in z from ``z0_mm`` below ``z_top``
    [mm], two across the gap (y = +-0.4 mm); a random ``n`` of them [m]."""
    rng = np.random.default_rng(seed)
    xs = x0_mm + np.arange(columns) * spacing
    zs = z0_mm + np.arange(0, 40) * spacing
    zs = zs[zs < z_top]
    p = np.array([[x, y, z] for x in xs for z in zs for y in (-0.4, 0.4)]) * 1e-3
    p = p + rng.uniform(-jitter * 1e-3, jitter * 1e-3, p.shape) * np.array([1, 0.5, 1])
    return p[rng.permutation(len(p))[:n]]


def settle(sim, pos, duration: float, every: float, label: str) -> None:
    insert(sim, pos)
    k_every = max(1, int(round(every / sim.dt)))
    t0 = time.perf_counter()
    print(f"{label}: {len(pos)} grains, fluid dt {sim.dt:.3g} s")
    for i in range(int(round(duration / sim.dt))):
        sim.step()
        if (i + 1) % k_every:
            continue
        g = sim.dem.grains()
        uf = sim.fluid.velocity_at(sim.fluid.locate(g["position"]))
        z, v = g["position"][:, 2] * 1e3, g["velocity"] * 1e3
        low = z < 0.6
        print(f"  t={sim.time:.3f} n={len(z)} z_mean={z.mean():.3f} mm near_floor={np.mean(z < 0.9):.3f} "
              f"v=({v[:, 0].mean():.1f}, {v[:, 2].mean():.2f}) uf=({uf[:, 0].mean() * 1e3:.1f}, "
              f"{uf[:, 2].mean() * 1e3:.2f}) mm/s  below 0.6 mm: {low.sum()} at vx {v[low, 0].mean() if low.any() else 0:.1f}")
    print(f"  wall {time.perf_counter() - t0:.0f} s")


def profile_ratio(f, U, centre, sel) -> str:
    """The 3-D model's profile across the 2 mm gap on the cells ``sel``: the volume-mean w of the inner half
    (|y| < 0.5 mm) against the outer half (a parabola's layer means give 2.20, a plug 1)."""
    inner = sel & (np.abs(centre[:, 1]) < 0.5e-3)
    outer = sel & (np.abs(centre[:, 1]) >= 0.5e-3)
    wi, wo = (float((U[s, 2] * f.cell_volume[s]).sum() / f.cell_volume[s].sum()) for s in (inner, outer))
    return (f"inner-half w {wi * 1e3:.2f}, outer-half w {wo * 1e3:.2f} mm/s, ratio {wi / wo:.2f} "
            "(a parabola's: 2.20; a plug's: 1)")


def frozen(sim, pos, vel, dt: float, duration: float, label: str) -> None:
    """Grains held at ``pos`` moving at ``vel`` [m/s]: the coupled fluid stepped with ``dt`` to steady state."""
    d = sim.dem
    insert(sim, pos)
    d.vel[:] = vel
    f = sim.fluid
    centre = f.flow.mesh.centre if hasattr(f, "flow") else f.solver.mesh.cell_centre
    lo, hi = pos.min(0), pos.max(0)
    sel = np.all((centre[:, [0, 2]] > lo[[0, 2]]) & (centre[:, [0, 2]] < hi[[0, 2]]), axis=1)
    n = int(round(duration / dt))
    for i in range(n):
        sim.couple()
        f.step(dt)
        if (i + 1) % max(1, n // 4):
            continue
        h = sim._held
        uf = f.velocity_at(h["loc"])
        drag = h["k"][:, None] * (uf - d.vel)
        U = f.flow.velocity if hasattr(f, "flow") else f.solver.U
        w_slug = float((U[sel, 2] * f.cell_volume[sel]).sum() / f.cell_volume[sel].sum())
        print(f"{label} t={(i + 1) * dt:.3f}: fluid w in the slug (volume mean) {w_slug * 1e3:.2f} mm/s, at the "
              f"grains {uf[:, 2].mean() * 1e3:.2f} mm/s; K mean {h['k'].mean():.4g} kg/s; drag on the grains "
              f"(sum, z) {drag[:, 2].sum() * 1e6:.1f} uN")
        if not hasattr(f, "flow"):
            print("    across the gap: " + profile_ratio(f, U, centre, sel))


BED_SPACING = 0.62e-3
"""The frozen bed's lattice spacing [m] in x and z (grains of 0.6 mm, 0.02 mm apart), three across the 2 mm gap
at y = 0, +-0.65 mm: solid fraction 0.47."""


def bed_lattice(x0_mm: float, length_mm: float, top_mm: float) -> np.ndarray:
    """The frozen bed's grain centres [m]: the lattice of ``BED_SPACING`` from ``x0_mm`` over ``length_mm``, rows
    from the floor (the lowest centre 0.31 mm up) to a top of ``top_mm`` (the top row's upper edge at most
    there)."""
    s = BED_SPACING
    xs = x0_mm * 1e-3 + s / 2 + np.arange(int(length_mm * 1e-3 / s)) * s
    zs = s / 2 + np.arange(int(top_mm * 1e-3 / s)) * s
    return np.array([[x, y, z] for x in xs for z in zs for y in (-0.65e-3, 0.0, 0.65e-3)])


def bed_top(sim, args, label: str) -> None:
    """A packed bed held at rest (:func:`bed_lattice`), the inflow over it, the coupled fluid stepped with dt 1e-4 s
    to steady state (the drag on the grains as the run applies it, ``Simulation.last_exchange``). Over the middle
    of the bed (a third of its length in from each end): the clear fluid's mean speed ``U`` above the bed (the
    cells more than 0.5 mm above the top, volume mean), the bed's drag per area ``sum F_x / (L w)`` against the
    slot's bed shear ``3.2565 mu U / w`` (a no-slip bed under the parabolic gap flow, ``dune_equilibrium.py``),
    and the top row's mean drag against a grain's buoyant weight."""
    x0 = 5.0 if args.x0 is None else args.x0
    pos = bed_lattice(x0, args.bed_length, args.bed_height)
    insert(sim, pos)
    d, f = sim.dem, sim.fluid
    d.vel[:] = 0.0
    centre = f.flow.mesh.centre if hasattr(f, "flow") else f.solver.mesh.cell_centre
    top = pos[:, 2].max()
    lo, hi = (x0 + args.bed_length / 3) * 1e-3, (x0 + 2 * args.bed_length / 3) * 1e-3
    above = (centre[:, 0] > lo) & (centre[:, 0] < hi) & (centre[:, 2] > top + RADIUS + 0.5e-3)
    middle = (pos[:, 0] > lo) & (pos[:, 0] < hi)
    row = middle & (pos[:, 2] > top - 1e-6)
    mu, w = sim.mu_f, 2e-3
    volume = 4.0 / 3.0 * np.pi * RADIUS ** 3
    weight = (float(d.grains()["mass"][0]) - sim.rho_f * volume) * float(np.linalg.norm(d.gravity))  # buoyant
    dt = 1e-4
    n = int(round((args.duration or 0.2) / dt))
    print(f"{label}: {len(pos)} grains at rest, bed top {(top + RADIUS) * 1e3:.2f} mm, the middle {lo * 1e3:.1f}-"
          f"{hi * 1e3:.1f} mm ({int(middle.sum())} grains, top row {int(row.sum())})")
    for i in range(n):
        sim.couple()
        h = sim._held
        k = h["kernel"].k if "kernel" in h else h["k"]  # the drag coefficients [kg/s] (the fused 3-D path or not)
        f.step(dt)
        sim.apply_fluid_forces()
        if (i + 1) % max(1, n // 4):
            continue
        fx = sim.last_exchange[:, 0]
        seen = fx / k  # the fluid's x velocity each grain sees (the grains at rest)
        own = f.locate(pos).cell  # each grain's own cell: what its cell holds against what it gathers
        U = f.flow.velocity if hasattr(f, "flow") else f.solver.U
        u = float((U[above, 0] * f.cell_volume[above]).sum() / f.cell_volume[above].sum())
        tau = fx[middle].sum() / ((hi - lo) * w)
        p = f.flow.pressure if hasattr(f, "flow") else f.solver.p
        grad = np.polyfit(centre[above, 0], p[above], 1)[0]  # dp/dx of the clear flow over the middle [Pa/m]
        inside = (centre[:, 0] > lo) & (centre[:, 0] < hi) & (centre[:, 2] < top - RADIUS)
        u_bed = float((U[inside, 0] * f.cell_volume[inside]).sum() / f.cell_volume[inside].sum())
        print(f"  t={(i + 1) * dt:.3f}: clear U {u * 1e3:.2f} mm/s; bed drag per area {tau:.4f} Pa against "
              f"3.2565 mu U / w = {3.2565 * mu * u / w:.4f} Pa (ratio {tau / (3.2565 * mu * u / w):.3f}); top row "
              f"F_x {fx[row].mean() * 1e9:.1f} nN = {fx[row].mean() / weight:.3f} of the buoyant weight, second "
              f"row {fx[middle & (np.abs(pos[:, 2] - (top - BED_SPACING)) < 1e-6)].mean() * 1e9:.1f} nN; clear dp/dx "
              f"{grad:.0f} Pa/m (12 mu U / w²: {12 * mu * u / w ** 2:.0f}), -dp/dx times the bed's height "
              f"{-grad * (top + RADIUS):.3f} Pa; the fluid's mean speed in the bed {u_bed * 1e3:.2f} mm/s; the top row "
              f"sees {seen[row].mean() * 1e3:.2f} mm/s with K {k[row].mean():.4g} kg/s (the second row "
              f"{seen[middle & (np.abs(pos[:, 2] - (top - BED_SPACING)) < 1e-6)].mean() * 1e3:.2f} mm/s), its own "
              f"cells hold {U[own[row], 0].mean() * 1e3:.2f} mm/s (the second row's "
              f"{U[own[middle & (np.abs(pos[:, 2] - (top - BED_SPACING)) < 1e-6)], 0].mean() * 1e3:.2f}); model A's "
              f"pressure-gradient force -V_p dp/dx {-volume * grad * 1e9:.1f} nN a grain (in the run with fluid.pressure_force only)")
    # the fluid's x velocity up one column of cells through the bed's middle (the 3-D model: its inner layers)
    x = 0.5 * (lo + hi)
    near = np.abs(centre[:, 0] - centre[np.argmin(np.abs(centre[:, 0] - x)), 0]) < 1e-9
    if not hasattr(f, "flow"):
        near &= np.abs(centre[:, 1]) < 0.5e-3
    alpha = f.flow.alpha if hasattr(f, "flow") else f.solver.alpha
    order = np.argsort(centre[near, 2])
    cells = ", ".join(f"{z * 1e3:.2f}: {u * 1e3:.2f} ({a:.2f})" for z, u, a in
                      zip(centre[near, 2][order], U[near, 0][order], alpha[near][order]))
    print(f"  the column at x = {centre[near, 0][0] * 1e3:.2f} mm, z [mm]: U_x [mm/s] (alpha): {cells}")


def force_patch(sim, args, label: str) -> None:
    """No grains: a downward body force of 1000 N/m³ on the cells whose centres lie in x0..x0+width,
    z0+1..z0+9 mm, all across the gap; the fluid stepped to steady state (dt 1e-4 s, 0.2 s)."""
    f = sim.fluid
    centre = f.flow.mesh.centre if hasattr(f, "flow") else f.solver.mesh.cell_centre
    x0, z0 = args.x0 * 1e-3, args.z0 * 1e-3
    sel = ((centre[:, 0] > x0) & (centre[:, 0] < x0 + args.force_width * 1e-3) & (centre[:, 2] > z0 + 1e-3)
           & (centre[:, 2] < z0 + 9e-3))
    force = np.zeros((len(centre), 3))
    force[sel, 2] = -1000.0 * f.cell_volume[sel]
    alpha = np.ones(len(centre))
    alpha[sel] = args.patch_alpha
    f.set_void_fraction(alpha)
    if hasattr(f, "flow"):
        f.flow._alpha_prev = f.flow.alpha.copy()
    else:
        f.solver.alpha_old = f.solver.alpha.copy()
    for _ in range(2000):
        f.set_particle_force(force)
        f.step(1e-4)
    U = f.flow.velocity if hasattr(f, "flow") else f.solver.U
    w = float((U[sel, 2] * f.cell_volume[sel]).sum() / f.cell_volume[sel].sum())
    print(f"{label}: {int(sel.sum())} cells forced; their volume-mean w = {w * 1e3:.3f} mm/s "
          f"(f b²/12μ, an unbounded Hele-Shaw patch's scale: {1000 * 4e-6 / 0.06 * 1e3:.1f} mm/s)")
    if not hasattr(f, "flow"):
        print("    across the gap: " + profile_ratio(f, U, centre, sel))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("probe", choices=("single", "cloud", "dense", "frozen", "force", "duct", "bedtop"))
    ap.add_argument("model", choices=("gap", "volume"))
    ap.add_argument("--spread", choices=("cell", "gaussian"), default="gaussian")
    ap.add_argument("--inflow", default="1e-4 m/s")
    ap.add_argument("--spin-up", type=float, default=0.0)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--cell-size", type=float, default=1.0)
    ap.add_argument("--height", type=float, default=10.0)
    ap.add_argument("--x0", type=float, default=None)
    ap.add_argument("--z0", type=float, default=0.0)
    ap.add_argument("--width-columns", type=int, default=9)
    ap.add_argument("--force-width", type=float, default=7.0)
    ap.add_argument("--bed-height", type=float, default=5.0, help="bedtop: the frozen bed's top [mm]")
    ap.add_argument("--bed-length", type=float, default=30.0, help="bedtop: its length from --x0 [mm]")
    ap.add_argument("--viscosity", type=float, default=5.0, help="[cP]")
    ap.add_argument("--patch-alpha", type=float, default=1.0, help="void fraction on the force patch")
    ap.add_argument("--gap-ubar", action="store_true")
    ap.add_argument("--gap-closure", choices=("parabolic", "brinkman"), default="parabolic")
    ap.add_argument("--gap-edges", choices=("free_slip", "no_slip"), default="free_slip")
    ap.add_argument("--gap-drag", choices=("explicit", "implicit"), default="explicit")
    ap.add_argument("--volume-spread", choices=("gaussian", "diffusion"), default="gaussian")
    ap.add_argument("--volume-width-across", type=float, default=None, metavar="MM")
    args = ap.parse_args(argv)
    label = (f"{args.probe} {args.model}" + (f"/{args.spread}" if args.model == "gap" else f" {args.layers} layers")
             + (" (ū)" if args.gap_ubar else "") + (" brinkman" if args.gap_closure == "brinkman" else "")
             + (" no-slip edges" if args.gap_edges == "no_slip" else "")
             + (" implicit drag" if args.gap_drag == "implicit" else "")
             + (f" {args.volume_spread}" if args.model == "volume" else "")
             + (f" across {args.volume_width_across:g} mm" if args.volume_width_across is not None else "")
             + f", inflow {args.inflow}")
    if args.probe == "single":
        for y in (0.0, 0.5e-3):
            sim = make(args, args.model)
            settle(sim, [[0.020, y, 0.006]], args.duration or 0.04, 0.005, f"{label}, y = {y * 1e3:g} mm")
        return
    sim = make(args, args.model)
    if args.probe == "duct":
        for i in range(3000):
            sim.fluid.step(1e-4)
        print(f"{label}: pressure drop {sim.fluid.pressure_drop():.3f} Pa after 0.3 s (cubic law between plates "
              "60 Pa; with the floor and ceiling of a 10 mm duct about 68.6 Pa)")
        return
    if args.probe == "force":
        if args.x0 is None:
            args.x0 = 15.0
        force_patch(sim, args, label)
        return
    spin_up(sim, args.spin_up)
    if args.probe == "bedtop":
        bed_top(sim, args, label)
        return
    if args.probe == "cloud":
        pos = lattice(10.5 if args.x0 is None else args.x0, 1.0, 20, 2.5, 8.0, 120, jitter=0.15)
        settle(sim, pos, args.duration or 0.2, 0.01, label)
    elif args.probe == "dense":
        settle(sim, lattice(1.0 if args.x0 is None else args.x0, 0.73, 9, 0.6 + args.z0, 9.5 + args.z0, 239), args.duration or 0.24, 0.02,
               label)
    else:
        pos = lattice(15.0 if args.x0 is None else args.x0, 0.73, args.width_columns, 0.6, 9.5,
                      int(239 * args.width_columns / 9))
        frozen(sim, pos, [0.0, 0.0, -0.03], 1e-4, args.duration or 0.3, label)


if __name__ == "__main__":
    main()
