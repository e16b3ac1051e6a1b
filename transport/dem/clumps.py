"""Multi-sphere clump templates: mass properties of the union of overlapping spheres, sphericity.

A template holds sphere centres (relative to the centre of mass) and radii,
the union's volume, centre of mass and inertia tensor per unit density,
its principal moments and axes, and its sphericity ``d_n / d_c`` (ref. 003
eq. 4, with the misprint ``d_r`` read as ``d_c``): ``d_n`` the diameter of the
sphere of equal volume, ``d_c`` that of the circumscribed sphere (here the
sphere about the centre of mass that encloses every element, exact for the
symmetric built-ins). Volume, centre and inertia are integrated on a voxel
grid (midpoint rule), accurate to ~0.1 % at the default resolution.

Built-in grains of equal volume (003 Table 1): S3 a sphere (sphericity 1),
S1 a rod of two overlapping spheres (0.92), S2 twelve overlapping spheres in a
planar ring, a flat sub-circular grain (0.78). (Twelve spheres on an icosahedron
cannot get below 0.79 while they stay connected.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ClumpTemplate", "clump_template", "builtin_template", "BUILTIN_SPHERICITY", "dumbbell_spacing", "Clumps",
           "quaternion_from_matrix", "matrix_from_quaternion", "clump_rows"]

BUILTIN_SPHERICITY = {"S1": 0.92, "S2": 0.78, "S3": 1.0}


@dataclass(frozen=True)
class ClumpTemplate:
    """Geometry and mass properties of a rigid clump (per unit density).

    Attributes
    ----------
    centres : (k, 3) float64 [m], relative to the centre of mass
    radii : (k,) float64 [m]
    volume : float [m³]
    inertia : (3, 3) float64 [m⁵]
        Inertia tensor about the centre of mass divided by the density.
    principal_moments : (3,) [m⁵], ascending; principal_axes : (3, 3), columns
    d_n, d_c : float [m]
    """

    centres: np.ndarray
    radii: np.ndarray
    volume: float
    inertia: np.ndarray
    principal_moments: np.ndarray
    principal_axes: np.ndarray
    d_n: float
    d_c: float

    @property
    def sphericity(self) -> float:
        return self.d_n / self.d_c

    def scaled_to_volume(self, volume: float) -> "ClumpTemplate":
        """The same shape scaled to ``volume`` [m³] (lengths by s, inertia by s⁵)."""
        s = (volume / self.volume) ** (1.0 / 3.0)
        return ClumpTemplate(self.centres * s, self.radii * s, self.volume * s**3, self.inertia * s**5,
                             self.principal_moments * s**5, self.principal_axes, self.d_n * s, self.d_c * s)


def _connected(centres: np.ndarray, radii: np.ndarray) -> bool:
    k = len(radii)
    seen = {0}
    stack = [0]
    while stack:
        i = stack.pop()
        for j in range(k):
            if j not in seen and np.linalg.norm(centres[i] - centres[j]) < radii[i] + radii[j]:
                seen.add(j)
                stack.append(j)
    return len(seen) == k


def clump_template(centres, radii, *, resolution: int = 160) -> ClumpTemplate:
    """Mass properties of the union of spheres by voxel integration.

    Parameters
    ----------
    centres : (k, 3) [m]; radii : (k,) [m]
    resolution : int
        Voxels along the longest side of the bounding box.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    if len(c) != len(r) or len(r) == 0:
        raise ValueError(f"{len(c)} centres and {len(r)} radii: give one radius per centre, at least one")
    if np.any(~(r > 0)):
        raise ValueError(f"radius {r[~(r > 0)][0]!r} must be > 0 [m]")
    if not _connected(c, r):
        raise ValueError("the clump's spheres are not connected (some sphere overlaps none of the others)")
    lo = (c - r[:, None]).min(axis=0)
    hi = (c + r[:, None]).max(axis=0)
    h = float((hi - lo).max()) / resolution
    axes = [lo[a] + h * (np.arange(int(np.ceil((hi[a] - lo[a]) / h))) + 0.5) for a in range(3)]
    yy, zz = np.meshgrid(axes[1], axes[2], indexing="ij")
    vol = 0.0
    first = np.zeros(3)
    second = np.zeros((3, 3))
    for x in axes[0]:  # one slab at a time: memory stays a few MB
        pts = np.stack([np.full_like(yy, x), yy, zz], axis=-1).reshape(-1, 3)
        inside = np.zeros(len(pts), dtype=bool)
        for ci, ri in zip(c, r):
            inside |= np.sum((pts - ci) ** 2, axis=1) < ri * ri
        p = pts[inside]
        vol += len(p)
        first += p.sum(axis=0)
        second += p.T @ p
    dv = h**3
    volume = vol * dv
    com = first * dv / volume
    # inertia about the centre of mass: I = (tr(S) E - S), S = sum (x - com)(x - com)^T dV
    s = second * dv - volume * np.outer(com, com)
    inertia = np.trace(s) * np.eye(3) - s
    moments, frame = np.linalg.eigh(inertia)
    rel = c - com
    d_n = float((6.0 * volume / np.pi) ** (1.0 / 3.0))
    d_c = float(2.0 * np.max(np.linalg.norm(rel, axis=1) + r))
    return ClumpTemplate(rel, r, float(volume), inertia, moments, frame, d_n, d_c)


