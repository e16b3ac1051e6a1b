"""Boundary conditions of the fluid: which patch is what, and the fixed values on its faces.

Kinds (from the patch name, :func:`~transport.fluid.mesh.patch_kind`):

- ``inlet*``: a velocity inlet (a uniform vector, a normal speed, or a volumetric
  flow rate spread uniformly over the patch area) or a pressure inlet (fixed
  ``p``, zero-gradient velocity);
- ``outlet*``: fixed pressure (default 0 Pa), zero-gradient velocity;
- ``wall*``: no-slip (velocity fixed, zero by default; a wall velocity makes a moving wall),
  zero-gradient pressure;
- ``symmetry*``: zero normal velocity and zero shear, zero-gradient pressure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mesh import FVMesh, patch_kind

__all__ = ["BoundaryConditions", "WALL", "VELOCITY", "PRESSURE", "SYMMETRY"]

WALL, VELOCITY, PRESSURE, SYMMETRY = 0, 1, 2, 3


def _per_patch(value, patches: tuple, what: str) -> dict:
    if value is None:
        return {}
    if isinstance(value, dict):
        unknown = [k for k in value if k not in patches]
        if unknown:
            raise ValueError(f"{what}: patch(es) {unknown} are not among {list(patches)}")
        return dict(value)
    return {name: value for name in patches}


@dataclass(frozen=True, eq=False)
class BoundaryConditions:
    """Per boundary face: kind, fixed velocity, fixed pressure.

    Attributes
    ----------
    kind : (n_b,) int8
        ``WALL``, ``VELOCITY``, ``PRESSURE`` or ``SYMMETRY`` for boundary face ``n_internal + i``.
    velocity : (n_b, 3) float64 [m/s]
        Fixed velocity of ``VELOCITY`` and ``WALL`` faces.
    pressure : (n_b,) float64 [Pa]
        Fixed pressure of ``PRESSURE`` faces.
    """

    kind: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray

    @classmethod
    def build(cls, mesh: FVMesh, *, inlet_velocity=None, inlet_flow_rate=None, inlet_pressure=None,
              outlet_pressure=None, wall_velocity=None) -> "BoundaryConditions":
        """Fixed values on every boundary face.

        Parameters
        ----------
        inlet_velocity : float, (3,) array or dict of patch -> either, optional
            A float is the speed normal to the patch into the domain [m/s].
        inlet_flow_rate : float or dict of patch -> float, optional
            Volumetric flow rate into the domain [m³/s]; a single float is split over all
            inlets in proportion to their areas (uniform velocity).
        inlet_pressure : float or dict of patch -> float, optional
            Fixed pressure at a pressure inlet [Pa].
        outlet_pressure : float or dict of patch -> float, optional
            Fixed pressure at the outlets [Pa] (default 0 for every outlet).
        wall_velocity : dict of patch -> (3,) array, optional
            Tangential velocity of a moving wall [m/s] (default 0).

        Every inlet patch needs exactly one of the three inlet conditions.
        """
        ni = mesh.n_internal_faces
        nb = mesh.n_faces - ni
        kind = np.zeros(nb, dtype=np.int8)
        vel = np.zeros((nb, 3))
        pres = np.zeros(nb)
        inlets = mesh.patches_of_kind("inlet")
        outlets = mesh.patches_of_kind("outlet")
        walls = mesh.patches_of_kind("wall")
        uv = _per_patch(inlet_velocity, inlets, "inlet_velocity")
        if inlet_flow_rate is not None and not isinstance(inlet_flow_rate, dict):
            total_area = sum(float(mesh.face_mag[mesh.patch_faces(n)].sum()) for n in inlets)
            qv = {n: float(inlet_flow_rate) * float(mesh.face_mag[mesh.patch_faces(n)].sum()) / total_area
                  for n in inlets}
        else:
            qv = _per_patch(inlet_flow_rate, inlets, "inlet_flow_rate")
        pv = _per_patch(inlet_pressure, inlets, "inlet_pressure")
        for name in inlets:
            given = [k for k, d in (("inlet_velocity", uv), ("inlet_flow_rate", qv), ("inlet_pressure", pv)) if name in d]
            if len(given) != 1:
                raise ValueError(f"inlet patch {name!r} needs exactly one of inlet_velocity, inlet_flow_rate, "
                                 f"inlet_pressure; got {given or 'none'}")
            sl = mesh.patch_faces(name)
            b = slice(sl.start - ni, sl.stop - ni)
            normal = mesh.face_area[sl] / mesh.face_mag[sl, None]
            if name in pv:
                kind[b] = PRESSURE
                pres[b] = float(pv[name])
                continue
            kind[b] = VELOCITY
            if name in qv:
                area = float(mesh.face_mag[sl].sum())
                vel[b] = -normal * (float(qv[name]) / area)
            else:
                v = np.asarray(uv[name], dtype=np.float64)
                if v.ndim == 0:
                    vel[b] = -normal * float(v)
                elif v.shape == (3,):
                    vel[b] = v
                else:
                    raise ValueError(f"inlet_velocity for {name!r} must be a float or a (3,) vector, got shape {v.shape}")
        op = _per_patch(0.0 if outlet_pressure is None else outlet_pressure, outlets, "outlet_pressure")
        for name in outlets:
            sl = mesh.patch_faces(name)
            b = slice(sl.start - ni, sl.stop - ni)
            kind[b] = PRESSURE
            pres[b] = float(op.get(name, 0.0))
        wv = _per_patch(wall_velocity, walls, "wall_velocity")
        for name in walls:
            sl = mesh.patch_faces(name)
            b = slice(sl.start - ni, sl.stop - ni)
            kind[b] = WALL
            if name in wv:
                v = np.asarray(wv[name], dtype=np.float64)
                if v.shape != (3,):
                    raise ValueError(f"wall_velocity for {name!r} must be a (3,) vector, got shape {v.shape}")
                normal = mesh.face_area[sl] / mesh.face_mag[sl, None]
                vel[b] = v - np.outer(normal @ v, np.ones(3)) * normal  # tangential part only
        for name in mesh.patches_of_kind("symmetry"):
            sl = mesh.patch_faces(name)
            kind[sl.start - ni:sl.stop - ni] = SYMMETRY
        if not np.any(kind == PRESSURE):
            raise ValueError("no pressure boundary (outlet or pressure inlet): the pressure level is undefined")
        for name in mesh.patch_names:
            patch_kind(name)
        return cls(kind, vel, pres)
