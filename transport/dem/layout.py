"""How a :class:`~transport.dem.DEM` holds its state: which arrays exist, their shapes, and which move together.

Spheres are stored in cell order (re-sorted at every list rebuild); ``pid`` maps a storage row to
the sphere's id. The names below are the attributes of a DEM; the engine permutes, the removal
selects and a checkpoint writes them by these lists.

Per sphere, permuted together at every rebuild (``SPHERE_ARRAYS``)::

    pos, vel, omega        (n, 3) float64 [m], [m/s], [rad/s]
    radius, mass, inertia  (n,) float64 [m], [kg], [kg m²]
    pid                    (n,) int64    sphere id (0-based; ids are never reused)
    body                   (n,) int64    clump of the sphere (-1: a free sphere)
    force, torque          (n, 3) float64 [N], [N m]  of the last force pass
    mkey, mhist, mnorm     (n, S), (n, S, 6), (n, S, 3): mesh-wall contacts (S = 0 without a mesh)

Per sphere, only once used (``OPTIONAL_ARRAYS``; ``None`` until then): ``_fext``, ``_text`` (n, 3)
float64 [N], [N m], the external force and torque (``DEM.fext``, ``DEM.text``).

Planar-wall contacts (``WALL_ARRAYS``), one entry per sphere and wall within its reach::

    wnear    (n,) int64      bit mask of the walls sphere i may touch before the next rebuild
    wstart   (n + 1,) int64  its entries are wstart[i]:wstart[i + 1], in increasing wall index
    whist    (m, h) float64  [m], [N m] shear spring xyz, then the rolling spring xyz (h = 6: epsd2)
    wtouch   (m,) uint8      1 while touching

Per clump, in clump order (``BODY_ARRAYS``): ``bpos``, ``bvel``, ``bL`` (c, 3), ``bq`` (c, 4),
``bmass``, ``bvolume`` (c,), ``bmoments`` (c, 3), ``bstart`` (c + 1) and ``bmember`` (storage rows of
its spheres), ``boffset`` (their body-frame offsets), ``bid``, ``btag`` (c,) int64, ``bfext`` (c, 6).

The neighbour list (``LIST_ARRAYS``)::

    start   (n + 1,) int64   pairs of row i (as the lower index) are start[i]:start[i + 1]
    nbr     (p,) int32       the other sphere of each pair
    hist    (p, h) float64   shear (and rolling) spring of each pair (zero when apart)
    touch   (p,) uint8       1 while touching
    ref     (n, 3) float64   positions at the rebuild (a drift beyond skin/2 triggers the next)
    tstart, tlist            triangles near each sphere (mesh walls only)

Rebuilt from these (not written to checkpoints): the reverse index ``rstart`` (n + 1) int64,
``rpos`` (p,) int32 (the slot of pair k among the pairs of its second grain) and the force rows
``jrow`` (p, 6) float64 [N], [N m] (force and torque on the second grain, in that order; zero
while a pair does not touch: every touching row is rewritten by the next pair pass), and ``jtouch``
(p,) uint8, ``touch`` in the order of those rows. Nor is the inner list of the pair pass
(``_ilist`` (p,) int32, ``_icount`` (n,) int32, ``_iblock`` (blocks,) int64: the listed pairs
within ``r_i + r_j + inner skin``) with ``iref`` (n, 3) float64 [m], the positions it was listed
at: it is listed again by the first pair pass after a restore (results do not depend on when it
is listed; ``DEM._refresh_inner``).
"""

from __future__ import annotations

from ..config import Material
from ._kernels import ROLL_EPSD2

__all__ = ["SPHERE_ARRAYS", "OPTIONAL_ARRAYS", "WALL_ARRAYS", "BODY_ARRAYS", "LIST_ARRAYS", "hist_width"]

SPHERE_ARRAYS = ("pos", "vel", "omega", "radius", "mass", "inertia", "pid", "body", "force", "torque", "mkey",
                 "mhist", "mnorm")
OPTIONAL_ARRAYS = ("_fext", "_text")
WALL_ARRAYS = ("wnear", "wstart", "whist", "wtouch")
BODY_ARRAYS = ("bpos", "bvel", "bq", "bL", "bmass", "bmoments", "bstart", "bmember", "boffset", "bid", "bfext",
               "bvolume", "btag")
LIST_ARRAYS = ("start", "nbr", "hist", "touch", "ref", "tstart", "tlist")


def hist_width(material: Material) -> int:
    """Doubles of contact history per pair and per planar-wall contact: the tangential spring (3),
    and the rolling spring (3) where the rolling model has one (epsd2; cdt and off keep none)."""
    return 6 if material.rolling_code == ROLL_EPSD2 else 3
