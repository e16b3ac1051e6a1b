"""A settling suspension in a smooth slot, run with the gap model and with the 3-D model: the same metrics.

    python benchmarks/gap_vs_volume_settling.py OUT [--duration 0.4]

Runs ``examples/settling_slot.toml`` twice with planar walls (a smooth 40 x 10 mm slot, 2 mm
aperture, 0.6 mm grains at 6 lb/gal for 0.05 s, 0.1 m/s), once with ``fluid.model = "gap"`` and
once with ``"volume"`` on the layered mesh (4 prisms across the gap, 1 mm in-plane; the gap
model's mid-surface at 1 mm too), then reads both run folders' grain snapshots and prints, per
snapshot: grains present, their mean height, the fraction within 1.5 d of the floor, their mean
speed, and the grains that left. Writes ``OUT/settling_compare.png`` and ``OUT/settling_compare.csv``.
``--skip-runs`` analyses existing folders; ``--gap-spread gaussian``, ``--gap-cell-size 2`` [mm] and
``--gap-closure brinkman``, ``--gap-edges no_slip`` change the gap run (``fluid.spread``, the mid-surface cell
size, ``fluid.gap_closure``, ``fluid.gap_edges``),
``--volume-layers 8`` the 3-D run's cells across the gap, ``--volume-cell-size 0.5`` [mm] its in-plane cells, ``--volume-spread diffusion`` its kernel,
``--volume-width-across 0.3`` [mm] that diffusion kernel's width across the gap (``fluid.kernel_width_across``),
``--pressure-force`` gives both runs model A's ``-V_p grad p`` (``fluid.pressure_force``), ``--gap-drag implicit``
the gap run the drag on each cell's own velocity (``fluid.gap_drag``), ``--sub-steps auto`` (or N) both
runs' ``run.dem_steps_per_fluid_step``. ``--only gap`` (or ``volume``) runs that model alone;
the comparison then needs the other folder from an earlier run, else only that model's metrics are printed.
Also prints, per model, the range of the vertical fluid velocity in the snapshot nearest 0.1 s. Measures,
does not assert.
"""

from __future__ import annotations

import argparse
import csv
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "settling_slot.toml"
MODELS = ("gap", "volume")


def config_text(model: str, duration: float, gap_spread: str = "cell", gap_cell_mm: float = 1.0,
                volume_layers: int = 4, gap_closure: str = "parabolic", gap_edges: str = "free_slip",
                volume_spread: str = "gaussian", volume_width_across: float | None = None,
                volume_cell_mm: float = 1.0, pressure_force: bool = False, gap_drag: str = "explicit",
                sub_steps: str = "10") -> str:
    text = EXAMPLE.read_text()
    value = '"auto"' if sub_steps == "auto" else str(int(sub_steps))
    text, n = re.subn(r"^dem_steps_per_fluid_step = .*\n", f"dem_steps_per_fluid_step = {value}\n", text, flags=re.M)
    assert n == 1, "the example's dem_steps_per_fluid_step line has moved"
    text = re.sub(r'^walls = "gaussian"\n', 'walls = "planar"\n', text, flags=re.M)
    text = re.sub(r'^corr_length = .*\n', "", text, flags=re.M)
    text = re.sub(r'^mesh = "tet"\n', f'mesh = "layered"\nlayers = {volume_layers}\n', text, flags=re.M)
    text = re.sub(r'^cell_size = "2 mm"\n', 'cell_size = "1 mm"\n', text, flags=re.M)
    fluid = f'model = "{model}"\n' + (f'spread = "{gap_spread}"\n' if model == "gap" else "")
    if model == "volume" and volume_spread != "gaussian":
        fluid += f'spread = "{volume_spread}"\n'
    if model == "volume" and volume_width_across is not None:
        fluid += f'kernel_width_across = "{volume_width_across:g} mm"\n'
    if model == "gap" and gap_closure != "parabolic":
        fluid += f'gap_closure = "{gap_closure}"\n'
    if model == "gap" and gap_edges != "free_slip":
        fluid += f'gap_edges = "{gap_edges}"\n'
    if pressure_force:
        fluid += "pressure_force = true\n"
    if model == "gap" and gap_drag != "explicit":
        fluid += f'gap_drag = "{gap_drag}"\n'
    text = re.sub(r'^model = "volume"\n', fluid, text, flags=re.M)
    cell_mm = gap_cell_mm if model == "gap" else volume_cell_mm
    text = re.sub(r'^cell_size = "1 mm"\n', f'cell_size = "{cell_mm:g} mm"\n', text, flags=re.M)
    # cells may not be finer than the wall spacing (planar walls: it only samples them)
    text = re.sub(r'^spacing = "(.*) mm"\n', lambda m: f'spacing = "{min(float(m[1]), cell_mm):g} mm"\n', text,
                  flags=re.M)
    text = re.sub(r'^duration = "0.4 s"\n', f'duration = "{duration:g} s"\n', text, flags=re.M)
    return text


