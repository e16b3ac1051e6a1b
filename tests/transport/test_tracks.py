"""Tracks of chosen grains through hand-built snapshots."""

import numpy as np
import pytest

from transport.metrics import FractureLayout
from transport.tracks import track

LAYOUT = FractureLayout(main_length=0.1, height=0.02, main_aperture=2e-3, branch_length=0.08,
                        branch_aperture=1e-3, angle_deg=90.0)


def test_track_through_main_into_the_branch():
    """Grain 7: (0.01, 0, 0.01) at t = 0, (0.03, 0, 0.01) at 0.1 s, absent at 0.2 s, then in branch_1
    (y > 0 at 90°) at (0.05, 0.01, 0.01) at 0.3 s. Displacements 0.02 and |(0.04, 0.01, 0)|; the path adds
    |(0.02, 0.01, 0)| to 0.02; the branch sample is 0.01 m along the branch from the node line."""
    times = [0.0, 0.1, 0.2, 0.3]
    ids = [np.array([3, 7]), np.array([7, 3, 9]), np.array([3]), np.array([9, 7])]
    other = [0.02, 0.0, 0.005]
    positions = [np.array([other, [0.01, 0, 0.01]]), np.array([[0.03, 0, 0.01], other, other]),
                 np.array([other]), np.array([other, [0.05, 0.01, 0.01]])]
    velocities = [np.array([[0, 0, 0], [0.2, 0, 0]]), np.array([[0.2, 0, 0], [0, 0, 0], [0, 0, 0]]),
                  np.zeros((1, 3)), np.array([[0, 0, 0], [0.0, 0.03, -0.04]])]
    tr = track(7, times, ids, positions, velocities, layout=LAYOUT)
    assert tr.n == 3 and tr.time.tolist() == [0.0, 0.1, 0.3]
    assert tr.speed.tolist() == pytest.approx([0.2, 0.2, 0.05], rel=1e-15)
    assert tr.displacement == pytest.approx([0.0, 0.02, np.hypot(0.04, 0.01)], rel=1e-15)
    assert tr.path_length == pytest.approx([0.0, 0.02, 0.02 + np.hypot(0.02, 0.01)], rel=1e-15)
    assert tr.segment == ("main", "main", "branch_1")
    assert tr.along == pytest.approx([0.01, 0.03, 0.01], rel=1e-12)
    assert track(7, times, ids, positions, velocities).segment is None
    with pytest.raises(ValueError, match="grain_id = 5 is in none of the 4 snapshots"):
        track(5, times, ids, positions, velocities)
    with pytest.raises(ValueError, match="strictly increasing"):
        track(7, [0.0, 0.1, 0.1, 0.3], ids, positions, velocities)
    with pytest.raises(ValueError, match="snapshot 1 lists grain id 3 2 times"):
        track(3, times[:2], [ids[0], np.array([3, 3, 9])], positions[:2], velocities[:2])
