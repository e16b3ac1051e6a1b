"""Coupling overhead at 20k grains: the coupling and the fluid against the DEM sub-steps they serve.

    python benchmarks/coupling_overhead.py [--n 20000] [--steps 20] [--model gap|volume]
                                           [--spread cell|gaussian|diffusion] [--sub-steps 10|auto]
                                           [--state suspension|bed [--bed-file BED.npz]] [--width-across MM]

``--spread``: the gap model's ``cell`` (default) or ``gaussian``; the volume model's ``gaussian`` (default)
or ``diffusion`` (``[fluid] spread``).

The quick example's fracture (``examples/quick_90deg_jrc31.toml``, main 100 x 20 x 2 mm) with planar
walls, so that ``n`` grains of 0.4 mm fit at random in the main fracture (random sequential addition,
solid fraction about 0.28 of the box they are placed in: a suspension, few contacts; ``--state bed`` lets
them settle first under gravity, DEM alone, until 99 % of them are slower than 1 cm/s, those that leave
through the open ends removed: a packed bed, the state most of a run's grains end in, where each DEM step
costs more; ``--bed-file`` keeps the settled positions and velocities there and starts from them when the
file exists, so that runs of two codes time the same bed: the contacts' tangential history starts from zero); the volume model runs on the layered mesh
(4 layers, 2 mm in-plane). After 5 warm-up fluid steps, times each part of ``Simulation.step`` over
``--steps`` fluid steps (``--sub-steps`` DEM steps each, default 10 as in the quick example; the 3-D runs
of docs/gap_model.md take 25; ``auto``: chosen before each fluid step, ``transport.substeps``, as the run
does with ``dem_steps_per_fluid_step = "auto"``), median per fluid step: ``couple()`` (grains located,
void fraction and momentum source to the fluid), the fluid step, ``apply_fluid_forces()`` (fluid forces
to the grains) and ``dem.run`` (the sub-steps). Injection and outlet removal are left out (no inlet
stream). Prints the coupling overhead = (couple + apply) / DEM and the fluid / DEM ratio. Measures,
does not assert.
"""

from __future__ import annotations

import argparse
import re
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from transport.cli import _geometry
from transport.dem.insertion import random_fill
from transport.runconfig import load_config
from transport.runner import build_simulation

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "quick_90deg_jrc31.toml"


def config(model: str, spread: str, sub_steps: int | str = 10, width_across: float | None = None):
    text = EXAMPLE.read_text()
    value = '"auto"' if sub_steps == "auto" else str(int(sub_steps))
    text, n = re.subn(r"^dem_steps_per_fluid_step = \d+", f"dem_steps_per_fluid_step = {value}", text, flags=re.M)
    assert n == 1, "the example's dem_steps_per_fluid_step line has moved"
    text = re.sub(r'^walls = "gaussian"\n', 'walls = "planar"\n', text, flags=re.M)
    text = re.sub(r"^jrc = .*\n", "", text, flags=re.M)
    text = re.sub(r'^diameter = "0.6 mm"\n', 'diameter = "0.4 mm"\n', text, flags=re.M)
    extra = f'model = "{model}"\nspread = "{spread}"\n'
    if width_across is not None:
        extra += f'kernel_width_across = "{width_across:g} mm"\n'
    text = text.replace('inlet_velocity = "0.3 m/s"', 'inlet_velocity = "0.3 m/s"\n' + extra.rstrip("\n"))
    if model == "volume":
        text = re.sub(r'^mesh = "tet"\n', 'mesh = "layered"\nlayers = 4\n', text, flags=re.M)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "overhead.toml"
        path.write_text(text)
        return load_config(path)


def settle(sim, *, chunk: int = 2000, limit: int = 200_000, speed: float = 0.01):
    """Run the DEM alone (no fluid forces) until 99 % of the grains are slower than ``speed`` [m/s] (a few
    roll on along the planar floor), in chunks of ``chunk`` steps, at most ``limit``, removing the grains that
    left through the open ends (as the run does); prints the steps, the time, the grains left, the 99th
    percentile of the speeds and the bed's top (of the heights)."""
    dem, t0, steps = sim.dem, time.perf_counter(), 0
    while steps < limit:
        dem.run(chunk)
        sim._remove_exited()
        steps += chunk
        fast = np.percentile(np.sqrt((dem.vel ** 2).sum(axis=1)), 99)
        if fast < speed:
            break
    top = np.percentile(dem.pos[:, 2], 99)
    print(f"settled: {steps} DEM steps in {time.perf_counter() - t0:.0f} s, {dem.n} grains left, 99th "
          f"percentile speed {fast:.2g} m/s, bed top {top * 1e3:.2f} mm")


RADIUS = 0.2e-3
"""The grains' radius [m] (0.4 mm grains)."""


def place_grains(sim, n: int, state: str, bed_file: Path | None = None) -> None:
    """Insert the benchmark's grains into ``sim``: ``n`` at random in the main fracture (``state =
    "suspension"``), or settled into a bed (``"bed"``): read from ``bed_file`` when it exists, else settled here
    (:func:`settle`) and written there (a temporary file, then renamed)."""
    lo, hi = np.array([5e-3, -0.75e-3, 1e-3]), np.array([95e-3, 0.75e-3, 19e-3])
    saved = state == "bed" and bed_file is not None and bed_file.exists()
    if saved:
        data = np.load(bed_file)
        pos, vel = data["pos"], data["vel"]
        print(f"bed from {bed_file}: {len(pos)} grains")
    else:
        pos = random_fill(lo, hi, np.full(n, RADIUS), rng=np.random.default_rng(0))
        vel = np.zeros((n, 3))
    sim.dem.insert_spheres(pos, vel, np.zeros_like(pos), np.full(len(pos), RADIUS))
    if state == "bed" and not saved:
        settle(sim)
        if bed_file is not None:
            tmp = bed_file.with_suffix(".tmp.npz")
            np.savez(tmp, pos=sim.dem.pos, vel=sim.dem.vel)
            tmp.replace(bed_file)


