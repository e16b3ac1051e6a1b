"""Fluid fields as VTK unstructured grids (``.vtu``, via meshio): ParaView and pyvista open them."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from .mesh import FVMesh

__all__ = ["write_fluid_vtu"]


def write_fluid_vtu(path, mesh: FVMesh, fields: dict) -> None:
    """Write the mesh cells with cell data ``fields`` (name -> (n_cells,) or (n_cells, 3)) to ``path``.

    Atomic: meshio writes a temporary file beside ``path``, which is then renamed onto it.
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".vtu":
        raise ValueError(f"VTK path {str(path)!r} must end in .vtu")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    bounds = np.cumsum([0] + [len(c) for _, c in mesh.cell_blocks])
    cell_data = {}
    for name, values in fields.items():
        v = np.asarray(values, dtype=np.float64)
        if v.shape[0] != mesh.n_cells:
            raise ValueError(f"field {name!r} has {v.shape[0]} rows, the mesh {mesh.n_cells} cells")
        cell_data[name] = [v[bounds[k]:bounds[k + 1]] for k in range(len(mesh.cell_blocks))]
    out = meshio.Mesh(mesh.points, [(t, c) for t, c in mesh.cell_blocks], cell_data=cell_data)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".vtu", dir=path.parent)
    os.close(fd)
    try:
        meshio.write(tmp, out, file_format="vtu")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
