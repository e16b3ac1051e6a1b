"""The package prefers OpenMP to TBB, even when ``numba.set_num_threads`` runs before any kernel module is
imported (as the CLI's ``--threads`` does): TBB took ~170 us per parallel region here, and the DEM step has
several per step. Same arithmetic either way (one writer per element), so only the time depends on it."""

import subprocess
import sys

import pytest

CODE = """
import transport, numba
from numba import njit, prange
numba.set_num_threads(1)
@njit(parallel=True)
def f(n):
    s = 0
    for i in prange(n):
        s += i
    return s
f(10)
print(numba.threading_layer())
"""


def _omp_available():
    try:
        from numba.np.ufunc import omppool  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(not _omp_available(), reason="numba has no OpenMP threading layer here")
def test_openmp_is_the_layer_after_set_num_threads():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip().splitlines()[-1] == "omp"
