"""transport: CFD-DEM of proppant in rough fractures.

The DEM engine (``transport.dem``), the 3-D fluid solver (``transport.fluid``), the gap model
(``transport.gap``), their coupling (``transport.coupling``), runs and studies (``transport.cli``).
Its physics never imports roughfrac: the two meet through files and arrays.
"""

import numba as _numba

# The kernels alternate between short parallel regions: OpenMP wakes its threads in a few microseconds, TBB
# took ~170 us per region here. Prefer OpenMP where it exists. This must be set before the first parallel
# call anywhere, the CLI's ``numba.set_num_threads`` included (which, called before the DEM kernels were
# imported, had started TBB for every `--threads` run until session 6).
_numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

__version__ = "0.1.0"

__all__: list[str] = []
