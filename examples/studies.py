"""The reference study's four comparisons (003 §5, Table 3), each one command.

    python examples/studies.py angle                 # 30, 45, 60, 90° at JRC 31  (quick scale)
    python examples/studies.py jrc                   # JRC 0, 24, 31, 46, 52 at 90°
    python examples/studies.py sequence              # Mix, S:M:L, L:M:S (S 0.4, M 0.6, L 0.8 mm)
    python examples/studies.py rate                  # 0.3, 0.5, 0.7 m/s x JRC 0, 31, 52
    python examples/studies.py angle --scale paper --seeds 3 --workers 2

Each runs ``transport study`` on ``examples/quick_90deg_jrc31.toml`` (or
``paper_90deg_jrc31.toml``), writes ``studies/<name>/`` (a folder per run,
``study.csv``, ``summary.csv``, ``study.png``) and prints the table. The quick
scale keeps the apertures, the grain, the fluid and the inlet speed of the
paper and shrinks the fracture 5x; its runs are cut to ``--duration`` (default
0.3 s of injection): they show where the first proppant goes (front, branch
entry), not the equilibrium bed, which needs the full 2 s (quick) or 18 s
(paper). 003 does not give the S and M sizes of its sequences; 0.4 and 0.6 mm
are our choice (L = 0.8 mm is the paper's).
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
import tomllib
from pathlib import Path

from transport.cli import main as transport

HERE = Path(__file__).parent
STUDIES = {
    "angle": (["angle=30,45,60,90"], {}),
    "jrc": (["jrc=0,24,31,46,52"], {}),
    "sequence": (["sequence=mixed,small_to_large,large_to_small"],
                 {"injection": {"diameters": ["0.4 mm", "0.6 mm", "0.8 mm"]}}),
    "rate": (["rate=0.3 m/s,0.5 m/s,0.7 m/s", "jrc=0,31,52"], {}),
}


def _toml_value(v) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _dump(data: dict, prefix: str = "") -> str:
    """A minimal TOML writer for the config tables (scalars and lists)."""
    lines, tables = [], []
    for k, v in data.items():
        (tables if isinstance(v, dict) else lines).append((k, v))
    out = "".join(f"{k} = {_toml_value(v)}\n" for k, v in lines)
    for k, v in tables:
        name = f"{prefix}.{k}" if prefix else k
        body = _dump(v, name)
        if any(not isinstance(x, dict) for x in v.values()):
            out += f"\n[{name}]\n"
        out += body
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=sorted(STUDIES))
    ap.add_argument("--scale", choices=("quick", "paper"), default="quick")
    ap.add_argument("--seeds", type=int, default=1, help="roughness seeds per point (default 1)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds per run (default 0.3 at the quick scale, the config's at paper scale)")
    ap.add_argument("-o", "--out", default=None, help="study folder (default studies/<study>)")
    args = ap.parse_args(argv)
    sweeps, overrides = STUDIES[args.study]
    base = tomllib.loads((HERE / f"{args.scale}_90deg_jrc31.toml").read_text())
    for table, values in overrides.items():
        base[table].update(values)
    duration = args.duration if args.duration is not None else (0.3 if args.scale == "quick" else None)
    out = Path(args.out or f"studies/{args.study}")
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "base.toml"
        cfg.write_text(_dump(base))
        cmd = ["study", str(cfg), "-o", str(out), "--seeds", str(args.seeds), "--workers", str(args.workers),
               "--force"]
        for s in sweeps:
            cmd += ["--sweep", s]
        if duration is not None:
            cmd += ["--duration", str(duration)]
        code = transport(cmd)
    if code == 0:
        with open(out / "summary.csv") as f:
            rows = list(csv.DictReader(f))
        keys = [k for k in rows[0] if k.endswith("_mass_deposited_kg_mean") or k.startswith("exited_outlet")
                and k.endswith("_mean")]
        head = list(rows[0])[: len(sweeps)]
        print("\t".join(head + [k.replace("_mean", "") for k in keys]))
        for r in rows:
            print("\t".join([r[h] for h in head] + [f"{float(r[k]):.4g}" for k in keys]))
        print(f"figure: {out / 'study.png'}")
    return code


if __name__ == "__main__":
    sys.exit(main())
