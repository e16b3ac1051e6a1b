"""Finite-volume mesh: face-based arrays built from cells of any type.

A :class:`FVMesh` holds what a cell-centred collocated solver needs: unique
faces with an owner and (for internal faces) a neighbour, face area vectors
pointing out of the owner, face centroids, cell volumes and centroids, and the
boundary faces grouped into named patches. Faces are ordered internal first,
then one contiguous block per patch (as in OpenFOAM).

Cells come from a gmsh ``.msh`` (:func:`read_fv_mesh`, through meshio) or from
plain arrays (:meth:`FVMesh.from_cells`). Supported cell types and their node
order are gmsh's (= meshio's): ``tetra``, ``pyramid``, ``wedge`` (prism),
``hexahedron``. Boundary faces take their patch from the physical group of the
boundary triangle or quad with the same nodes.

Patch kinds follow the names roughfrac writes: ``inlet*`` (velocity or pressure
inlet), ``outlet*`` (pressure outlet), ``wall*`` (no-slip wall), ``symmetry*``
(slip plane: zero normal velocity, zero shear).

Geometry (standard polyhedral FV, e.g. Moukalled, Mangani & Darwish 2016,
*The Finite Volume Method in CFD*, ch. 6): a face is a fan of triangles about
its node mean, its area vector the sum of the triangle area vectors and its
centroid their area-weighted centroid; a cell is a set of pyramids from its node
mean to its faces, its volume ``V = sum_f S_f . (x_f - x_0) / 3`` and centroid
the volume-weighted pyramid centroid ``x_0 + 3/4 (x_f - x_0)``. Face orientation
comes from the element's node order, so an inverted element (mirrored node
order) shows as a non-positive volume and is rejected.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

__all__ = ["FVMesh", "MeshQuality", "read_fv_mesh", "patch_kind", "CELL_FACES"]

# Outward faces of each gmsh cell type for a positively oriented element (node order as gmsh).
CELL_FACES = {
    "tetra": ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)),
    "pyramid": ((0, 3, 2, 1), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)),
    "wedge": ((0, 2, 1), (3, 4, 5), (0, 1, 4, 3), (1, 2, 5, 4), (2, 0, 3, 5)),
    "hexahedron": ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)),
}
_N_NODES = {"tetra": 4, "pyramid": 5, "wedge": 6, "hexahedron": 8}
_FACE_TYPES = {"triangle": 3, "quad": 4}
_KINDS = ("inlet", "outlet", "wall", "symmetry")


def patch_kind(name: str) -> str:
    """The boundary-condition kind a patch name implies: ``inlet``, ``outlet``, ``wall`` or ``symmetry``."""
    for kind in _KINDS:
        if name.startswith(kind):
            return kind
    raise ValueError(f"patch name {name!r} must start with one of {_KINDS}")


def _cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def _face_geometry(nodes: np.ndarray, points: np.ndarray):
    """Area vectors (n, 3) [m²] and centroids (n, 3) [m] of faces ``nodes`` (n, 4); a triangle repeats its last node."""
    from ._kernels import face_geometry

    area = np.empty((len(nodes), 3))
    centroid = np.empty((len(nodes), 3))
    face_geometry(np.ascontiguousarray(nodes, dtype=np.int64), points, area, centroid)
    return area, centroid


def _corner_jacobian(ctype: str, points: np.ndarray, conn: np.ndarray) -> np.ndarray:
    """(n,) determinant of the three edges at node 0 (positive for a valid gmsh element)."""
    a, b, c = {"tetra": (1, 2, 3), "pyramid": (1, 3, 4), "wedge": (1, 2, 3), "hexahedron": (1, 3, 4)}[ctype]
    p0 = points[conn[:, 0]]
    e1, e2, e3 = points[conn[:, a]] - p0, points[conn[:, b]] - p0, points[conn[:, c]] - p0
    return np.einsum("ij,ij->i", _cross(e1, e2), e3)


@dataclass(frozen=True)
class MeshQuality:
    """What :meth:`FVMesh.quality` finds.

    Attributes
    ----------
    n_cells, n_faces, n_internal_faces : int
    cell_counts : dict of str to int
        Cells by type.
    volume : float
        Total volume [m³].
    min_volume, max_volume : float
        Smallest and largest cell volume [m³].
    max_nonorthogonality, mean_nonorthogonality : float
        Angle between the face normal and the owner-to-neighbour vector over
        internal faces [deg].
    max_skewness : float
        Distance from the face centroid to the owner-neighbour line, divided by
        the owner-neighbour distance (internal faces) [-].
    max_aspect_ratio : float
        Largest ``max_f |S_f| / min_f |S_f|`` over cells [-].
    patches : dict of str to tuple
        ``(kind, n_faces, area [m²])`` per patch.
    closed : float
        ``max |sum_f S_f| / sum_f |S_f|`` over cells: 0 for closed cells [-].
    """

    n_cells: int
    n_faces: int
    n_internal_faces: int
    cell_counts: dict
    volume: float
    min_volume: float
    max_volume: float
    max_nonorthogonality: float
    mean_nonorthogonality: float
    max_skewness: float
    max_aspect_ratio: float
    patches: dict
    closed: float

    def report(self) -> str:
        """A few lines for a log or a report."""
        types = ", ".join(f"{n} {t}" for t, n in self.cell_counts.items())
        lines = [
            f"cells {self.n_cells} ({types}); faces {self.n_faces} ({self.n_internal_faces} internal)",
            f"volume {self.volume:.6g} m3; cell volume {self.min_volume:.3g} .. {self.max_volume:.3g} m3",
            f"non-orthogonality max {self.max_nonorthogonality:.2f} deg, mean {self.mean_nonorthogonality:.2f} deg;"
            f" skewness max {self.max_skewness:.3f}; aspect ratio max {self.max_aspect_ratio:.2f};"
            f" closure {self.closed:.2e}",
        ]
        for name, (kind, n, area) in self.patches.items():
            lines.append(f"  patch {name:18s} {kind:8s} {n:8d} faces  area {area:.6g} m2")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class FVMesh:
    """Face-based finite-volume mesh (build with :meth:`from_cells` or :func:`read_fv_mesh`).

    Attributes
    ----------
    points : (n_points, 3) float64 [m]
    cell_blocks : tuple of (str, (n, k) int64)
        The cells by type, in cell order (cell ``i`` of the mesh is row ``i``
        of the concatenated blocks); kept for VTK output.
    owner : (n_faces,) int64
        Cell on the side the area vector points away from.
    neighbour : (n_internal_faces,) int64
        Cell on the other side of each internal face (faces ``0 .. n_internal_faces-1``).
    face_area : (n_faces, 3) float64 [m²]
        Area vectors, out of the owner.
    face_centre : (n_faces, 3) float64 [m]
    face_nodes : (n_faces, 4) int64
        Node indices in the order of the owner's outward face; -1 pads triangles.
    cell_volume : (n_cells,) float64 [m³]
    cell_centre : (n_cells, 3) float64 [m]
    patch_names : tuple of str
    patch_start : (n_patches + 1,) int64
        Faces of patch ``k`` are ``patch_start[k] .. patch_start[k+1]-1``.
    """

    points: np.ndarray
    cell_blocks: tuple
    owner: np.ndarray
    neighbour: np.ndarray
    face_area: np.ndarray
    face_centre: np.ndarray
    face_nodes: np.ndarray
    cell_volume: np.ndarray
    cell_centre: np.ndarray
    patch_names: tuple
    patch_start: np.ndarray

    # ---------------------------------------------------------------- sizes and patches
    @property
    def n_cells(self) -> int:
        return int(len(self.cell_volume))

    @property
    def n_faces(self) -> int:
        return int(len(self.owner))

    @property
    def n_internal_faces(self) -> int:
        return int(len(self.neighbour))

    def patch_faces(self, name: str) -> slice:
        """Face indices of patch ``name`` (a slice)."""
        if name not in self.patch_names:
            raise ValueError(f"patch {name!r} not in the mesh; patches are {list(self.patch_names)}")
        k = self.patch_names.index(name)
        return slice(int(self.patch_start[k]), int(self.patch_start[k + 1]))

    def patches_of_kind(self, kind: str) -> tuple:
        """Names of the patches of one kind (``inlet``, ``outlet``, ``wall``, ``symmetry``)."""
        return tuple(n for n in self.patch_names if patch_kind(n) == kind)

    @cached_property
    def face_patch(self) -> np.ndarray:
        """(n_faces,) int64: patch index of each boundary face, -1 for internal faces."""
        out = np.full(self.n_faces, -1, dtype=np.int64)
        for k in range(len(self.patch_names)):
            out[self.patch_start[k]:self.patch_start[k + 1]] = k
        return out

    # ---------------------------------------------------------------- derived geometry
    @cached_property
    def face_mag(self) -> np.ndarray:
        """(n_faces,) |S_f| [m²]."""
        return np.sqrt(np.einsum("ij,ij->i", self.face_area, self.face_area))

    @cached_property
    def delta(self) -> np.ndarray:
        """(n_faces, 3) [m]: neighbour minus owner centroid (internal), face minus owner centroid (boundary)."""
        d = self.face_centre - self.cell_centre[self.owner]
        ni = self.n_internal_faces
        d[:ni] = self.cell_centre[self.neighbour] - self.cell_centre[self.owner[:ni]]
        return d

    @cached_property
    def weight(self) -> np.ndarray:
        """(n_internal_faces,) linear interpolation weight of the owner: ``phi_f = w phi_P + (1 - w) phi_N``."""
        ni = self.n_internal_faces
        s = self.face_area[:ni]
        dn = np.einsum("ij,ij->i", s, self.cell_centre[self.neighbour] - self.face_centre[:ni])
        dp = np.einsum("ij,ij->i", s, self.face_centre[:ni] - self.cell_centre[self.owner[:ni]])
        tot = dn + dp
        return np.where(tot > 0, dn / np.where(tot > 0, tot, 1.0), 0.5)

    @cached_property
    def interpolation_matrix(self):
        """(n_internal_faces, n_cells) sparse: ``phi_f = w phi_P + (1 - w) phi_N`` (see :attr:`weight`)."""
        import scipy.sparse as sp

        ni = self.n_internal_faces
        f = np.arange(ni)
        return sp.csr_matrix((np.concatenate([self.weight, 1.0 - self.weight]),
                              (np.concatenate([f, f]), np.concatenate([self.owner[:ni], self.neighbour]))),
                             shape=(ni, self.n_cells))

    @cached_property
    def nonorthogonality(self) -> np.ndarray:
        """(n_faces,) angle between ``S_f`` and :attr:`delta` [deg]."""
        d = self.delta
        cos = np.einsum("ij,ij->i", d, self.face_area) / (self.face_mag * np.sqrt(np.einsum("ij,ij->i", d, d)))
        return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    @cached_property
    def wall_distance(self) -> np.ndarray:
        """(n_faces - n_internal_faces,) normal distance from the owner centroid to each boundary face [m]."""
        ni = self.n_internal_faces
        n = self.face_area[ni:] / self.face_mag[ni:, None]
        return np.einsum("ij,ij->i", self.delta[ni:], n)

    @cached_property
    def cell_faces(self):
        """Cell-to-face incidence as CSR: ``(start (n_cells+1,), faces, sign)``; sign +1 where the cell owns the face."""
        ni = self.n_internal_faces
        cells = np.concatenate([self.owner, self.neighbour])
        faces = np.concatenate([np.arange(self.n_faces), np.arange(ni)])
        sign = np.concatenate([np.ones(self.n_faces), -np.ones(ni)])
        order = np.argsort(cells, kind="stable")
        start = np.zeros(self.n_cells + 1, dtype=np.int64)
        np.cumsum(np.bincount(cells, minlength=self.n_cells), out=start[1:])
        return start, faces[order], sign[order]

    def warn_small_cells(self, particle_volume: float) -> int:
        """Count the cells smaller than one particle ``particle_volume`` [m³]; warn (UserWarning) if any.

        Unresolved coupling spreads a grain's volume and force over several cells (a smoothing
        kernel), so small cells are allowed, but their count is worth knowing.
        """
        v = float(particle_volume)
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"particle_volume = {particle_volume!r} must be a finite number > 0")
        n_small = int(np.count_nonzero(self.cell_volume < v))
        if n_small:
            import warnings

            warnings.warn(f"{n_small} of {self.n_cells} cells are smaller than a particle ({v:.3g} m3; smallest "
                          f"cell {self.cell_volume.min():.3g} m3): the coupling must spread particles over "
                          "several cells", UserWarning, stacklevel=2)
        return n_small

    def cell_type_counts(self) -> dict:
        return {t: int(len(c)) for t, c in self.cell_blocks}

    def quality(self) -> MeshQuality:
        """Mesh-quality report (:class:`MeshQuality`)."""
        ni = self.n_internal_faces
        non = self.nonorthogonality[:ni]
        d = self.delta[:ni]
        dd = np.einsum("ij,ij->i", d, d)
        xo = self.cell_centre[self.owner[:ni]]
        t = np.einsum("ij,ij->i", self.face_centre[:ni] - xo, d) / np.where(dd > 0, dd, 1.0)
        off = self.face_centre[:ni] - (xo + t[:, None] * d)
        skew = np.sqrt(np.einsum("ij,ij->i", off, off) / np.where(dd > 0, dd, 1.0))
        start, faces, sign = self.cell_faces
        mag = self.face_mag[faces]
        cell_of = np.repeat(np.arange(self.n_cells), np.diff(start))
        fmax = np.full(self.n_cells, 0.0)
        fmin = np.full(self.n_cells, np.inf)
        np.maximum.at(fmax, cell_of, mag)
        np.minimum.at(fmin, cell_of, mag)
        net = np.zeros((self.n_cells, 3))
        for k in range(3):
            net[:, k] = np.bincount(cell_of, sign * self.face_area[faces, k], minlength=self.n_cells)
        tot = np.bincount(cell_of, mag, minlength=self.n_cells)
        patches = {}
        for k, name in enumerate(self.patch_names):
            sl = self.patch_faces(name)
            patches[name] = (patch_kind(name), sl.stop - sl.start, float(self.face_mag[sl].sum()))
        return MeshQuality(
            self.n_cells, self.n_faces, ni, self.cell_type_counts(), float(self.cell_volume.sum()),
            float(self.cell_volume.min()), float(self.cell_volume.max()),
            float(non.max()) if ni else 0.0, float(non.mean()) if ni else 0.0,
            float(skew.max()) if ni else 0.0, float((fmax / fmin).max()),
            patches, float((np.sqrt((net**2).sum(axis=1)) / tot).max()),
        )

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_cells(cls, points, cells, boundary, patch_names, *, require_inlet_outlet: bool = True) -> "FVMesh":
        """Build the face-based mesh.

        Parameters
        ----------
        points : (n_points, 3) float64 [m]
        cells : sequence of (str, (n, k) int)
            Volume cells by gmsh/meshio type (``tetra``, ``pyramid``, ``wedge``, ``hexahedron``).
        boundary : sequence of (str, (n, k) int, (n,) int)
            Boundary faces (``triangle`` or ``quad``) and the patch index of each.
        patch_names : sequence of str
            Name of patch ``k``; names start with ``inlet``, ``outlet``, ``wall`` or ``symmetry``.
        require_inlet_outlet : bool
            Raise unless at least one inlet and one outlet patch have faces.

        Raises
        ------
        ValueError
            Unknown cell type, inverted or degenerate cells, a face shared by
            more than two cells, boundary faces in no patch, a missing inlet or outlet.
        """
        points = np.ascontiguousarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {points.shape}")
        patch_names = tuple(str(n) for n in patch_names)
        for name in patch_names:
            patch_kind(name)
        blocks, inc_cell, inc_nodes = [], [], []
        offset = 0
        for ctype, conn in cells:
            if ctype not in CELL_FACES:
                raise ValueError(f"cell type {ctype!r} not supported; supported are {list(CELL_FACES)}")
            conn = np.asarray(conn, dtype=np.int64)
            if conn.ndim != 2 or conn.shape[1] != _N_NODES[ctype]:
                raise ValueError(f"{ctype} cells must have shape (n, {_N_NODES[ctype]}), got {conn.shape}")
            if len(conn) == 0:
                continue
            if conn.min() < 0 or conn.max() >= len(points):
                raise ValueError(f"{ctype} cells index points outside 0..{len(points) - 1}")
            blocks.append((ctype, conn))
            ids = offset + np.arange(len(conn))
            for lf in CELL_FACES[ctype]:
                nodes = conn[:, list(lf) + ([lf[-1]] if len(lf) == 3 else [])]
                inc_cell.append(ids)
                inc_nodes.append(nodes)
            offset += len(conn)
        n_cells = offset
        if n_cells == 0:
            raise ValueError("the mesh has no volume cells")
        inc_cell = np.concatenate(inc_cell)
        inc_nodes = np.concatenate(inc_nodes)
        # geometry of every (cell, face) incidence in its own orientation
        x0 = np.zeros((n_cells, 3))
        start = 0
        for ctype, conn in blocks:
            x0[start:start + len(conn)] = points[conn].mean(axis=1)
            jac = _corner_jacobian(ctype, points, conn)
            bad = np.nonzero(~(jac > 0))[0]
            if len(bad):
                raise ValueError(f"{len(bad)} inverted or degenerate {ctype} cell(s) (corner Jacobian <= 0), first "
                                 f"cell {int(start + bad[0])}; cells must have positive volume in gmsh node order")
            start += len(conn)
        # unique faces: sorted node keys, -1 padding for triangles
        key = np.sort(inc_nodes, axis=1)
        tri = inc_nodes[:, 3] == inc_nodes[:, 2]
        key[tri] = np.sort(np.column_stack([np.full(tri.sum(), -1), inc_nodes[tri, :3]]), axis=1)
        order = np.lexsort((inc_cell, key[:, 3], key[:, 2], key[:, 1], key[:, 0]))
        ks = key[order]
        new = np.ones(len(ks), dtype=bool)
        new[1:] = np.any(ks[1:] != ks[:-1], axis=1)
        group_start = np.nonzero(new)[0]
        size = np.diff(np.append(group_start, len(ks)))
        if np.any(size > 2):
            g = int(np.nonzero(size > 2)[0][0])
            raise ValueError(f"{int((size > 2).sum())} face(s) shared by more than two cells "
                             f"(first: nodes {ks[group_start[g]].tolist()}); the mesh is not conforming")
        first = order[group_start]
        internal = size == 2
        own_int = first[internal]
        nei_int = order[group_start[internal] + 1]
        own_bnd = first[~internal]
        # boundary patches from the boundary elements
        bkeys, bpatch = [], []
        for ftype, conn, patch in boundary:
            if ftype not in _FACE_TYPES:
                raise ValueError(f"boundary face type {ftype!r} not supported; use 'triangle' or 'quad'")
            conn = np.asarray(conn, dtype=np.int64)
            if len(conn) == 0:
                continue
            patch = np.broadcast_to(np.asarray(patch, dtype=np.int64), (len(conn),))
            if patch.min() < 0 or patch.max() >= len(patch_names):
                raise ValueError(f"boundary patch index outside 0..{len(patch_names) - 1}")
            k = np.full((len(conn), 4), -1, dtype=np.int64)
            k[:, 4 - conn.shape[1]:] = conn
            bkeys.append(np.sort(k, axis=1))
            bpatch.append(patch)
        bface_key = key[own_bnd]
        if bkeys:
            bkeys = np.concatenate(bkeys)
            bpatch = np.concatenate(bpatch)
            bo = np.lexsort(bkeys.T[::-1])
            bkeys, bpatch = bkeys[bo], bpatch[bo]
            rec = np.dtype([(f"k{i}", np.int64) for i in range(4)])
            sorted_rec = np.ascontiguousarray(bkeys).view(rec).ravel()
            query = np.ascontiguousarray(bface_key).view(rec).ravel()
            pos = np.searchsorted(sorted_rec, query)
            pos = np.minimum(pos, len(sorted_rec) - 1)
            found = sorted_rec[pos] == query
            face_patch = np.where(found, bpatch[pos], -1)
        else:
            face_patch = np.full(len(own_bnd), -1, dtype=np.int64)
        if np.any(face_patch < 0):
            miss = int((face_patch < 0).sum())
            raise ValueError(f"{miss} of {len(own_bnd)} boundary face(s) belong to no physical group / patch "
                             f"(first at {points[inc_nodes[own_bnd[face_patch < 0][0]]].mean(axis=0).tolist()} m)")
        porder = np.argsort(face_patch, kind="stable")
        own_bnd = own_bnd[porder]
        face_patch = face_patch[porder]
        patch_start = np.searchsorted(face_patch, np.arange(len(patch_names) + 1)).astype(np.int64) + len(own_int)
        counts = np.diff(patch_start)
        if require_inlet_outlet:
            for kind in ("inlet", "outlet"):
                if not any(counts[k] > 0 for k, n in enumerate(patch_names) if patch_kind(n) == kind):
                    raise ValueError(f"the mesh has no {kind} patch with faces (patches: "
                                     f"{dict(zip(patch_names, counts.tolist()))}); name a physical group "
                                     f"{kind}* in the .msh")
        inc = np.concatenate([own_int, own_bnd])
        # geometry of the unique faces in the owner's (outward) orientation; cells from signed sums
        face_area, face_centre = _face_geometry(inc_nodes[inc], points)
        owner = inc_cell[inc].astype(np.int64)
        neighbour = inc_cell[nei_int].astype(np.int64)
        ni = len(own_int)
        r_own = face_centre - x0[owner]
        r_nei = face_centre[:ni] - x0[neighbour]
        pyr_own = np.einsum("ij,ij->i", face_area, r_own) / 3.0
        pyr_nei = -np.einsum("ij,ij->i", face_area[:ni], r_nei) / 3.0
        volume = np.bincount(owner, pyr_own, minlength=n_cells) + np.bincount(neighbour, pyr_nei, minlength=n_cells)
        bad = np.nonzero(~(volume > 0))[0]
        if len(bad):
            raise ValueError(f"{len(bad)} inverted or degenerate cell(s) (volume <= 0), first cell {int(bad[0])} "
                             f"with volume {volume[bad[0]]:.3e} m3; cells must have positive volume in gmsh node order")
        centre = np.zeros((n_cells, 3))
        for k in range(3):
            centre[:, k] = (np.bincount(owner, pyr_own * (x0[owner, k] + 0.75 * r_own[:, k]), minlength=n_cells)
                            + np.bincount(neighbour, pyr_nei * (x0[neighbour, k] + 0.75 * r_nei[:, k]),
                                          minlength=n_cells)) / volume
        nodes = inc_nodes[inc].copy()
        tri = nodes[:, 3] == nodes[:, 2]
        nodes[tri, 3] = -1
        return cls(
            points=points, cell_blocks=tuple(blocks), owner=owner, neighbour=neighbour,
            face_area=face_area, face_centre=face_centre, face_nodes=nodes,
            cell_volume=volume, cell_centre=centre, patch_names=patch_names, patch_start=patch_start,
        )


def read_fv_mesh(path, *, require_inlet_outlet: bool = True) -> FVMesh:
    """Read a gmsh ``.msh`` with meshio and build the :class:`FVMesh`.

    Volume cells are every tetra/pyramid/wedge/hexahedron block; boundary
    patches are the named physical groups of dimension 2 (``field_data``).

    Raises
    ------
    ValueError
        Not a ``.msh`` path, higher-order or unsupported cells, no physical
        surface groups, and everything :meth:`FVMesh.from_cells` rejects.
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() != ".msh":
        raise ValueError(f"mesh path {str(path)!r} must end in .msh")
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {path} not found")
    data = meshio.read(path, file_format="gmsh")
    physical = data.cell_data.get("gmsh:physical")
    if physical is None:
        raise ValueError(f"{path}: no physical groups (gmsh:physical); boundary patches need named physical surfaces")
    surface_groups = {int(v[0]): name for name, v in data.field_data.items() if int(v[1]) == 2}
    if not surface_groups:
        raise ValueError(f"{path}: no named physical surface groups; need inlet*, outlet*, wall* groups")
    names = tuple(sorted(surface_groups.values(), key=lambda n: [k for k, v in surface_groups.items() if v == n][0]))
    index = {tag: names.index(name) for tag, name in surface_groups.items()}
    cells, boundary = [], []
    for block, tags in zip(data.cells, physical):
        tags = np.asarray(tags, dtype=np.int64)
        if block.type in CELL_FACES:
            cells.append((block.type, block.data))
        elif block.type in _FACE_TYPES:
            keep = np.isin(tags, list(index))
            patch = np.array([index[t] for t in tags[keep]], dtype=np.int64)
            boundary.append((block.type, np.asarray(block.data)[keep], patch))
        elif block.type.rstrip("0123456789") in ("tetra", "hexahedron", "wedge", "pyramid"):
            raise ValueError(f"{path}: higher-order cells {block.type!r} are not supported; mesh with order 1")
    return FVMesh.from_cells(data.points, cells, boundary, names, require_inlet_outlet=require_inlet_outlet)