def snapshot_metrics(folder: Path, diameter: float) -> list[dict]:
    import meshio

    rows = []
    times = _snapshot_times(folder)
    for k, path in enumerate(sorted((folder / "snapshots").glob("grains_*.vtu"))):
        try:
            m = meshio.read(path)
            z = m.points[:, 2]
            v = np.linalg.norm(m.point_data["velocity"], axis=1)
        except ValueError:  # meshio cannot read a snapshot without grains (the first one)
            z = v = np.zeros(0)
        rows.append({
            "time_s": times[k] if k < len(times) else float("nan"),
            "present": len(z),
            "mean_height_mm": float(z.mean() * 1e3) if len(z) else float("nan"),
            "near_floor": float(np.mean(z < 1.5 * diameter)) if len(z) else float("nan"),
            "mean_speed_mm_s": float(v.mean() * 1e3) if len(z) else float("nan"),
        })
    return rows


def vertical_velocity_range(folder: Path, at: float = 0.1) -> tuple[float, float]:
    """Min and max of the fluid's vertical velocity [m/s] in the snapshot nearest ``at`` [s]."""
    import meshio

    files = sorted((folder / "snapshots").glob("fluid_*.vtu"))
    times = _snapshot_times(folder)
    k = int(np.argmin(np.abs(np.array(times[:len(files)]) - at)))
    data = meshio.read(files[k]).cell_data
    u = np.concatenate(data["velocity" if "velocity" in data else "U"])
    return float(u[:, 2].min()), float(u[:, 2].max())


