"""Shared test setup: make ``tests/reference.py`` importable as ``reference``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))


import pytest  # noqa: E402


@pytest.fixture
def at_one_and_two_threads():
    """``runs(make)``: ``[make() on 1 numba thread, make() on 2]``, the thread count restored after each; skips
    the test where numba has fewer than 2 threads. For the tests that results do not depend on the count."""
    import numba

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 threads")

    def runs(make):
        out = []
        for threads in (1, 2):
            numba.set_num_threads(threads)
            try:
                out.append(make())
            finally:
                numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        return out

    return runs
