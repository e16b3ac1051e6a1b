"""Studies: a base config, a grid of swept values (and roughness seeds), one run folder each, one tidy table.

A sweep names a config key by a short name or by its dotted path, with
comma-separated values; the grid is the product of the sweeps times the seeds
(``geometry.fracture.seed`` = 0 .. n-1: a new roughness realisation each, and
``run.seed`` the same). Each point is validated before anything runs. Runs go
to a local process pool (or a Dask cluster when the caller gives a client);
every run writes its own folder, and the study writes ``study.csv`` (inputs and
the scalar metrics, one row per run), ``summary.csv`` (mean and standard
deviation over the seeds of each grid point) and ``study.png``.
"""

from __future__ import annotations

import copy
import itertools
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .io.atomic import write_atomic
from .io.table import write_csv
from .runconfig import RunConfig, parse_config

__all__ = ["ALIASES", "StudyPoint", "parse_sweep", "study_points", "scalar_metrics", "write_tables"]

ALIASES = {
    "angle": "geometry.fracture.angle_deg",
    "jrc": "geometry.fracture.jrc",
    "walls": "geometry.fracture.walls",
    "aperture": "geometry.fracture.main_aperture",
    "rate": "fluid.inlet_velocity",
    "velocity": "fluid.inlet_velocity",
    "loading": "injection.loading",
    "sequence": "injection.sequence",
    "diameter": "particles.diameter",
    "duration": "run.duration",
}
"""Short names of the keys studies sweep (003 Table 3: angle, JRC, sequence, rate)."""


def _value(text: str):
    """A sweep value as TOML would read it: a number if it is one, else the string (``"0.3 m/s"``)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_sweep(text: str) -> tuple[str, list]:
    """``"angle=30,45,60"`` -> ``("geometry.fracture.angle_deg", [30, 45, 60])``."""
    if "=" not in text:
        raise ValueError(f"--sweep {text!r} must read KEY=V1,V2,... (keys: {', '.join(ALIASES)} or a dotted path)")
    key, values = text.split("=", 1)
    key = ALIASES.get(key.strip(), key.strip())
    vals = [_value(v.strip()) for v in values.split(",") if v.strip()]
    if not vals:
        raise ValueError(f"--sweep {text!r} gives no values")
    return key, vals


def _set(data: dict, path: str, value) -> None:
    parts = path.split(".")
    node = data
    for p in parts[:-1]:
        if not isinstance(node.get(p), dict):
            raise ValueError(f"sweep key {path!r}: the config has no table [{'.'.join(parts[:-1])}]")
        node = node[p]
    node[parts[-1]] = value


@dataclass(frozen=True)
class StudyPoint:
    """One run of a study: its index, the swept values (key -> value), the seed, the validated config."""

    index: int
    values: dict
    seed: int
    config: RunConfig

    @property
    def name(self) -> str:
        tags = [f"{k.split('.')[-1]}={v}" for k, v in self.values.items()] + [f"seed={self.seed}"]
        return f"run_{self.index:03d}_" + "_".join(t.replace(" ", "").replace("/", "per") for t in tags)


def study_points(base: dict, sweeps: list, *, seeds: int = 1, base_dir=".", source=None) -> list[StudyPoint]:
    """Every grid point x seed, each validated (an invalid one raises before anything runs)."""
    if int(seeds) != seeds or seeds < 1:
        raise ValueError(f"--seeds {seeds!r} must be an integer >= 1")
    keys = [k for k, _ in sweeps]
    if len(set(keys)) != len(keys):
        raise ValueError(f"a key is swept twice: {keys}")
    points = []
    grid = list(itertools.product(*[v for _, v in sweeps])) if sweeps else [()]
    for combo in grid:
        for seed in range(int(seeds)):
            data = copy.deepcopy(base)
            for k, v in zip(keys, combo):
                _set(data, k, v)
            if seeds > 1:
                if "fracture" in data.get("geometry", {}):
                    data["geometry"]["fracture"]["seed"] = seed
                data["run"]["seed"] = seed
            try:
                cfg = parse_config(data, base_dir, source)
            except ValueError as exc:
                raise ValueError(f"study point {dict(zip(keys, combo))}, seed {seed}: {exc}") from None
            points.append(StudyPoint(len(points), dict(zip(keys, combo)), seed, cfg))
    return points


def scalar_metrics(metrics: dict) -> dict:
    """The numbers of a run's ``metrics.json`` that go into one table row."""
    row = {"time_s": metrics.get("time_s")}
    for name, count in metrics["ledger"]["exited"].items():
        row[f"exited_{name}"] = count
    row["inserted"] = metrics["ledger"]["inserted"]
    row["present"] = metrics["ledger"]["present"]
    for s, seg in metrics.get("segments", {}).items():
        for key in ("n_deposited", "mass_deposited_kg", "max_height_m", "covered_fraction", "front_position_m",
                    "dune_angle_deg"):
            row[f"{s}_{key}"] = seg.get(key)
    return row


def write_tables(folder, points: list, results: list) -> tuple[list, list]:
    """``study.csv`` (one row per run) and ``summary.csv`` (mean, std over seeds); returns both row lists."""
    folder = Path(folder)
    rows = []
    for p, m in zip(points, results):
        row = {"run": p.name, "seed": p.seed}
        row.update({k.split(".")[-1]: v for k, v in p.values.items()})
        row.update(scalar_metrics(m))
        rows.append(row)
    write_csv(folder / "study.csv", rows)
    keys = [k.split(".")[-1] for k in (points[0].values if points else {})]
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    summary = []
    for combo, members in groups.items():
        out = dict(zip(keys, combo))
        out["n_seeds"] = len(members)
        for col in members[0]:
            vals = [m[col] for m in members]
            if col in keys or col in ("run", "seed") or not all(isinstance(v, (int, float)) for v in vals):
                continue
            out[f"{col}_mean"] = float(np.mean(vals))
            out[f"{col}_std"] = float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0
        summary.append(out)
    write_csv(folder / "summary.csv", summary)
    write_atomic(folder / "study.json", lambda s: s.write(json.dumps({"runs": rows}, indent=1).encode()))
    return rows, summary


def plot_study(folder, summary: list, key: str) -> None:
    """Deposited mass per segment and grains at each outlet against the swept ``key`` (mean ± std)."""
    try:
        import matplotlib
    except ImportError:
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [r[key] for r in summary]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for col in summary[0]:
        if col.endswith("_mass_deposited_kg_mean"):
            seg = col[: -len("_mass_deposited_kg_mean")]
            axes[0].errorbar(x, [r[col] * 1e3 for r in summary], [r[col[:-5] + "_std"] * 1e3 for r in summary],
                             marker="o", capsize=3, label=seg)
        if col.startswith("exited_outlet") and col.endswith("_mean"):
            axes[1].errorbar(x, [r[col] for r in summary], [r[col[:-5] + "_std"] for r in summary], marker="s",
                             capsize=3, label=col[len("exited_"):-5])
    axes[0].set_xlabel(key)
    axes[0].set_ylabel("deposited mass [g]")
    axes[0].legend()
    axes[1].set_xlabel(key)
    axes[1].set_ylabel("grains through the outlet")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(Path(folder) / "study.png", dpi=110)
    plt.close(fig)
