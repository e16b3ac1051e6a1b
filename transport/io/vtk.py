"""Particle snapshots as VTK (``.vtu``, via meshio): ParaView and pyvista open them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import atomic_path

__all__ = ["write_particles_vtu"]


def write_particles_vtu(path, state: dict) -> None:
    """Write grains as VTK vertices with point data ``id``, ``radius`` [m], ``velocity`` [m/s], ``omega`` [rad/s].

    ``state`` as :meth:`transport.dem.DEM.state_by_id` returns it. Atomic (temporary file, then rename).
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".vtu":
        raise ValueError(f"snapshot path {str(path)!r} must end in .vtu")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    pos = np.asarray(state["position"], dtype=np.float64)
    n = len(pos)
    mesh = meshio.Mesh(
        pos,
        [("vertex", np.arange(n).reshape(-1, 1))],
        point_data={
            "id": np.asarray(state["id"], dtype=np.int64),
            "radius": np.asarray(state["radius"], dtype=np.float64),
            "velocity": np.asarray(state["velocity"], dtype=np.float64),
            "omega": np.asarray(state["omega"], dtype=np.float64),
        },
    )
    with atomic_path(path, ".vtu") as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
