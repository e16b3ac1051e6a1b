"""Nearest cell centre by the bin grid (transport.coupling.centres) equals the brute force."""

import numpy as np
import pytest

from transport.coupling.centres import CentreGrid


def test_nearest_centre_equals_brute_force():
    rng = np.random.default_rng(3)
    # a thin sheet of centres (a mid-surface) and points around and beyond it
    c = np.column_stack([rng.uniform(0, 0.05, 400), rng.normal(0, 1e-4, 400), rng.uniform(0, 0.01, 400)])
    p = np.column_stack([rng.uniform(-0.01, 0.06, 3000), rng.uniform(-3e-3, 3e-3, 3000), rng.uniform(-5e-3, 0.015, 3000)])
    got = CentreGrid(c, 1e-3).nearest(p)
    d2 = ((p[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
    want = np.argmin(d2, axis=1)  # ties: the lower index, as the grid
    assert np.array_equal(got, want)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="bin size"):
        CentreGrid(np.zeros((3, 3)), 0.0)
    with pytest.raises(ValueError, match="centres"):
        CentreGrid(np.zeros((0, 3)), 1e-3)
