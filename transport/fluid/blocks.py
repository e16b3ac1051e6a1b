"""Structured hexahedral meshes built in memory: slots, T- and X-junctions.

For validation and benchmarks without gmsh: a tensor grid of hexahedra, an
optional mask that keeps part of it (a junction of slots is a masked grid), and
a labelling function that names each boundary face's patch.
"""

from __future__ import annotations

import numpy as np

from .mesh import FVMesh

__all__ = ["hex_grid_mesh", "slot_mesh", "junction_mesh"]

# hexahedron faces (CELL_FACES order) and the outward direction of each: -z, +z, -y, +x, +y, -x
_DIRS = ((2, -1), (2, 1), (1, -1), (0, 1), (1, 1), (0, -1))


def hex_grid_mesh(x, y, z, label, *, keep=None, require_inlet_outlet: bool = True) -> FVMesh:
    """Hexahedra on the tensor grid of node coordinates ``x``, ``y``, ``z``.

    Parameters
    ----------
    x, y, z : (nx+1,), (ny+1,), (nz+1,) float64 [m]
        Increasing node coordinates.
    label : callable
        ``label(centre (m, 3), normal (m, 3)) -> (m,) str``: the patch name of
        each boundary face (``normal`` is the outward unit normal).
    keep : callable, optional
        ``keep(centre (n, 3)) -> (n,) bool``: which cells to keep (default all).
    """
    x, y, z = (np.asarray(a, dtype=np.float64) for a in (x, y, z))
    for name, a in (("x", x), ("y", y), ("z", z)):
        if a.ndim != 1 or len(a) < 2 or np.any(np.diff(a) <= 0):
            raise ValueError(f"{name} must be at least two increasing node coordinates, got {a!r}")
    nx, ny, nz = len(x) - 1, len(y) - 1, len(z) - 1
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    points = np.column_stack([X.ravel(order="F"), Y.ravel(order="F"), Z.ravel(order="F")])

    def nid(i, j, k):
        return i + (nx + 1) * (j + (ny + 1) * k)

    I, J, K = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    I, J, K = I.ravel(order="F"), J.ravel(order="F"), K.ravel(order="F")
    hexa = np.column_stack([nid(I, J, K), nid(I + 1, J, K), nid(I + 1, J + 1, K), nid(I, J + 1, K),
                            nid(I, J, K + 1), nid(I + 1, J, K + 1), nid(I + 1, J + 1, K + 1), nid(I, J + 1, K + 1)])
    centre = np.column_stack([0.5 * (x[I] + x[I + 1]), 0.5 * (y[J] + y[J + 1]), 0.5 * (z[K] + z[K + 1])])
    kept = np.ones(len(hexa), dtype=bool) if keep is None else np.asarray(keep(centre), dtype=bool)
    if kept.shape != (len(hexa),):
        raise ValueError(f"keep must return ({len(hexa)},) booleans, got shape {kept.shape}")
    grid = np.zeros((nx + 2, ny + 2, nz + 2), dtype=bool)
    grid[1:-1, 1:-1, 1:-1] = kept.reshape((nx, ny, nz), order="F")
    from .mesh import CELL_FACES

    faces, normals = [], []
    ijk = np.column_stack([I, J, K])[kept]
    hk = hexa[kept]
    for lf, (axis, sign) in zip(CELL_FACES["hexahedron"], _DIRS):
        nb = ijk.copy() + 1
        nb[:, axis] += sign
        outside = ~grid[nb[:, 0], nb[:, 1], nb[:, 2]]
        faces.append(hk[outside][:, list(lf)])
        nrm = np.zeros((int(outside.sum()), 3))
        nrm[:, axis] = sign
        normals.append(nrm)
    faces = np.concatenate(faces)
    normals = np.concatenate(normals)
    names = np.asarray(label(points[faces].mean(axis=1), normals)).astype(str)
    if names.shape != (len(faces),):
        raise ValueError(f"label must return ({len(faces)},) names, got shape {names.shape}")
    patch_names = tuple(dict.fromkeys(names.tolist()))
    patch = np.array([patch_names.index(n) for n in names], dtype=np.int64) if len(names) else np.zeros(0, int)
    return FVMesh.from_cells(points, [("hexahedron", hk)], [("quad", faces, patch)], patch_names,
                             require_inlet_outlet=require_inlet_outlet)


