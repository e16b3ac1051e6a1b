"""The local gap normal of each cell of a fracture mesh: the direction across the aperture.

The anisotropic diffusion kernel (``diffusion.anisotropic_weights``) is narrow along the gap normal ``g``
and wide in the fracture plane. ``g`` must be local (a main and a branch fracture have different walls), and
it is not simply the normal of the nearest wall face: the floor, the ceiling and closed ends of a fracture
are wall faces too (``wall_main`` holds them in roughfrac's meshes), and a cell next to the floor has the
floor as its nearest wall. The gap is the direction in which the fluid is thinnest, so for each cell:

1. its candidate wall faces are those whose centre lies within ``reach`` (the distances are to the face
   centres, ``r_f = |c_f - x|``);
2. the faces fall into orientation classes, nearest first: the nearest face opens a class of the faces
   within 60° of its outward normal, the nearest face outside every class so far opens the next, up to
   three classes (a slot's two walls, its floor or ceiling, a closed end);
3. each class's chord is ``r_f + r_o``: its nearest face ``f`` and the nearest face ``o`` facing the other
   way (``n_o . n_f < -1/2``);
4. ``g`` is the unit bisector ``(n_f - n_o) / |n_f - n_o|`` of the class with the shortest chord; with no
   opposite face in reach in any class, the nearest face's normal (a cell next to a wall whose opposite wall
   is beyond ``reach``: the nearest face is then the wall it sits against or a corner's other face).

In a smooth slot 10 mm tall with a 2 mm gap this gives the slot's normal in every cell, next to the floor
too (chord 2 mm across against 10 mm from floor to ceiling, or none within reach). ``reach`` defaults to
2.5 times the largest distance from a cell to its nearest wall face centre: a cell's opposite wall lies
at most an aperture away, about twice that distance, and the rest covers the face centres' offsets.

Measured (scratch, not a test): on a layered main + branch fracture with planar walls every cell off the
junction gets its fracture's normal; at the junction the choice between the two is the shorter chord.
On rough walls (``quick_90deg_jrc31.toml``'s JRC 31 walls, 4 layers) ``g`` follows the tilt of the
pair it picks: the median angle to the prism layers' normal is 8° and about a third of the cells are
more than 10° off. A ``g`` averaged over each class's nearby faces would be smoother (not done).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["MAX_CLASSES", "OPPOSITE_COS", "gap_normals", "mesh_gap_normals"]

OPPOSITE_COS = -0.5
"""Two wall faces face each other across the gap when their outward normals make more than 120°."""
MAX_CLASSES = 3


def gap_normals(cell_centre, wall_centre, wall_normal, *, reach: float | None = None) -> np.ndarray:
    """Unit gap normals (k, 3) of cells at ``cell_centre`` (k, 3) [m] (module docstring).

    Parameters
    ----------
    cell_centre : (k, 3) float64 [m]
    wall_centre : (n_w, 3) float64 [m], the wall faces' centres
    wall_normal : (n_w, 3) float64, the wall faces' outward normals (out of the fluid; normalised here)
    reach : float [m], > 0, how far from a cell its wall faces are looked for (default: 2.5 times the
        largest distance from a cell to its nearest wall face centre)
    """
    x = np.ascontiguousarray(cell_centre, dtype=np.float64).reshape(-1, 3)
    c = np.ascontiguousarray(wall_centre, dtype=np.float64).reshape(-1, 3)
    n = np.asarray(wall_normal, dtype=np.float64).reshape(-1, 3)
    if len(c) == 0 or len(n) != len(c):
        raise ValueError(f"wall_centre and wall_normal must hold the same number (> 0) of faces, got {len(c)} "
                         f"and {len(n)}")
    mag = np.sqrt(np.einsum("ij,ij->i", n, n))
    if not np.all(mag > 0):
        raise ValueError("wall_normal holds a zero vector")
    n = n / mag[:, None]
    tree = cKDTree(c)
    r0, f0 = tree.query(x)
    if reach is None:
        reach = 2.5 * float(r0.max()) if len(x) else 1.0
    if not (np.isfinite(reach) and reach > 0):
        raise ValueError(f"reach = {reach!r} must be a finite number > 0 [m]")
    out = n[f0].copy()
    for i, faces in enumerate(tree.query_ball_point(x, reach)):
        if len(faces) < 2:
            continue
        faces = np.asarray(faces)
        r = np.sqrt(np.sum((c[faces] - x[i]) ** 2, axis=1))
        order = np.argsort(r, kind="stable")
        faces, r = faces[order], r[order]
        nf = n[faces]
        free = np.ones(len(faces), bool)
        best = np.inf
        for _ in range(MAX_CLASSES):
            if not free.any():
                break
            j = int(np.argmax(free))  # the nearest face outside every class so far
            dots = nf @ nf[j]
            free &= dots < 0.5  # its class: within 60° of its normal
            opposite = np.flatnonzero(dots < OPPOSITE_COS)
            if len(opposite) and r[j] + r[opposite[0]] < best:
                best = r[j] + r[opposite[0]]
                g = nf[j] - nf[opposite[0]]
                out[i] = g / np.sqrt(g @ g)
    return out


def mesh_gap_normals(mesh, *, reach: float | None = None) -> np.ndarray:
    """:func:`gap_normals` of an ``FVMesh``'s cells from the faces of its ``wall*`` patches."""
    walls = [mesh.patch_faces(p) for p in mesh.patches_of_kind("wall")]
    if not walls:
        raise ValueError(f"the mesh has no wall patch (patches {list(mesh.patch_names)}): no gap normal")
    idx = np.concatenate([np.arange(s.start, s.stop) for s in walls])
    return gap_normals(mesh.cell_centre, mesh.face_centre[idx], mesh.face_area[idx], reach=reach)
