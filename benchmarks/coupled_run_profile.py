"""Where a coupled run's time goes: cProfile of fluid steps after a warm-up.

    python benchmarks/coupled_run_profile.py [CONFIG] [WARMUP] [STEPS]
    # default examples/quick_90deg_jrc31.toml 1500 300

Builds the config's simulation (roughfrac at the edge, as ``transport run`` does), advances
WARMUP fluid steps, then profiles STEPS more and prints the top entries by own time.
"""

import cProfile
import pstats
import sys

from transport.cli import _geometry
from transport.runconfig import load_config
from transport.runner import build_simulation


def main(config="examples/quick_90deg_jrc31.toml", warmup=1500, steps=300):
    cfg = load_config(config)
    sim = build_simulation(cfg, _geometry(cfg))
    for _ in range(int(warmup)):
        sim.step()
    print(f"{sim.dem.n_grains} grains, {sim.fluid.n_cells} fluid cells ({sim.fluid.name}); {steps} fluid steps:")
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(int(steps)):
        sim.step()
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main(*sys.argv[1:])
