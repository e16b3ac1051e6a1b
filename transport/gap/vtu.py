"""Gap-model fields on the mid-surfaces as VTK ``.vtu`` (meshio), written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.atomic import atomic_path

__all__ = ["write_gap_vtu"]


def write_gap_vtu(path, mesh, fields: dict) -> None:
    """Write the cells of ``mesh`` (a :class:`~transport.gap.mesh.GapMesh`) with per-cell ``fields``.

    ``fields`` maps names to (k,) or (k, 3) arrays in the mesh's cell order;
    triangles and quads become two cell blocks (data split accordingly).
    Temporary file beside ``path``, then a rename.
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".vtu":
        raise ValueError(f"path {str(path)!r} must end in .vtu")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    quad = mesh.cells[:, 3] >= 0
    blocks, masks = [], []
    if (~quad).any():
        blocks.append(("triangle", mesh.cells[~quad, :3]))
        masks.append(~quad)
    if quad.any():
        blocks.append(("quad", mesh.cells[quad]))
        masks.append(quad)
    cell_data = {}
    for name, v in fields.items():
        v = np.asarray(v)
        if v.shape[0] != mesh.n_cells:
            raise ValueError(f"field {name!r} has {v.shape[0]} values; the mesh has {mesh.n_cells} cells")
        cell_data[name] = [np.ascontiguousarray(v[mk]) for mk in masks]
    out = meshio.Mesh(mesh.points, blocks, cell_data=cell_data)
    with atomic_path(path, ".vtu") as tmp:
        meshio.write(tmp, out, file_format="vtu")
