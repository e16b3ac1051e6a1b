"""Finite volumes on a mid-surface network: cells, edges, junctions and boundary groups.

A :class:`GapMesh` holds polygon cells (triangles or quads) on the fracture
mid-surfaces with their local aperture, and the line groups of the file
(``inlet``, ``outlet_*``, ``junction``). It builds the two-point finite-volume
graph the gap solver runs on:

- every edge shared by two cells is a **link** between them;
- every edge shared by three or four cells (where a branch meets the main
  fracture) gets a **junction node** of its own, with no storage, and one
  half-link to each cell: the fluxes into the node sum to zero exactly, so
  mass is conserved at the junction by construction;
- every edge of one cell is a boundary edge: no flow unless its line group is
  given a boundary condition.

Files are read with meshio (``.msh`` with physical curves, or the ``.vtu``
that ``roughfrac fracture --midsurface`` writes); transport never imports
roughfrac, the two meet in the file format.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GapMesh", "read_gap_mesh", "slot_mesh", "LINE_GROUPS"]

LINE_GROUPS = ("inlet", "outlet_main", "outlet_branch_1", "outlet_branch_2", "junction")
"""Group names of the ``line_group`` index in a ``.vtu`` mid-surface file (the file format's order)."""


def _where(points: np.ndarray, nodes) -> str:
    p = points[np.asarray(nodes)].mean(axis=0)
    return f"at ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g}) m"


@dataclass(frozen=True, eq=False)
class GapMesh:
    """Cells on a mid-surface network and the finite-volume graph between them.

    Construct with :meth:`from_arrays` or :func:`read_gap_mesh`.

    Attributes
    ----------
    points : (n, 3) float64 [m]
    cells : (k, 4) int64
        Node indices; triangles have ``-1`` in the last slot.
    aperture : (k,) float64 [m]
        Local gap along the wall normal.
    mid_offset : (k,) float64 [m]
        Where the mid-surface sits along the normal (0 if the file has none).
    groups : dict of str -> (m_g, 2) int64
        Node pairs of each line group.
    centre : (k, 3) float64 [m]
        Area-weighted centroid of each cell.
    area : (k,) float64 [m²]
    normal : (k, 3) float64
        Unit normal of each cell.
    edge_nodes : (e, 2) int64
        Sorted node pair of every distinct edge.
    edge_mid : (e, 3) float64 [m]
    edge_length : (e,) float64 [m]
    edge_group : (e,) int64
        Index into ``group_names`` or -1.
    group_names : tuple of str
    face_cell, face_edge : (f,) int64
        One entry per (cell, edge) pair: a half-face.
    face_normal : (f, 3) float64
        Unit normal of the edge in the cell's plane, pointing out of the cell.
    face_dist : (f,) float64 [m]
        Distance from the cell centre to the edge along ``face_normal``.
    edge_n_cells : (e,) int64
        Number of cells sharing each edge (1 boundary, 2 interior, 3-4 junction).
    """

    points: np.ndarray
    cells: np.ndarray
    aperture: np.ndarray
    mid_offset: np.ndarray
    groups: dict
    centre: np.ndarray
    area: np.ndarray
    normal: np.ndarray
    edge_nodes: np.ndarray
    edge_mid: np.ndarray
    edge_length: np.ndarray
    edge_group: np.ndarray
    group_names: tuple
    face_cell: np.ndarray
    face_edge: np.ndarray
    face_normal: np.ndarray
    face_dist: np.ndarray
    edge_n_cells: np.ndarray

    @property
    def n_cells(self) -> int:
        return int(len(self.cells))

    @property
    def n_edges(self) -> int:
        return int(len(self.edge_nodes))

    def group_edges(self, name: str) -> np.ndarray:
        """Edge indices of line group ``name``, in the file's order of its lines."""
        if name not in self.group_names:
            raise ValueError(f"line group {name!r} is not in the mesh; groups: {self.group_names}")
        return self._group_edge_index[name]

    def junction_edges(self) -> np.ndarray:
        """Edges shared by three or four cells."""
        return np.nonzero(self.edge_n_cells >= 3)[0]

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_arrays(cls, points, cells, aperture, *, groups: dict | None = None, mid_offset=None) -> "GapMesh":
        """Build and check a gap mesh from plain arrays.

        Parameters
        ----------
        points : (n, 3) float [m]
        cells : (k, 3) or (k, 4) int, or a list of such arrays
            Triangles and/or quads (node indices; a quad's nodes in order around it).
        aperture : (k,) float [m]
            Local aperture of each cell, in the order of ``cells``; finite and > 0.
        groups : dict of str -> (m, 2) int, optional
            Line groups: node pairs that must be edges of the cells. ``junction``
            lines must be edges shared by 3 or 4 cells; every other group's
            lines must be boundary edges (one cell).
        mid_offset : (k,) float [m], optional
        """
        pts = np.ascontiguousarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"points must be a finite (n, 3) array, got shape {pts.shape}")
        blocks = cells if isinstance(cells, (list, tuple)) else [cells]
        padded = []
        for blk in blocks:
            blk = np.asarray(blk, dtype=np.int64)
            if blk.ndim != 2 or blk.shape[1] not in (3, 4):
                raise ValueError(f"cells must be (k, 3) triangles or (k, 4) quads, got shape {blk.shape}")
            if blk.shape[1] == 3:
                blk = np.column_stack([blk, np.full(len(blk), -1)])
            padded.append(blk)
        cl = np.concatenate(padded) if padded else np.zeros((0, 4), np.int64)
        k = len(cl)
        if k == 0:
            raise ValueError("the mesh has no surface cells (triangles or quads)")
        used = cl[cl >= 0]
        if used.min() < 0 or used.max() >= len(pts):
            raise ValueError(f"cell node indices must lie in [0, {len(pts) - 1}]")
        b = np.asarray(aperture, dtype=np.float64).ravel()
        if b.shape != (k,):
            raise ValueError(f"aperture must have one value per cell ({k}), got {b.shape}")
        bad = ~(np.isfinite(b) & (b > 0))
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            nodes = cl[i][cl[i] >= 0]
            raise ValueError(f"aperture of cell {i} {_where(pts, nodes)} is {float(b[i])!r} m; apertures must be "
                             f"finite and > 0 ({int(bad.sum())} cells fail)")
        mo = np.zeros(k) if mid_offset is None else np.asarray(mid_offset, dtype=np.float64).ravel()
        if mo.shape != (k,):
            raise ValueError(f"mid_offset must have one value per cell ({k}), got {mo.shape}")

        # cell geometry: fan of triangles from the first node
        ntri = np.where(cl[:, 3] >= 0, 2, 1)
        p0, p1, p2 = pts[cl[:, 0]], pts[cl[:, 1]], pts[cl[:, 2]]
        c1 = np.cross(p1 - p0, p2 - p0)
        a1 = 0.5 * np.linalg.norm(c1, axis=1)
        cen = a1[:, None] * (p0 + p1 + p2) / 3.0
        nrm = c1.copy()
        area = a1.copy()
        quad = ntri == 2
        if quad.any():
            p3 = pts[cl[quad, 3]]
            c2 = np.cross(p2[quad] - p0[quad], p3 - p0[quad])
            a2 = 0.5 * np.linalg.norm(c2, axis=1)
            cen[quad] += a2[:, None] * (p0[quad] + p2[quad] + p3) / 3.0
            nrm[quad] += c2
            area[quad] += a2
        if np.any(area <= 0):
            i = int(np.nonzero(area <= 0)[0][0])
            raise ValueError(f"cell {i} {_where(pts, cl[i][cl[i] >= 0])} has zero area")
        cen /= area[:, None]
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]

        # half-faces: (cell, local edge)
        nn = np.where(quad, 4, 3)
        fc, fa, fb = [], [], []
        for j in range(4):
            has = j < nn
            a = cl[has, j]
            nxt = np.where(quad[has], (j + 1) % 4, (j + 1) % 3)
            bnode = cl[np.nonzero(has)[0], nxt]
            fc.append(np.nonzero(has)[0])
            fa.append(a)
            fb.append(bnode)
        face_cell = np.concatenate(fc)
        ea, eb = np.concatenate(fa), np.concatenate(fb)
        pair = np.sort(np.column_stack([ea, eb]), axis=1)
        edge_nodes, face_edge = np.unique(pair, axis=0, return_inverse=True)
        face_edge = face_edge.ravel()
        edge_n = np.bincount(face_edge, minlength=len(edge_nodes))
        if edge_n.max() > 4:
            e = int(np.argmax(edge_n))
            raise ValueError(f"edge {edge_nodes[e].tolist()} {_where(pts, edge_nodes[e])} is shared by "
                             f"{edge_n[e]} cells; at most 4 (a crossing junction) are allowed")
        pe0, pe1 = pts[edge_nodes[:, 0]], pts[edge_nodes[:, 1]]
        edge_mid = 0.5 * (pe0 + pe1)
        edge_len = np.linalg.norm(pe1 - pe0, axis=1)
        tangent = (pts[eb] - pts[ea])
        fn = np.cross(tangent, nrm[face_cell])
        fn /= np.linalg.norm(fn, axis=1)[:, None]
        d = np.einsum("ij,ij->i", edge_mid[face_edge] - cen[face_cell], fn)
        flip = d < 0  # cell nodes ordered clockwise about its normal: flip the face normal
        fn[flip] *= -1
        d = np.abs(d)
        if np.any(d <= 0):
            f = int(np.argmin(d))
            raise ValueError(f"cell {face_cell[f]} {_where(pts, edge_nodes[face_edge[f]])} is degenerate: "
                             "its centre lies on an edge")

        # line groups
        groups = {str(g): np.asarray(v, dtype=np.int64).reshape(-1, 2) for g, v in (groups or {}).items()}
        names = tuple(groups)
        edge_group = np.full(len(edge_nodes), -1, np.int64)
        key = edge_nodes[:, 0] * len(pts) + edge_nodes[:, 1]
        index = {}
        for g, name in enumerate(names):
            lines = np.sort(groups[name], axis=1)
            if len(lines) == 0:
                index[name] = np.zeros(0, np.int64)
                continue
            lk = lines[:, 0] * len(pts) + lines[:, 1]
            pos = np.searchsorted(key, lk)
            pos = np.clip(pos, 0, len(key) - 1)
            missing = key[pos] != lk
            if missing.any():
                m = int(np.nonzero(missing)[0][0])
                if name == "junction":
                    raise ValueError(f"junction line {m} (nodes {lines[m].tolist()}) {_where(pts, lines[m])} is not "
                                     "an edge of any cell: the junction does not close (the arms do not share "
                                     "their nodes there)")
                raise ValueError(f"line {m} of group {name!r} (nodes {lines[m].tolist()}) "
                                 f"{_where(pts, lines[m])} is not an edge of any cell")
            n_here = edge_n[pos]
            if name == "junction":
                wrong = n_here < 3
                if wrong.any():
                    m = int(np.nonzero(wrong)[0][0])
                    raise ValueError(f"junction line {m} (nodes {lines[m].tolist()}) {_where(pts, lines[m])} is "
                                     f"shared by {n_here[m]} cell(s); a junction edge must be shared by 3 or 4: "
                                     "the junction does not close (an arm is missing or its nodes are not shared)")
            else:
                wrong = n_here != 1
                if wrong.any():
                    m = int(np.nonzero(wrong)[0][0])
                    raise ValueError(f"line {m} of group {name!r} (nodes {lines[m].tolist()}) "
                                     f"{_where(pts, lines[m])} is shared by {n_here[m]} cells; a boundary line "
                                     "must be an edge of exactly one cell")
            taken = edge_group[pos] >= 0
            if taken.any():
                m = int(np.nonzero(taken)[0][0])
                raise ValueError(f"line {m} of group {name!r} {_where(pts, lines[m])} is also in group "
                                 f"{names[edge_group[pos[m]]]!r}")
            edge_group[pos] = g
            index[name] = pos
        multi = np.nonzero(edge_n >= 3)[0]
        if "junction" in names and len(multi):
            stray = multi[edge_group[multi] != names.index("junction")]
        else:
            stray = multi if "junction" not in names else np.zeros(0, np.int64)
        if len(stray):
            e = int(stray[0])
            raise ValueError(f"edge {edge_nodes[e].tolist()} {_where(pts, edge_nodes[e])} is shared by "
                             f"{edge_n[e]} cells but is not in the 'junction' line group")
        mesh = cls(pts, cl, b, mo, groups, cen, area, nrm, edge_nodes, edge_mid, edge_len, edge_group, names,
                   face_cell.astype(np.int64), face_edge.astype(np.int64), fn, d, edge_n.astype(np.int64))
        object.__setattr__(mesh, "_group_edge_index", index)
        return mesh


