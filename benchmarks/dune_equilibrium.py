"""Dune equilibrium in a smooth slot against the laminar critical Shields number (issue 6 validation).

    python benchmarks/dune_equilibrium.py [OUT]          # runs examples/dune_slot.toml into OUT (~15 min)
    python benchmarks/dune_equilibrium.py OUT --analyse  # only reads OUT's deposition.csv again
    python benchmarks/dune_equilibrium.py OUT --inlet-velocity 0.08   # the same slot at another rate
    python benchmarks/dune_equilibrium.py OUT3D --model volume --compare OUT   # the 3-D model, beside the gap's

``--gap-closure brinkman`` runs the gap model with the Brinkman closure (``fluid.gap_closure``), ``--gap-edges
no_slip`` with the in-plane viscous stress and no-slip floor and ceiling (``fluid.gap_edges``), ``--duration S``
shortens (or lengthens) the run, ``--volume-spread diffusion`` gives the 3-D run the diffusion kernel
(``--volume-width-across MM`` its width across the gap), ``--volume-cell-size MM`` its in-plane cells, ``--gap-drag implicit`` the gap model's drag on each cell's own velocity (``fluid.gap_drag``), ``--pressure-force``
model A's ``-V_p grad p`` on the grains
(``fluid.pressure_force``), ``--sub-steps auto`` (or N) the run's ``dem_steps_per_fluid_step``. ``--model volume`` runs the same case with the 3-D volume-averaged model on the layered mesh (4 prisms
across the gap, 1 mm in-plane cells) and 25 DEM steps per fluid step (fluid dt 1.25e-4 s, a hundredth
of the grains' Stokes response time 0.011 s); ``--compare OUT`` prints the two bed-height series side
by side, their differences and their means over ``--mean-window`` (default 0.9–1.5 s).

The bed grows near the inlet until the clear fluid over it is fast enough to move the grains on its
top. In laminar flow the grains of a bed start to move at a critical Shields number
``theta_c = tau_b / ((rho_p - rho_f) g d) = 0.12 +- 0.03`` (Ouriemi, Aussillous, Medale, Peysson &
Guazzelli 2007, Phys. Fluids 19, 061706: laminar pipe and channel flows, Re_p << 1 to ~1; the same
value as Charru, Mouilleron & Eiff 2004, J. Fluid Mech. 519, 55, in a laminar Couette cell).

Bed shear in the slot (derived here): above the bed the clean fluid flows in a gap of width ``w``
with mean speed ``U = Q / (w (H - h))`` (the bed itself passes ~0.3 % of the flow: its
permeability, ~1e-9 m², against ``w² / 12`` = 3.3e-7 m² of the open gap). Far above the bed the
profile across the gap is parabolic, ``u = 1.5 U (1 - (2y/w)²)``; it meets a no-slip bed at
``z = 0`` through the modes ``cos(k_n y) exp(-k_n z)``, ``k_n = (2n+1) pi / w``, whose coefficients
are those of the parabola's cosine series, ``1.5 U 32 (-1)^n / ((2n+1)³ pi³)``. The bed shear rate
averaged over the gap is then ``(3 U / w) (32 / pi³) sum 1 / (2n+1)³ = (3 U / w) (32 / pi³) (7/8)
zeta(3) = 3.2565 U / w`` (checked against a finite-difference duct solution: 3.25655 at 160 cells
across). So ``tau_b = 3.2565 mu U / w`` and the bed stops growing at

    U_eq = theta_c (rho_p - rho_f) g d w / (3.2565 mu),   h_eq = H (1 - Q / (w H U_eq)).

Measured: the maximum bed height of the main segment at every snapshot (``deposition.csv``), its
equilibrium by :func:`transport.metrics.equilibrium_height` over the last ``--window`` seconds
(default 1 s) with a band of one grain diameter (the resolution of a bin's top: the maximum moves
by about a grain as single grains land on or roll off the crest; ``--tolerance`` sets a relative
band instead), the growth rate over that window against the rate while the bed fills, and the Shields number
``theta_eq = 3.2565 mu Q / (w (H - h_eq)) / ((rho_p - rho_f) g d w)`` that height implies. Prints
a table, writes ``dune_equilibrium.png`` and ``dune_equilibrium.json`` into OUT.
"""