def _lens_volume(r: float, d: float) -> float:
    """Volume of the overlap of two spheres of radius r at centre distance d (0 <= d <= 2r)."""
    return np.pi * (4 * r + d) * (2 * r - d) ** 2 / 12.0


def dumbbell_spacing(sphericity: float) -> float:
    """Centre distance / radius of two equal overlapping spheres with the given sphericity.

    Exact volume ``2 V_s - V_lens(d)``, ``d_c = d + 2 r``; solved by bisection on
    ``d / r`` in [0, 2] (sphericity falls from 1 to 2^(1/3)/2 there).
    """
    if not (0.63 < sphericity <= 1.0):
        raise ValueError(f"sphericity {sphericity!r} must lie in (0.63, 1] for two spheres")

    def sph(t):
        v = 2 * 4 / 3 * np.pi - _lens_volume(1.0, t)
        return (6 * v / np.pi) ** (1 / 3) / (t + 2)

    lo, hi = 0.0, 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sph(mid) > sphericity else (lo, mid)
    return 0.5 * (lo + hi)


# S2: 12 equal spheres of radius r_e on a planar ring of radius a. The ratio a / r_e that gives
# sphericity 0.78 was found by bisection on the voxel volume at resolution 200 (checked at 240:
# 0.7800); tests/transport/test_clumps.py measures the sphericity of the built-in again.
S2_RING_RADIUS_RATIO = 1.3156


def _ring(k: int = 12) -> np.ndarray:
    ang = 2 * np.pi * np.arange(k) / k
    return np.column_stack([np.cos(ang), np.sin(ang), np.zeros(k)])


def builtin_template(name: str, equivalent_diameter: float, *, resolution: int = 160) -> ClumpTemplate:
    """S1, S2 or S3 with volume ``pi d³ / 6`` (``d`` = ``equivalent_diameter`` [m])."""
    if name not in BUILTIN_SPHERICITY:
        raise ValueError(f"template {name!r} must be one of {list(BUILTIN_SPHERICITY)}")
    if not equivalent_diameter > 0:
        raise ValueError(f"equivalent_diameter = {equivalent_diameter!r} must be > 0 [m]")
    if name == "S3":
        t = clump_template([[0, 0, 0]], [1.0], resolution=resolution)
    elif name == "S1":
        d = dumbbell_spacing(BUILTIN_SPHERICITY["S1"])
        t = clump_template([[-d / 2, 0, 0], [d / 2, 0, 0]], [1.0, 1.0], resolution=resolution)
    else:
        t = clump_template(S2_RING_RADIUS_RATIO * _ring(12), np.ones(12), resolution=resolution)
    return t.scaled_to_volume(np.pi * equivalent_diameter**3 / 6.0)


