"""Triangle-mesh walls: the rough fracture walls themselves (from STL/.msh files or arrays).

A grain touches a mesh through the faces, edges and vertices of the triangles
near it, each counted once (``_mesh_kernels`` says how); both sides of a
triangle repel. The mesh is static; planar walls (``PlaneWalls``) may move.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TriangleWalls"]


@dataclass(frozen=True)
class TriangleWalls:
    """A static triangle mesh that grains collide with.

    Parameters
    ----------
    vertices : (n_vertices, 3) float64 [m]
    faces : (n_faces, 3) int64
        Vertex indices of each triangle; every triangle must have a non-zero area.

    Attributes built from them: ``tri_edges`` (n_faces, 3) edge ids of the edges
    AB, BC, CA; ``edge_vertices`` (n_edges, 2).
    """

    vertices: np.ndarray
    faces: np.ndarray

    def __post_init__(self):
        v = np.ascontiguousarray(self.vertices, dtype=np.float64)
        f = np.ascontiguousarray(self.faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
            raise ValueError(f"vertices must be (n >= 3, 3), got shape {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
            raise ValueError(f"faces must be (n >= 1, 3), got shape {f.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("vertices contain NaN or infinite values")
        if f.min() < 0 or f.max() >= v.shape[0]:
            raise ValueError(f"face indices must lie in [0, {v.shape[0] - 1}], got [{f.min()}, {f.max()}]")
        area2 = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
        scale = float(np.ptp(v, axis=0).max())
        bad = np.nonzero(area2 <= 1e-12 * scale * scale)[0]
        if bad.size:
            raise ValueError(f"triangle {int(bad[0])} (of {f.shape[0]}) has zero area: {bad.size} degenerate "
                             "triangles; remove them")
        edges = np.sort(np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
        edge_v, inverse = np.unique(edges, axis=0, return_inverse=True)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "tri_edges", np.ascontiguousarray(inverse.reshape(-1, 3), dtype=np.int64))
        object.__setattr__(self, "edge_vertices", np.ascontiguousarray(edge_v, dtype=np.int64))
        normal = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        object.__setattr__(self, "face_points", np.ascontiguousarray(v[f[:, 0]]))
        object.__setattr__(self, "face_normals", np.ascontiguousarray(normal / area2[:, None]))

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    @classmethod
    def from_file(cls, path) -> "TriangleWalls":
        """Triangles of an STL, gmsh ``.msh``, OBJ, ... file (meshio); other cell types are ignored."""
        import meshio

        mesh = meshio.read(path)
        tris = [c.data for c in mesh.cells if c.type == "triangle"]
        if not tris:
            raise ValueError(f"{path}: no triangles in the file (cell types: {[c.type for c in mesh.cells]})")
        return cls(mesh.points[:, :3], np.concatenate(tris))

    @classmethod
    def merge(cls, meshes) -> "TriangleWalls":
        """One mesh from several (vertices are not welded between them)."""
        meshes = list(meshes)
        if not meshes:
            raise ValueError("merge needs at least one mesh")
        offsets = np.cumsum([0] + [m.vertices.shape[0] for m in meshes[:-1]])
        return cls(np.concatenate([m.vertices for m in meshes]),
                   np.concatenate([m.faces + o for m, o in zip(meshes, offsets)]))

    def contains(self, points, *, chunk: int = 64) -> np.ndarray:
        """Whether each point lies inside the closed surface (generalised winding number > 1/2).

        The winding number is the solid angle the triangles subtend at the point over 4 pi
        (Van Oosterom & Strackee 1983 for one triangle); exact for a closed, consistently
        oriented surface, whichever way it is oriented.
        """
        p = np.asarray(points, float).reshape(-1, 3)
        a = self.vertices[self.faces[:, 0]]
        b = self.vertices[self.faces[:, 1]]
        c = self.vertices[self.faces[:, 2]]
        out = np.empty(len(p), bool)
        for s in range(0, len(p), chunk):
            q = p[s:s + chunk, None, :]
            ra, rb, rc = a - q, b - q, c - q
            la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (ra, rb, rc))
            num = np.einsum("ijk,ijk->ij", ra, np.cross(rb, rc))
            den = (la * lb * lc + np.einsum("ijk,ijk->ij", ra, rb) * lc + np.einsum("ijk,ijk->ij", rb, rc) * la
                   + np.einsum("ijk,ijk->ij", rc, ra) * lb)
            w = np.sum(2.0 * np.arctan2(num, den), axis=1) / (4.0 * np.pi)
            out[s:s + chunk] = np.abs(w) > 0.5
        return out

    def check_closed(self) -> None:
        """Raise ``ValueError`` naming the open edges if the surface does not close a volume."""
        use = np.bincount(self.tri_edges.ravel(), minlength=self.edge_vertices.shape[0])
        bad = np.nonzero(use != 2)[0]
        if bad.size:
            a, b = self.vertices[self.edge_vertices[bad[0]]]
            raise ValueError(f"the walls do not close the domain: {bad.size} edges are used by {use[bad[0]]} "
                             f"triangle(s) instead of 2, e.g. the edge from {a.tolist()} to {b.tolist()} m "
                             "(close it with more walls, or give open wall patches as `mesh` only)")

    def open_edges(self) -> int:
        """Edges used by one triangle only (0 for a closed surface)."""
        return int(np.sum(np.bincount(self.tri_edges.ravel(), minlength=self.edge_vertices.shape[0]) == 1))
