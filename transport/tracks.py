"""Tracks of chosen grains through a sequence of snapshots (003 Fig. 21: velocity, displacement, time).

A pure function of snapshots: each snapshot gives the grains' ids ``(n_k,) int``,
positions ``(n_k, 3) [m]`` and velocities ``(n_k, 3) [m/s]`` at a time [s]. A
grain absent from a snapshot (not yet inserted, or gone through an outlet)
has no sample there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .metrics import SEGMENTS, FractureLayout, segment_coordinates

__all__ = ["Track", "track"]


@dataclass(frozen=True)
class Track:
    """One grain's samples, ``k`` of them, in time order.

    Attributes
    ----------
    grain_id : int
    time : (k,) [s]
    position : (k, 3) [m]
    velocity : (k, 3) [m/s]
    speed : (k,) [m/s]
    displacement : (k,) [m], straight-line distance from the first sample
    path_length : (k,) [m], sum of the straight steps between samples (a lower bound of the path)
    segment : (k,) str or None, the segment of each sample ("outside" if none); None without a layout
    along : (k,) [m] or None, distance along that segment (the transport distance); None without a layout
    """

    grain_id: int
    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    speed: np.ndarray
    displacement: np.ndarray
    path_length: np.ndarray
    segment: tuple | None
    along: np.ndarray | None

    @property
    def n(self) -> int:
        return int(self.time.size)


def track(grain_id: int, times, ids, positions, velocities, *, layout: FractureLayout | None = None) -> Track:
    """The track of ``grain_id`` through snapshots ``(times[k], ids[k], positions[k], velocities[k])``.

    Raises ValueError if the snapshots disagree in length, the times do not
    increase, a snapshot lists an id twice, or the grain is in no snapshot.
    """
    times = np.asarray(times, dtype=np.float64)
    if times.ndim != 1 or not (len(ids) == len(positions) == len(velocities) == times.size):
        raise ValueError(f"times ({times.size}), ids ({len(ids)}), positions ({len(positions)}) and velocities "
                         f"({len(velocities)}) must hold one entry per snapshot")
    if times.size and not (np.all(np.isfinite(times)) and np.all(np.diff(times) > 0)):
        raise ValueError("times must be finite and strictly increasing [s]")
    t, p, v = [], [], []
    for k in range(times.size):
        ik = np.asarray(ids[k])
        pk = np.asarray(positions[k], dtype=np.float64)
        vk = np.asarray(velocities[k], dtype=np.float64)
        if pk.shape != (ik.size, 3) or vk.shape != (ik.size, 3):
            raise ValueError(f"snapshot {k}: ids {ik.shape}, positions {pk.shape} and velocities {vk.shape} must "
                             "be (n,), (n, 3), (n, 3)")
        hit = np.flatnonzero(ik == grain_id)
        if hit.size > 1:
            raise ValueError(f"snapshot {k} lists grain id {grain_id} {hit.size} times")
        if hit.size:
            t.append(times[k])
            p.append(pk[hit[0]])
            v.append(vk[hit[0]])
    if not t:
        raise ValueError(f"grain_id = {grain_id!r} is in none of the {times.size} snapshots")
    t, p, v = np.array(t), np.array(p), np.array(v)
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    path = np.concatenate([[0.0], np.cumsum(steps)])
    seg = along = None
    if layout is not None:
        sc = segment_coordinates(p, layout)
        seg = tuple(SEGMENTS[s] if s >= 0 else "outside" for s in sc.segment)
        along = sc.along
    return Track(int(grain_id), t, p, v, np.linalg.norm(v, axis=1), np.linalg.norm(p - p[0], axis=1), path, seg,
                 along)