from __future__ import annotations

import argparse
import dataclasses
import csv
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "examples" / "dune_slot.toml"
THETA_C = (0.09, 0.12, 0.15)  # Ouriemi et al. 2007: 0.12 +- 0.03
G = 9.81
# mean shear rate at a no-slip bed under a parabolic gap flow, in units of U / w (module docstring)
BED_SHEAR = 3.0 * 32.0 / math.pi**3 * sum(1.0 / (2 * n + 1) ** 3 for n in range(200000))


def prediction(cfg, theta: float) -> dict:
    """Equilibrium speed and height of the laminar Shields criterion at ``theta``."""
    w, h = cfg.geometry.main_aperture, cfg.geometry.height
    d, drho = cfg.particles.diameter, cfg.particles.material.density - cfg.fluid.density
    u_eq = theta * drho * G * d * w / (BED_SHEAR * cfg.fluid.viscosity)
    return {"theta_c": theta, "u_eq_m_s": u_eq, "h_eq_m": h * (1.0 - cfg.clean_rate / (w * h * u_eq))}


def shields_of_height(cfg, h_eq: float) -> float:
    """The Shields number of the clean fluid over a bed of height ``h_eq``."""
    w, h = cfg.geometry.main_aperture, cfg.geometry.height
    d, drho = cfg.particles.diameter, cfg.particles.material.density - cfg.fluid.density
    u = cfg.clean_rate / (w * (h - h_eq))
    return BED_SHEAR * cfg.fluid.viscosity * u / w / (drho * G * d)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", nargs="?", default="dune_equilibrium")
    p.add_argument("--config", default=str(CONFIG))
    p.add_argument("--analyse", action="store_true", help="do not run: read OUT/deposition.csv")
    p.add_argument("--inlet-velocity", type=float, default=None,
                   help="clean-fluid inlet velocity [m/s] instead of the config's (written to OUT.toml)")
    p.add_argument("--model", choices=("gap", "volume"), default="gap",
                   help="fluid model (default gap, the config's; volume: written to OUT.toml)")
    p.add_argument("--gap-closure", choices=("parabolic", "brinkman"), default="parabolic",
                   help="the gap model's fluid.gap_closure (brinkman: written to OUT.toml)")
    p.add_argument("--gap-edges", choices=("free_slip", "no_slip"), default="free_slip",
                   help="the gap model's fluid.gap_edges (no_slip: written to OUT.toml)")
    p.add_argument("--duration", type=float, default=None, help="run duration [s] instead of the config's")
    p.add_argument("--volume-spread", choices=("gaussian", "diffusion"), default="gaussian",
                   help="the 3-D model's coupling kernel (fluid.spread; default gaussian)")
    p.add_argument("--volume-width-across", type=float, default=None, metavar="MM",
                   help="the 3-D diffusion kernel's width across the gap [mm] (fluid.kernel_width_across)")
    p.add_argument("--volume-cell-size", type=float, default=None, metavar="MM",
                   help="the 3-D run's in-plane cell size [mm] (default the config's 1 mm; the planar walls' "
                        "spacing no coarser)")
    p.add_argument("--gap-drag", choices=("explicit", "implicit"), default="explicit",
                   help="the gap model's drag on the fluid (fluid.gap_drag)")
    p.add_argument("--pressure-force", action="store_true",
                   help="model A's -V_p grad p on the grains (fluid.pressure_force)")
    p.add_argument("--sub-steps", default=None, metavar="N|auto",
                   help="run.dem_steps_per_fluid_step (default: the config's 10, the 3-D run's 25; auto: chosen as "
                        "the run goes)")
    p.add_argument("--compare", default=None, help="another run folder of this benchmark to set beside this one")
    p.add_argument("--mean-window", type=float, nargs=2, default=(0.9, 1.5), metavar=("T0", "T1"),
                   help="with --compare: the window [s] of the two mean heights printed (default 0.9 1.5)")
    p.add_argument("--threads", type=int, default=1, help="numba threads of the run (default 1)")
    p.add_argument("--window", type=float, default=1.0, help="equilibrium window [s] (default 1)")
    p.add_argument("--tolerance", type=float, default=None,
                   help="equilibrium spread / mean (default: one grain diameter over the window's mean height)")
    args = p.parse_args(argv)
    from transport.metrics import equilibrium_height
    from transport.runconfig import load_config

    out = Path(args.out)
    edits = []
    if args.inlet_velocity is not None:
        edits.append((r"^inlet_velocity = .*$", f'inlet_velocity = "{args.inlet_velocity!r} m/s"'))
    if args.model == "volume":
        spread = f'spread = "{args.volume_spread}"\n' if args.volume_spread != "gaussian" else ""
        if args.volume_width_across is not None:
            spread += f'kernel_width_across = "{args.volume_width_across:g} mm"\n'
        if args.volume_cell_size is not None:
            cell = args.volume_cell_size  # cells may not be finer than the wall spacing (planar: it only samples them)
            edits += [(r'^cell_size = .*$', f'cell_size = "{cell:g} mm"'),
                      (r'^spacing = "(.*) mm"$', lambda m: f'spacing = "{min(float(m[1]), cell):g} mm"')]
        edits += [(r'^model = "gap"$', 'model = "volume"'), (r'^spread = .*\n', spread),
                  (r'^mesh = "tet"$', 'mesh = "layered"\nlayers = 4'),
                  (r"^dem_steps_per_fluid_step = .*$", "dem_steps_per_fluid_step = 25")]
    if args.pressure_force:
        edits.append((r'^viscosity = (.*)$', lambda m: f"viscosity = {m[1]}\npressure_force = true"))
    extra = ([f'gap_closure = "{args.gap_closure}"'] if args.gap_closure != "parabolic" else []) + (
        [f'gap_drag = "{args.gap_drag}"'] if args.gap_drag != "explicit" else []) + (
        [f'gap_edges = "{args.gap_edges}"'] if args.gap_edges != "free_slip" else [])
    if args.model != "volume" and (args.volume_spread != "gaussian" or args.volume_width_across is not None
                                   or args.volume_cell_size is not None):
        raise SystemExit("--volume-spread, --volume-width-across and --volume-cell-size are for --model volume")
    if extra:
        if args.model != "gap":
            raise SystemExit("--gap-closure, --gap-edges and --gap-drag are for the gap model")
        edits.append((r'^model = "gap"$', "\n".join(['model = "gap"'] + extra)))
    if args.duration is not None:
        edits.append((r'^duration = .*$', f'duration = "{args.duration!r} s"'))
    if args.sub_steps is not None:
        value = '"auto"' if args.sub_steps == "auto" else str(int(args.sub_steps))
        edits.append((r"^dem_steps_per_fluid_step = .*$", f"dem_steps_per_fluid_step = {value}"))
    if edits:
        text = Path(args.config).read_text()
        for pattern, new in edits:
            text, n = re.subn(pattern, new, text, flags=re.M)
            if n != 1:
                raise SystemExit(f"{args.config}: expected one line matching {pattern!r}, found {n}")
        args.config = str(out.with_suffix(".toml"))
        out.parent.mkdir(parents=True, exist_ok=True)
        Path(args.config).write_text(text)
    cfg = load_config(args.config)
    if not args.analyse:
        from transport.cli import main as transport

        rc = transport(["run", args.config, "-o", str(out), "--force", "--threads", str(args.threads)])
        if rc:
            return rc
    with open(out / "deposition.csv") as f:
        rows = [r for r in csv.DictReader(f)]
    t = [float(r["time_s"]) for r in rows]
    h = [float(r["main_max_height_m"]) for r in rows]
    tol = args.tolerance
    if tol is None:
        in_window = [x for ti, x in zip(t, h) if ti >= t[-1] - args.window]
        tol = cfg.particles.diameter / (sum(in_window) / len(in_window))
    eq = equilibrium_height(t, h, window=args.window, rel_tolerance=tol)
    half = len(t) // 2 + 1
    first_slope = float(np.polyfit(t[1:half], h[1:half], 1)[0])  # growth while the bed fills (t = 0 left out)
    preds = [prediction(cfg, th) for th in THETA_C]
    theta_eq = shields_of_height(cfg, eq.height)
    print(f"bed shear coefficient {BED_SHEAR:.5f} mu U / w; clean-fluid rate {cfg.clean_rate:.4g} m3/s")
    print("time_s  max_bed_height_mm")
    for ti, hi in zip(t, h):
        print(f"{ti:6.3f}  {1e3 * hi:6.3f}")
    print(f"equilibrium: {'reached' if eq.reached else 'NOT reached'} (window {args.window} s, spread "
          f"{1e3 * eq.spread:.3f} mm, band {tol:.1%}); h_eq = {1e3 * eq.height:.3f} mm "
          f"= {eq.height / cfg.geometry.height:.3f} H, from t = {eq.time_reached:.3g} s; growth over the window "
          f"{1e3 * eq.slope:+.3f} mm/s, over the first half of the run {1e3 * first_slope:+.3f} mm/s")
    print("theta_c  U_eq [m/s]  predicted h_eq [mm]")
    for pr in preds:
        print(f"{pr['theta_c']:7.2f}  {pr['u_eq_m_s']:10.4f}  {1e3 * pr['h_eq_m']:10.3f}")
    mid = preds[1]["h_eq_m"]
    print(f"measured h_eq {1e3 * eq.height:.3f} mm against {1e3 * mid:.3f} mm at theta_c = 0.12: "
          f"{100 * (eq.height / mid - 1):+.1f} %; Shields number of the measured height {theta_eq:.3f} "
          f"(Ouriemi et al. 2007: 0.12 +- 0.03)")
    if args.compare:
        with open(Path(args.compare) / "deposition.csv") as f:
            other = {round(float(r["time_s"]), 6): float(r["main_max_height_m"]) for r in csv.DictReader(f)}
        print(f"time_s  this [mm]  {args.compare} [mm]  difference")
        both = []
        for ti, hi in zip(t, h):
            o = other.get(round(ti, 6))
            if o is not None and o > 0:
                print(f"{ti:6.3f}  {1e3 * hi:9.3f}  {1e3 * o:9.3f}  {100 * (hi / o - 1):+6.1f} %")
                if args.mean_window[0] - 1e-9 <= ti <= args.mean_window[1] + 1e-9:
                    both.append((hi, o))
        if both:
            mine, theirs = (float(np.mean(x)) for x in zip(*both))
            print(f"mean over the {len(both)} common samples in [{args.mean_window[0]:g}, {args.mean_window[1]:g}] s: "
                  f"{1e3 * mine:.3f} against {1e3 * theirs:.3f} mm, {100 * (mine / theirs - 1):+.1f} %")
    result = {"time_s": t, "max_height_m": h, "equilibrium": dataclasses.asdict(eq),
              "predictions": preds, "theta_of_measured_height": theta_eq, "bed_shear_coefficient": BED_SHEAR}
    (out / "dune_equilibrium.json").write_text(json.dumps(result, indent=1, default=float))
    _plot(out / "dune_equilibrium.png", t, h, eq, preds, cfg)
    return 0


def _plot(path: Path, t, h, eq, preds, cfg) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ax.plot(t, [1e3 * x for x in h], "o-", ms=3, label="simulated: max bed height (main)")
    lo, mid, hi = (1e3 * p["h_eq_m"] for p in preds)
    ax.axhspan(lo, hi, color="tab:orange", alpha=0.2, label=r"laminar Shields, $\theta_c$ = 0.09–0.15")
    ax.axhline(mid, color="tab:orange", lw=1.5, label=r"$\theta_c$ = 0.12 (Ouriemi et al. 2007)")
    if eq.reached:
        ax.axhline(1e3 * eq.height, color="tab:blue", ls="--", lw=1, label=f"equilibrium {1e3 * eq.height:.2f} mm")
    ax.axhline(1e3 * cfg.geometry.height, color="k", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("bed height [mm]")
    ax.set_ylim(0, 1e3 * cfg.geometry.height * 1.05)
    ax.set_title("Dune in a smooth 2 mm slot: height against the laminar Shields criterion", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
