"""DEM checkpoints: everything the next step reads, in one ``.npz``; a resumed run is bit-identical.

``DEM.save_checkpoint`` and ``DEM.load_checkpoint`` call these functions. A checkpoint holds the
arrays of :mod:`~transport.dem.layout` (not what is rebuilt from them: the reverse index and the
per-pair force rows), the planar walls, the external forces the stored forces already hold, the
clock, the counters and the ledger. The material, the mesh, the periodic box, the servo and the
domain are given again when loading.
"""

from __future__ import annotations

import io

import numpy as np

from ..io.atomic import write_atomic
from . import _list_kernels as L
from .layout import BODY_ARRAYS, LIST_ARRAYS, SPHERE_ARRAYS, WALL_ARRAYS
from .ledger import Ledger

__all__ = ["CHECKPOINT_VERSION", "save_checkpoint", "restore_checkpoint"]

CHECKPOINT_VERSION = 2
"""2: planar-wall history only for the walls within reach; external force only once used."""


def save_checkpoint(dem, path) -> None:
    """Write the state of ``dem`` to ``path`` (``.npz``) atomically."""
    arrays = {name: getattr(dem, name) for name in SPHERE_ARRAYS + WALL_ARRAYS + BODY_ARRAYS + LIST_ARRAYS}
    zero = np.zeros((0, 3))
    arrays.update(fext=zero if dem._fext is None else dem._fext, text=zero if dem._text is None else dem._text,
                  fext_in=zero if dem._fext_in is None else dem._fext_in,
                  text_in=zero if dem._text_in is None else dem._text_in, wall_p=dem.wall_p, wall_n=dem.wall_n,
                  wall_v=dem.wall_v, wall_ref=dem.wall_ref, gravity=dem.gravity, period=dem.period,
                  scalars=np.array([dem.time, dem.dt, dem.skin, dem._r_max]),
                  counters=np.array([dem.next_pid, dem.next_bid, dem.n, dem.ledger.inserted, CHECKPOINT_VERSION],
                                    np.int64),
                  removed_names=np.array(list(dem.ledger.removed), dtype=str),
                  removed_counts=np.array(list(dem.ledger.removed.values()), np.int64))

    def write(stream):
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        stream.write(buf.getvalue())

    write_atomic(path, write)


def restore_checkpoint(dem, path, material, *, mesh=None, periodic=None, servo=None, domain=None) -> None:
    """Fill ``dem``, a bare ``DEM`` (made by ``DEM.__new__``), from the checkpoint at ``path``."""
    with np.load(path) as data:
        d = {k: data[k] for k in data.files}
    if int(d["counters"][4]) != CHECKPOINT_VERSION:
        raise ValueError(f"{path}: checkpoint version {int(d['counters'][4])}, this code reads {CHECKPOINT_VERSION}")
    dem._set_material(material)
    if d["hist"].shape[1] != dem._hist_width:
        raise ValueError(f"{path}: the checkpoint keeps {d['hist'].shape[1]} history doubles per contact, the "
                         f"material's rolling model {material.rolling_model!r} needs {dem._hist_width}: "
                         "resume with the material of the run that wrote it")
    dem.mesh, dem.periodic, dem.servo, dem.domain = mesh, periodic, servo, domain
    for name in SPHERE_ARRAYS + WALL_ARRAYS + BODY_ARRAYS + LIST_ARRAYS:
        setattr(dem, name, np.ascontiguousarray(d[name]))
    dem._fext, dem._text = (None, None) if len(d["fext"]) == 0 else (d["fext"].copy(), d["text"].copy())
    for name in ("wall_p", "wall_n", "wall_v", "wall_ref", "gravity", "period"):
        setattr(dem, name, np.ascontiguousarray(d[name]))
    dem._fext_in, dem._text_in = (None if len(d[k]) == 0 else d[k].copy() for k in ("fext_in", "text_in"))
    dem.time, dem.dt, dem.skin, dem._r_max = (float(x) for x in d["scalars"])
    dem.next_pid, dem.next_bid, dem.n, inserted = (int(x) for x in d["counters"][:4])
    dem.ledger = Ledger(inserted, dict(zip(d["removed_names"].tolist(), d["removed_counts"].tolist())))
    if mesh is not None:
        dem._bin_mesh()
    dem._layout(*L.reverse_index(dem.start, dem.nbr))
    dem._refresh_inner()  # (not saved: results do not depend on when it was listed, see DEM._refresh_inner)