def _nodes(length: float, h: float) -> np.ndarray:
    n = max(1, int(round(length / h)))
    return np.linspace(0.0, length, n + 1)


def slot_mesh(length: float, aperture: float, n_across: int, *, n_along: int | None = None, height: float | None = None,
              n_height: int = 1, side: str = "symmetry") -> FVMesh:
    """A smooth slot: x in [0, length] (inlet at x = 0, ``outlet_main`` at x = length), walls at y = 0 and
    y = aperture (``wall_main``), z in [0, height] bounded by ``side`` planes (``symmetry`` for plane flow).

    ``n_across`` cells across the aperture; ``n_along`` cells along x (default: cubes of the aperture cell).
    """
    if int(n_across) != n_across or n_across < 1:
        raise ValueError(f"n_across = {n_across!r} must be an integer >= 1")
    h = aperture / n_across
    height = h if height is None else float(height)
    xs = _nodes(length, h) if n_along is None else np.linspace(0.0, length, int(n_along) + 1)
    ys = np.linspace(0.0, aperture, int(n_across) + 1)
    zs = np.linspace(0.0, height, int(n_height) + 1)
    side_name = "symmetry" if side == "symmetry" else "wall_side"
    tol = 1e-9 * max(length, aperture)

    def label(c, n):
        out = np.full(len(c), side_name, dtype=object)
        out[n[:, 1] != 0] = "wall_main"
        out[(n[:, 0] < 0) & (c[:, 0] < tol)] = "inlet"
        out[(n[:, 0] > 0) & (c[:, 0] > length - tol)] = "outlet_main"
        return out

    return hex_grid_mesh(xs, ys, zs, label)


def junction_mesh(aperture: float, n_across: int, length_main: float, x_junction: float,
                  length_branch_1: float, length_branch_2: float = 0.0) -> FVMesh:
    """Plane slots meeting at right angles (one cell thick in z, symmetry planes front and back).

    Main slot: x in [0, length_main], y in [0, aperture]; inlet at x = 0, ``outlet_main`` at
    x = length_main. Branch 1 leaves the main slot's +y wall at x in [x_junction - w/2,
    x_junction + w/2] and ends ``length_branch_1`` beyond it in ``outlet_branch_1``; branch 2
    (if ``length_branch_2 > 0``) leaves the -y wall the same way (an X-junction). Walls are
    ``wall_main`` and ``wall_branch``. Lengths must be whole multiples of the cell size w / n_across.
    """
    w = float(aperture)
    h = w / n_across
    for name, v in (("length_main", length_main), ("x_junction - w/2", x_junction - w / 2),
                    ("length_branch_1", length_branch_1), ("length_branch_2", length_branch_2)):
        if v < 0 or abs(v / h - round(v / h)) > 1e-6:
            raise ValueError(f"{name} = {v!r} must be >= 0 and a whole multiple of the cell size {h!r}")
    xs = _nodes(length_main, h)
    y0 = -float(length_branch_2)
    ys = y0 + _nodes(w + length_branch_1 + length_branch_2, h)
    zs = np.array([0.0, h])
    xa, xb = x_junction - w / 2, x_junction + w / 2
    tol = 1e-6 * h

    def keep(c):
        in_main = (c[:, 1] > 0) & (c[:, 1] < w)
        in_branch = (c[:, 0] > xa) & (c[:, 0] < xb)
        return in_main | in_branch

    def label(c, n):
        out = np.full(len(c), "symmetry", dtype=object)
        lateral = n[:, 2] == 0
        in_main = (c[:, 1] > -tol) & (c[:, 1] < w + tol)
        out[lateral & in_main] = "wall_main"
        out[lateral & ~in_main] = "wall_branch"
        out[(n[:, 0] < 0) & (c[:, 0] < tol)] = "inlet"
        out[(n[:, 0] > 0) & (c[:, 0] > length_main - tol)] = "outlet_main"
        out[(n[:, 1] > 0) & (c[:, 1] > w + length_branch_1 - tol)] = "outlet_branch_1"
        if length_branch_2 > 0:
            out[(n[:, 1] < 0) & (c[:, 1] < y0 + tol)] = "outlet_branch_2"
        return out

    return hex_grid_mesh(xs, ys, zs, label, keep=keep)
