"""``transport`` command line: parse, one library call, write files.

    transport bench slot-settle [--init DATA] [--n 20000] [--steps 20000] [--threads N]
                                [--rolling cdt|epsd2] [--dump FILE]
    transport verify dem|fluid [CASE ...] [--json]

Errors end with exit code 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="transport", description="CFD-DEM proppant transport in rough fractures "
                "(in development: the DEM engine and its benchmark so far).")
    p.add_argument("--version", action="version", version="transport 0.1.0")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, required=True)
    b = sub.add_parser("bench", help="benchmarks against the peer codes")
    bsub = b.add_subparsers(dest="bench", parser_class=_Parser, required=True)
    s = bsub.add_parser("slot-settle", help="the LIGGGHTS slot-settling benchmark (shared/bench/liggghts)",
                        description="Settle spheres in a thin slot exactly as ../shared/bench/liggghts/ defines it, "
                        "through the library's DEM step loop; prints end-state statistics and, last, "
                        "particle_steps_per_s=<number>.")
    s.add_argument("--init", default=None, help="LIGGGHTS data file of the initial state "
                   "(default: written by ../shared/bench/liggghts/make_init.py for --n)")
    s.add_argument("--n", type=int, default=20000, choices=(5000, 20000, 100000),
                   help="grains, when the initial state is made here (default 20000)")
    s.add_argument("--steps", type=int, default=20000, help="timed steps (default 20000)")
    s.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    s.add_argument("--rolling", choices=("cdt", "epsd2", "off"), default="cdt", help="rolling model (default cdt)")
    s.add_argument("--dump", default=None, help="write the final state as a LIGGGHTS-style dump")
    s.add_argument("--vtk", default=None, help="write the final state as a VTK .vtu snapshot (ParaView)")
    v = sub.add_parser("verify", help="validation cases with expected values and tolerances")
    vsub = v.add_subparsers(dest="what", parser_class=_Parser, required=True)
    vd = vsub.add_parser("dem", help="DEM contact mechanics against analytic results",
                         description="Run the DEM validation cases (all by default) and print measured, expected, "
                         "tolerance and ok for each; exit 1 if any fails.")
    vd.add_argument("cases", nargs="*", help="case names (default: all)")
    vd.add_argument("--json", action="store_true", help="print a JSON list of {case, measured, expected, tolerance, ok}")
    vf = vsub.add_parser("fluid", help="fluid solver against analytic flows (Poiseuille, cubic law, junction split)",
                         description="Run the fluid validation cases (all by default) and print measured, expected, "
                         "tolerance and ok for each; exit 1 if any fails.")
    vf.add_argument("cases", nargs="*", help="case names (default: all)")
    vf.add_argument("--json", action="store_true", help="print a JSON list of {case, measured, expected, tolerance, ok}")
    return p


def _verify_dem(args) -> int:
    from .verify import run_dem_cases

    return _print_checks(run_dem_cases(args.cases), args.json)


def _verify_fluid(args) -> int:
    from .fluid.verify import run_fluid_cases

    return _print_checks(run_fluid_cases(args.cases), args.json)


def _print_checks(checks, as_json: bool) -> int:
    import json

    if as_json:
        print(json.dumps([c.to_dict() for c in checks]))
    else:
        for c in checks:
            kind = "abs" if c.absolute else "rel"
            print(f"{c.case:24s} measured {c.measured:.6g}  expected {c.expected:.6g}  "
                  f"tolerance {c.tolerance:g} ({kind})  {'ok' if c.ok else 'FAIL'}")
    return 0 if all(c.ok for c in checks) else 1


_BOXES = {5000: (0.05, 0.002, 0.025), 20000: (0.1, 0.002, 0.05), 100000: (0.25, 0.002, 0.1)}


def _make_init(n: int) -> Path:
    here = Path.cwd()
    for base in (here, *here.parents):
        script = base / "shared" / "bench" / "liggghts" / "make_init.py"
        if not script.is_file():
            script = base.parent / "shared" / "bench" / "liggghts" / "make_init.py"
        if script.is_file():
            break
    else:
        raise FileNotFoundError("no --init given and ../shared/bench/liggghts/make_init.py not found")
    lx, ly, lz = _BOXES[n]
    out = Path(tempfile.gettempdir()) / f"transport_init_n{n}.data"
    subprocess.run([sys.executable, str(script), "--n", str(n), "--lx", str(lx), "--ly", str(ly), "--lz", str(lz),
                    "--out", str(out)], check=True, capture_output=True)
    return out


def _bench_slot_settle(args) -> int:
    if args.threads is not None:
        if args.threads < 1:
            raise ValueError(f"--threads {args.threads} must be >= 1")
        import numba

        numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    if args.steps < 1:
        raise ValueError(f"--steps {args.steps} must be >= 1")
    init = Path(args.init) if args.init else _make_init(args.n)
    from .bench.slot_settle import slot_settle
    from .io.liggghts import read_granular_data, write_dump

    result = slot_settle(init, steps=args.steps, rolling=args.rolling)
    dem = result.dem
    ke_t, ke_r = dem.kinetic_energy()
    st = dem.state_by_id()
    speed = (st["velocity"] ** 2).sum(axis=1) ** 0.5
    top = st["position"][:, 2] + st["radius"]
    import numpy as np

    print(f"slot-settle: n={result.n} steps={result.steps} rolling={args.rolling} threads="
          f"{__import__('numba').get_num_threads()} loop={result.loop_seconds:.3f} s rebuilds={result.rebuilds}")
    print(f"  KE trans {ke_t:.4e} J rot {ke_r:.4e} J; settled (|v| < 1 mm/s) {np.mean(speed < 1e-3):.4f}; "
          f"bed height (p99 of z + r) {np.percentile(top, 99) * 1e3:.4f} mm")
    print(f"  peak memory {result.peak_rss_mib:.1f} MiB")
    if args.dump:
        data = read_granular_data(init)
        write_dump(args.dump, result.steps, data.box_lo, data.box_hi, st)
        print(f"  dump {args.dump}")
    if args.vtk:
        from .io.vtk import write_particles_vtu

        write_particles_vtu(args.vtk, st)
        print(f"  snapshot {args.vtk}")
    print(f"particle_steps_per_s={result.particle_steps_per_s:.6e}")
    return 0


def main(argv=None) -> int:
    """Entry point of the ``transport`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "bench" and args.bench == "slot-settle":
            return _bench_slot_settle(args)
        if args.command == "verify" and args.what == "dem":
            return _verify_dem(args)
        if args.command == "verify" and args.what == "fluid":
            return _verify_fluid(args)
    except (ValueError, TypeError, FileNotFoundError, OSError, FloatingPointError) as exc:
        print(f"transport {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except Exception as exc:  # one line, with a way to see the traceback
        if os.environ.get("TRANSPORT_DEBUG"):
            raise
        print(f"transport {args.command}: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} "
              "(set TRANSPORT_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