def slot_mesh(x_nodes, z_nodes, aperture) -> GapMesh:
    """A planar slot in the x-z plane (y = 0): quads on the grid ``x_nodes`` x ``z_nodes`` [m].

    ``aperture``: a number or a (nz - 1, nx - 1) array [m] (rows along z).
    Line groups ``inlet`` (x = x_nodes[0]) and ``outlet_main`` (x = x_nodes[-1]),
    lines ordered by z; cells row-major (z rows, x columns). For validation cases.
    """
    x = np.asarray(x_nodes, dtype=np.float64)
    z = np.asarray(z_nodes, dtype=np.float64)
    if x.ndim != 1 or z.ndim != 1 or len(x) < 2 or len(z) < 2 or np.any(np.diff(x) <= 0) or np.any(np.diff(z) <= 0):
        raise ValueError("x_nodes and z_nodes must be increasing 1-D arrays of at least 2 nodes [m]")
    nx, nz = len(x) - 1, len(z) - 1
    xx, zz = np.meshgrid(x, z)
    pts = np.column_stack([xx.ravel(), np.zeros(xx.size), zz.ravel()])
    j, i = np.mgrid[0:nz, 0:nx]
    a = (j * (nx + 1) + i).ravel()
    quads = np.stack([a, a + 1, a + nx + 2, a + nx + 1], axis=1)
    idx = np.arange(len(pts)).reshape(nz + 1, nx + 1)
    groups = {"inlet": np.column_stack([idx[:-1, 0], idx[1:, 0]]),
              "outlet_main": np.column_stack([idx[:-1, -1], idx[1:, -1]])}
    b = np.broadcast_to(np.asarray(aperture, dtype=np.float64), (nz, nx)).ravel()
    return GapMesh.from_arrays(pts, quads, b, groups=groups)