def _snapshot_times(folder: Path) -> list[float]:
    """Snapshot times: ``deposition.csv``'s (one row a snapshot, at the step that wrote it), else every
    ``outputs.snapshots`` interval from 0 (the run's trigger)."""
    import tomllib

    dep = folder / "deposition.csv"
    if dep.exists():
        with open(dep) as f:
            return [float(r["time_s"]) for r in csv.DictReader(f)]

    cfg = tomllib.loads((folder / "config.toml").read_text())
    every = float(str(cfg["outputs"]["snapshots"]).split()[0])
    n = len(list((folder / "snapshots").glob("grains_*.vtu")))
    return [k * every for k in range(n)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--duration", type=float, default=0.4)
    ap.add_argument("--skip-runs", action="store_true")
    ap.add_argument("--gap-spread", choices=("cell", "gaussian"), default="cell")
    ap.add_argument("--gap-cell-size", type=float, default=1.0, help="mid-surface cell size of the gap run [mm]")
    ap.add_argument("--volume-layers", type=int, default=4, help="prisms across the gap in the 3-D run")
    ap.add_argument("--volume-cell-size", type=float, default=1.0, help="in-plane cell size of the 3-D run [mm]")
    ap.add_argument("--gap-closure", choices=("parabolic", "brinkman"), default="parabolic")
    ap.add_argument("--gap-edges", choices=("free_slip", "no_slip"), default="free_slip")
    ap.add_argument("--volume-spread", choices=("gaussian", "diffusion"), default="gaussian",
                    help="the 3-D run's coupling kernel (fluid.spread)")
    ap.add_argument("--volume-width-across", type=float, default=None, metavar="MM",
                    help="the 3-D diffusion kernel's width across the gap [mm] (fluid.kernel_width_across)")
    ap.add_argument("--gap-drag", choices=("explicit", "implicit"), default="explicit",
                    help="the gap run's drag on the fluid (fluid.gap_drag)")
    ap.add_argument("--pressure-force", action="store_true",
                    help="both runs with model A's -V_p grad p on the grains (fluid.pressure_force)")
    ap.add_argument("--only", choices=MODELS, default=None, help="run this model alone")
    ap.add_argument("--sub-steps", default="10", metavar="N|auto",
                    help="both runs' dem_steps_per_fluid_step (default 10, the documented runs'; auto: chosen as they go, "
                         "the example's)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for model in MODELS:
        if args.skip_runs or (args.only is not None and model != args.only):
            continue
        path = out / f"{model}.toml"
        path.write_text(config_text(model, args.duration, args.gap_spread, args.gap_cell_size, args.volume_layers,
                                    args.gap_closure, args.gap_edges, args.volume_spread,
                                    args.volume_width_across, args.volume_cell_size, args.pressure_force,
                                    args.gap_drag, args.sub_steps))
        subprocess.run([sys.executable, "-m", "transport.cli", "run", str(path), "-o", str(out / model), "--force",
                        "--quiet"], check=True)
    d = 0.6e-3
    present = [m for m in MODELS if (out / m / "snapshots").is_dir()]
    if len(present) < 2:
        for m in present:
            print(f"{m} alone (no folder of the other model to compare with):")
            print("| t [s] | present | mean_height_mm | near_floor | mean_speed_mm_s |")
            print("|---|---|---|---|---|")
            for r in snapshot_metrics(out / m, d):
                print(f"| {r['time_s']:.2f} | {r['present']} | {r['mean_height_mm']:.4g} | {r['near_floor']:.3g} | "
                      f"{r['mean_speed_mm_s']:.4g} |")
        return
    table = {m: snapshot_metrics(out / m, d) for m in MODELS}
    n = min(len(t) for t in table.values())
    keys = ("present", "mean_height_mm", "near_floor", "mean_speed_mm_s")
    print("| t [s] | " + " | ".join(f"{k} gap | {k} 3-D" for k in keys) + " |")
    print("|---" * (1 + 2 * len(keys)) + "|")
    with open(out / "settling_compare.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time_s"] + [f"{k}_{m}" for k in keys for m in MODELS])
        for i in range(n):
            g, v = table["gap"][i], table["volume"][i]
            w.writerow([g["time_s"]] + [r[k] for k in keys for r in (g, v)])
            print(f"| {g['time_s']:.2f} | " + " | ".join(f"{g[k]:.3g} | {v[k]:.3g}" for k in keys) + " |")
    for m in MODELS:
        lo, hi = vertical_velocity_range(out / m)
        print(f"{m}: vertical fluid velocity at 0.1 s from {lo:.3f} to {hi:.3f} m/s")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, k, label in zip(axes, keys[1:], ("mean grain height [mm]", "fraction within 1.5 d of the floor",
                                              "mean grain speed [mm/s]")):
        for m, style in zip(MODELS, ("-o", "--s")):
            t = [r["time_s"] for r in table[m][:n]]
            ax.plot(t, [r[k] for r in table[m][:n]], style, ms=3, label={"gap": "gap model", "volume": "3-D"}[m])
        ax.set_xlabel("t [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.suptitle("Settling suspension in a smooth 40 x 10 x 2 mm slot: gap model vs 3-D (layered, 4 cells across)")
    fig.tight_layout()
    fig.savefig(out / "settling_compare.png", dpi=110)


if __name__ == "__main__":
    main()