def matrix_from_quaternion(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quaternion_from_matrix(m) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` (w >= 0) of a proper rotation matrix (Shepperd's method)."""
    m = np.asarray(m, float)
    tr = np.trace(m)
    k = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


@dataclass(frozen=True)
class Clumps:
    """Rigid multi-sphere grains to put in a DEM.

    templates : sequence of ClumpTemplate
    kind : (m,) int, template index of each clump
    position : (m, 3) [m], centres of mass
    orientation : (m, 4) unit quaternions (w, x, y, z) turning each template's frame
        (the frame its ``centres`` are given in) into space; default identity
    velocity, omega : (m, 3) [m/s], [rad/s]; default zero
    """

    templates: tuple
    kind: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None = None
    velocity: np.ndarray | None = None
    omega: np.ndarray | None = None

    def __post_init__(self):
        templates = tuple(self.templates)
        if not templates or not all(isinstance(t, ClumpTemplate) for t in templates):
            raise TypeError("templates must be a non-empty sequence of ClumpTemplate")
        pos = np.ascontiguousarray(self.position, np.float64).reshape(-1, 3)
        m = pos.shape[0]
        kind = np.ascontiguousarray(self.kind, np.int64).reshape(-1)
        if kind.shape != (m,):
            raise ValueError(f"kind has {kind.size} entries for {m} clumps")
        if m and (kind.min() < 0 or kind.max() >= len(templates)):
            raise ValueError(f"kind must lie in [0, {len(templates) - 1}], got [{kind.min()}, {kind.max()}]")
        q = np.tile([1.0, 0, 0, 0], (m, 1)) if self.orientation is None else np.array(self.orientation, float)
        q = q.reshape(m, 4)
        norm = np.linalg.norm(q, axis=1)
        if np.any(norm == 0):
            raise ValueError("an orientation quaternion is zero")
        vel = np.zeros((m, 3)) if self.velocity is None else np.array(self.velocity, float).reshape(m, 3)
        om = np.zeros((m, 3)) if self.omega is None else np.array(self.omega, float).reshape(m, 3)
        for name, a in (("position", pos), ("orientation", q), ("velocity", vel), ("omega", om)):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"clump {name} contains NaN or infinite values")
        object.__setattr__(self, "templates", templates)
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "orientation", q / norm[:, None])
        object.__setattr__(self, "velocity", vel)
        object.__setattr__(self, "omega", om)

    def __len__(self) -> int:
        return int(self.position.shape[0])

    @classmethod
    def empty(cls, templates) -> "Clumps":
        return cls(templates, np.zeros(0, np.int64), np.zeros((0, 3)))


def clump_rows(clumps: Clumps, density: float):
    """(body rows, their sphere rows) of new clumps for the DEM state, grains of ``density`` [kg/m³].

    The body frame is each template's principal frame (``q_body->space = q_user q_axes``);
    a sphere row's ``body`` holds the clump's number from 0 in this batch.
    """
    rho = float(density)
    bpos, bvel, bq, bL, bmass, bmom, bvol, counts, offs = [], [], [], [], [], [], [], [], []
    rad, kind_of = [], []
    for c in range(len(clumps)):
        t = clumps.templates[clumps.kind[c]]
        axes = np.array(t.principal_axes, float)
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1.0
        # body frame = principal frame: q_body->space = q_user * q_axes
        rot = matrix_from_quaternion(clumps.orientation[c]) @ axes
        q = quaternion_from_matrix(rot)
        moments = rho * np.asarray(t.principal_moments, float)
        w_body = rot.T @ clumps.omega[c]
        bpos.append(clumps.position[c])
        bvel.append(clumps.velocity[c])
        bq.append(q)
        bL.append(rot @ (moments * w_body))
        bmass.append(rho * t.volume)
        bvol.append(t.volume)
        bmom.append(moments)
        counts.append(len(t.radii))
        offs.append(t.centres @ axes)  # rows: centres in the principal frame
        rad.append(t.radii)
        kind_of.append(np.full(len(t.radii), c))
    offs = np.concatenate(offs)
    rad = np.concatenate(rad)
    kind_of = np.concatenate(kind_of)
    bq = np.array(bq)
    bpos = np.array(bpos)
    world = np.concatenate([bpos[k][:, None] + matrix_from_quaternion(bq[k]) @ offs[bstart:bstart + m].T
                            for k, (bstart, m) in enumerate(zip(np.cumsum([0] + counts[:-1]), counts))], axis=1).T
    mass = np.array(bmass)[kind_of]
    spheres = dict(pos=np.ascontiguousarray(world), vel=np.zeros((len(rad), 3)), omega=np.zeros((len(rad), 3)),
                   radius=rad, mass=mass, inertia=0.4 * mass * rad**2, body=kind_of.astype(np.int64))
    bodies = dict(bpos=bpos, bvel=np.array(bvel), bq=bq, bL=np.array(bL), bmass=np.array(bmass),
                  bmoments=np.array(bmom), bvolume=np.array(bvol), counts=np.array(counts), boffset=offs)
    return bodies, spheres