def time_steps(sim, steps: int, *, warmup: int = 5, on_warm=None) -> dict:
    """Run ``warmup + steps`` fluid steps as ``Simulation.step`` does them (no injection): the wall time of
    ``couple()``, the fluid step, ``apply_fluid_forces()`` and the DEM's sub-steps of each of the last ``steps``
    (``{"couple": [...], "fluid": ..., "apply": ..., "dem": ...}`` [s]); ``on_warm()`` is called once the warm-up
    steps are done."""
    parts = {"couple": [], "fluid": [], "apply": [], "dem": [], "n_sub": [], "limit": []}
    for k in range(warmup + steps):
        if k == warmup and on_warm is not None:
            on_warm()
        t0 = time.perf_counter()
        sim.couple()
        if sim.auto:  # as Simulation.step chooses them (its cost counted with couple())
            sim.last_choice = sim.sub_steps()
            sim.n_sub = sim.last_choice.n
        t1 = time.perf_counter()
        sim.fluid.step(sim.dt)
        t2 = time.perf_counter()
        sim.apply_fluid_forces()
        t3 = time.perf_counter()
        sim.dem.run(sim.n_sub)
        t4 = time.perf_counter()
        sim.time += sim.dt
        if k >= warmup:
            for name, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                parts[name].append(dt)
            parts["n_sub"].append(sim.n_sub)
            parts["limit"].append(sim.last_choice.limit if sim.auto else "fixed")
    return parts


def _sweeps(sim) -> str:
    """", m sweeps a smoothing" for the volume model's diffusion kernel, else ""."""
    kernel = getattr(sim.fluid, "diffusion", None)
    return "" if kernel is None else f", {kernel.n_sweeps} sweeps a smoothing"


def _sub_steps(text: str):
    if text == "auto":
        return text
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"--sub-steps {text} must be an integer >= 1 or auto")
    return value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--model", choices=("gap", "volume"), default="gap")
    ap.add_argument("--spread", choices=("cell", "gaussian", "diffusion"), default=None,
                    help="gap: cell (default) or gaussian; volume: gaussian (default) or diffusion")
    ap.add_argument("--sub-steps", type=_sub_steps, default=10,
                    help="DEM steps per fluid step (default 10), or auto (chosen before each fluid step)")
    ap.add_argument("--state", choices=("suspension", "bed"), default="suspension",
                    help="grains at random (default) or settled into a bed first")
    ap.add_argument("--bed-file", type=Path, default=None,
                    help="with --state bed: the settled grains, read if the file exists, else written")
    ap.add_argument("--width-across", type=float, default=None, metavar="MM",
                    help="volume model, diffusion spread: the kernel's width across the gap [mm] (default: "
                         "isotropic)")
    args = ap.parse_args(argv)
    if args.spread is None:
        args.spread = "cell" if args.model == "gap" else "gaussian"
    cfg = config(args.model, args.spread, args.sub_steps, args.width_across)
    sim = build_simulation(cfg, _geometry(cfg))
    place_grains(sim, args.n, args.state, args.bed_file)
    # the grains appear at once: start the fluid from the steady flow through them (a step from the clean
    # fluid would carry the whole change of void fraction as a displacement flux)
    sim.couple()
    (sim.fluid.flow if args.model == "gap" else sim.fluid.solver).solve_steady()
    parts = time_steps(sim, args.steps)
    n_sub, limits = parts.pop("n_sub"), parts.pop("limit")
    med = {k: statistics.median(v) for k, v in parts.items()}
    chosen = (f"auto: {min(n_sub)}-{max(n_sub)} DEM steps per fluid step (median {statistics.median(n_sub):g}; "
              f"bound by {', '.join(sorted(set(limits)))})" if sim.auto else f"{sim.n_sub} DEM steps per fluid step")
    print(f"{sim.dem.n_grains} grains of {2 * RADIUS * 1e3:g} mm ({args.state}), {sim.fluid.n_cells} fluid cells ({args.model}"
          f", {args.spread}), {chosen}; median of {args.steps} fluid steps{_sweeps(sim)}:\n")
    print("| part | time per fluid step [ms] |")
    print("|---|---|")
    for name, label in (("couple", "couple() (grains -> fluid)"), ("fluid", "fluid step"),
                        ("apply", "apply_fluid_forces() (fluid -> grains)"), ("dem", "DEM, the sub-steps" if sim.auto else f"DEM, {sim.n_sub} sub-steps")):
        print(f"| {label} | {med[name] * 1e3:.2f} |")
    print(f"\ncoupling overhead (couple + apply) / DEM = {(med['couple'] + med['apply']) / med['dem']:.1%}; "
          f"fluid / DEM = {med['fluid'] / med['dem']:.1%}")
    tot = {k: sum(v) for k, v in parts.items()}
    print(f"over the {args.steps} steps: (couple + apply) / DEM = {(tot['couple'] + tot['apply']) / tot['dem']:.1%}; "
          f"fluid / DEM = {tot['fluid'] / tot['dem']:.1%}; wall time per DEM step, all four parts = "
          f"{sum(tot.values()) / sum(n_sub) * 1e6:.0f} us")


if __name__ == "__main__":
    main()
