"""Mid-surface networks as files: gmsh MSH 4.1 (physical groups + element data) and VTK ``.vtu``.

The ``.msh`` holds the quads in physical surfaces ``main`` and ``branch`` and
every line group as a physical curve (``inlet``, ``outlet_*``, ``junction``),
followed by ``$ElementData`` blocks ``aperture``, ``aperture_y``,
``mid_offset`` [m] and ``segment`` for every element (on a line: the mean over
the quads that share it). meshio reads them as cell data. The ``.vtu`` holds
the same cells and data, plus ``line_group``: on a line, its index in
:data:`roughfrac.midsurface.LINE_GROUPS` (``inlet, outlet_main, outlet_branch_1,
outlet_branch_2, junction``: part of the file format), -1 on quads. Both are written atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from roughfrac.io.atomic import write_atomic

__all__ = ["write_midsurface_msh", "write_midsurface_vtu", "CELL_FIELDS"]

CELL_FIELDS = ("aperture", "aperture_y", "mid_offset", "segment")
"""Per-cell fields written to both files, in this order."""

_LINE, _QUAD = 1, 3  # gmsh element types
_SURFACES = ("main", "branch")


def _line_values(ms) -> dict:
    """Each cell field on each line: the mean over the quads that contain the line's two nodes."""
    q = ms.quads
    edges = np.concatenate([np.sort(q[:, [k, (k + 1) % 4]], axis=1) for k in range(4)])
    owner = np.tile(np.arange(len(q)), 4)
    n = len(ms.points)
    key = edges[:, 0] * n + edges[:, 1]
    lines = np.sort(ms.lines, axis=1)
    lkey = lines[:, 0] * n + lines[:, 1]
    order = np.argsort(key, kind="stable")
    ks = key[order]
    out = {}
    lo = np.searchsorted(ks, lkey, "left")
    hi = np.searchsorted(ks, lkey, "right")
    if np.any(hi == lo):
        bad = int(np.nonzero(hi == lo)[0][0])
        raise ValueError(f"line {bad} (nodes {ms.lines[bad].tolist()}) is not an edge of any quad")
    for name in CELL_FIELDS:
        v = np.asarray(getattr(ms, name), dtype=np.float64)[owner[order]]
        c = np.concatenate([[0.0], np.cumsum(v)])
        out[name] = (c[hi] - c[lo]) / (hi - lo)
    return out


def write_midsurface_msh(ms, path) -> None:
    """Write a :class:`~roughfrac.midsurface.MidSurface` as MSH 4.1 with physical groups and element data."""
    from roughfrac.io.gmsh import _check_msh_path, _gmsh_session, _one_line

    path = _check_msh_path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    line_vals = _line_values(ms)
    tags_data = []  # (element tags, {field: values}) in the order gmsh writes the elements
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=f".{path.name}.") as scratch:
        scratch_file = Path(scratch) / "mesh.msh"
        opts = {"Mesh.MshFileVersion": 4.1, "Mesh.Binary": 0, "Mesh.SaveAll": 0}
        with _gmsh_session("roughfrac_midsurface", opts) as gmsh:
            next_tag = 1
            surf_tags = {}
            for s, name in enumerate(_SURFACES):
                if np.any(ms.segment == s):
                    surf_tags[s] = gmsh.model.addDiscreteEntity(2)
            first = surf_tags[min(surf_tags)]
            gmsh.model.mesh.addNodes(2, first, np.arange(1, len(ms.points) + 1), ms.points.ravel())
            # curves first: gmsh writes entities by dimension, so element tags follow that order
            for g, name in enumerate(ms.group_names):
                sel = ms.line_group == g
                if not sel.any():
                    continue
                tag = gmsh.model.addDiscreteEntity(1)
                et = np.arange(next_tag, next_tag + int(sel.sum()))
                next_tag += len(et)
                gmsh.model.mesh.addElementsByType(tag, _LINE, et, (ms.lines[sel] + 1).ravel())
                gmsh.model.addPhysicalGroup(1, [tag], g + 1, name)
                tags_data.append((et, {f: line_vals[f][sel] for f in CELL_FIELDS}))
            for s, tag in surf_tags.items():
                sel = ms.segment == s
                et = np.arange(next_tag, next_tag + int(sel.sum()))
                next_tag += len(et)
                gmsh.model.mesh.addElementsByType(tag, _QUAD, et, (ms.quads[sel] + 1).ravel())
                gmsh.model.addPhysicalGroup(2, [tag], 100 + s, _SURFACES[s])
                tags_data.append((et, {f: np.asarray(getattr(ms, f), dtype=np.float64)[sel] for f in CELL_FIELDS}))
            try:
                gmsh.write(str(scratch_file))
            except Exception as error:  # gmsh raises bare Exception
                raise RuntimeError(f"gmsh could not write {path}: {_one_line(error)}") from None
        tags = np.concatenate([t for t, _ in tags_data])
        blocks = []
        for f in CELL_FIELDS:
            vals = np.concatenate([d[f] for _, d in tags_data])
            body = "\n".join(f"{t} {v:.17g}" for t, v in zip(tags, vals))
            blocks.append(f'$ElementData\n1\n"{f}"\n1\n0.0\n3\n0\n1\n{len(tags)}\n{body}\n$EndElementData\n')
        extra = "".join(blocks).encode()

        def copy(stream):
            stream.write(scratch_file.read_bytes())
            stream.write(extra)

        write_atomic(path, copy)


def write_midsurface_vtu(ms, path) -> None:
    """Write a :class:`~roughfrac.midsurface.MidSurface` as VTK unstructured grid (meshio), atomically."""
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".vtu":
        raise ValueError(f"path {str(path)!r} must end in .vtu")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: directory {path.parent} does not exist")
    line_vals = _line_values(ms)
    cell_data = {f: [np.asarray(getattr(ms, f), dtype=np.float64), line_vals[f]] for f in CELL_FIELDS}
    cell_data["line_group"] = [np.full(ms.n_cells, -1, np.int32), ms.line_group.astype(np.int32)]
    mesh = meshio.Mesh(ms.points, [("quad", ms.quads), ("line", ms.lines)], cell_data=cell_data)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".vtu", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the mode open() would
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