def read_gap_mesh(path) -> GapMesh:
    """Read a mid-surface network (``.msh`` or ``.vtu``) with meshio.

    Cells: every ``triangle`` and ``quad`` block; cell data ``aperture``
    (required) and ``mid_offset`` (optional). Line groups: for ``.msh``, the
    physical curves (``gmsh:physical`` tags named in the field data); for
    ``.vtu``, the ``line_group`` cell data of the ``line`` blocks, an index into
    :data:`LINE_GROUPS`.
    """
    import meshio
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mid-surface mesh {str(path)!r} does not exist")
    m = meshio.read(path)
    surf = [k for k, c in enumerate(m.cells) if c.type in ("triangle", "quad")]
    if not surf:
        raise ValueError(f"{path}: no triangle or quad cells (types: {sorted({c.type for c in m.cells})})")
    if "aperture" not in m.cell_data:
        raise ValueError(f"{path}: no cell data 'aperture' (cell data: {sorted(m.cell_data)}); a mid-surface "
                         "mesh needs the local aperture of every cell")
    aperture = np.concatenate([np.asarray(m.cell_data["aperture"][k], dtype=np.float64).ravel() for k in surf])
    mid = None
    if "mid_offset" in m.cell_data:
        mid = np.concatenate([np.asarray(m.cell_data["mid_offset"][k], dtype=np.float64).ravel() for k in surf])
    groups: dict = {}
    lines = [k for k, c in enumerate(m.cells) if c.type == "line"]
    if "gmsh:physical" in m.cell_data:
        tag_name = {int(v[0]): name for name, v in m.field_data.items() if int(v[1]) == 1}
        for k in lines:
            tags = np.asarray(m.cell_data["gmsh:physical"][k]).ravel()
            for t in np.unique(tags):
                name = tag_name.get(int(t), f"physical_{int(t)}")
                groups.setdefault(name, []).append(m.cells[k].data[tags == t])
    elif "line_group" in m.cell_data:
        for k in lines:
            g = np.asarray(m.cell_data["line_group"][k]).ravel().astype(int)
            for t in np.unique(g):
                if not (0 <= t < len(LINE_GROUPS)):
                    raise ValueError(f"{path}: line_group {t} must lie in [0, {len(LINE_GROUPS) - 1}]")
                groups.setdefault(LINE_GROUPS[t], []).append(m.cells[k].data[g == t])
    groups = {k: np.concatenate(v) for k, v in groups.items()}
    try:
        return GapMesh.from_arrays(m.points, [m.cells[k].data for k in surf], aperture, groups=groups, mid_offset=mid)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
