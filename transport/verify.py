"""Validation cases users can run to trust an installation: ``transport verify dem``.

Each case runs a small simulation and returns a :class:`Check` with the
measured value beside the expected one and its tolerance; the tests in
``tests/transport/`` call the same functions.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .config import Material, rayleigh_time
from .dem import DEM, Clumps, PlaneWalls, TriangleWalls, box_walls, clump_template
from .dem._clump_kernels import body_omega
from .dem.contact import hertz_contact_time

__all__ = ["Check", "DEM_CASES", "run_cases", "run_dem_cases"]

R = 3e-4  # m: the benchmark grain (0.6 mm)
RHO = 2650.0


@dataclass(frozen=True)
class Check:
    """One validation result; ``tolerance`` is relative unless ``absolute``."""

    case: str
    measured: float
    expected: float
    tolerance: float
    absolute: bool = False
    note: str = ""

    @property
    def ok(self) -> bool:
        err = abs(self.measured - self.expected)
        return bool(err <= (self.tolerance if self.absolute else self.tolerance * abs(self.expected)))

    def to_dict(self) -> dict:
        out = asdict(self)
        out["ok"] = self.ok
        return out


def _material(e: float, mu: float = 0.0) -> Material:
    return Material(density=RHO, young=1e7, poisson=0.2, restitution=e, friction=mu)


def _head_on(e: float, v: float = 0.2, dt_fraction: float = 0.01):
    """Two equal spheres approaching at +-v along x; returns (DEM, steps in contact)."""
    m = _material(e)
    dt = dt_fraction * rayleigh_time(R, m)
    pos = np.array([[5e-3, 5e-3, 5e-3], [5e-3 + 2 * R + 1e-7, 5e-3, 5e-3]])
    vel = np.array([[v, 0, 0], [-v, 0, 0]])
    d = DEM(pos, vel, np.zeros((2, 3)), [R, R], m, box_walls([0, 0, 0], [1e-2, 1e-2, 1e-2]), dt, gravity=(0, 0, 0))
    in_contact = 0
    for _ in range(4000):
        d.run(1)
        if np.linalg.norm(d.pos[0] - d.pos[1]) < 2 * R:
            in_contact += 1
        elif in_contact:
            break
    return d, in_contact


def restitution(e: float) -> Check:
    """Head-on impact: the damping from ln e gives back e (issue tolerance 1 %)."""
    d, _ = _head_on(e)
    v = d.state_by_id()["velocity"]
    return Check(f"restitution_{e:g}", float((v[1, 0] - v[0, 0]) / 0.4), e, 0.01)


def contact_time() -> Check:
    """Elastic impact duration against Hertz, ``2.868 (m*²/(R* Y*² v))^(1/5)`` (2 %)."""
    d, steps = _head_on(1.0, dt_fraction=0.005)
    mass = RHO * 4 / 3 * np.pi * R**3
    expected = hertz_contact_time(R / 2, mass / 2, d.material.y_star, 0.4)
    return Check("hertz_contact_time", steps * d.dt, expected, 0.02, note="s")


def wall_restitution() -> Check:
    """A sphere hitting a plane wall bounces back with e (R* = r, m* = m) (1 %)."""
    m = _material(0.7)
    d = DEM([[5e-3, 5e-3, R + 1e-7]], [[0, 0, -0.2]], np.zeros((1, 3)), [R], m,
            box_walls([0, 0, 0], [1e-2, 1e-2, 1e-2]), 0.01 * rayleigh_time(R, m), gravity=(0, 0, 0))
    d.run(3000)
    return Check("wall_restitution_0.7", float(d.vel[0, 2] / 0.2), 0.7, 0.01)


def energy_drift(steps: int = 20000) -> Check:
    """Elastic frictionless gas at dt = 5 % of the Rayleigh time: relative energy change (< 1e-4)."""
    rng = np.random.default_rng(0)
    m = _material(1.0)
    lattice = np.array([[i, j, k] for i in range(4) for j in range(2) for k in range(5)], float)
    pos = 0.6e-3 + lattice * 1.2e-3 + rng.uniform(-1e-4, 1e-4, size=lattice.shape)
    vel = rng.uniform(-0.3, 0.3, size=pos.shape)
    d = DEM(pos, vel, np.zeros_like(pos), np.full(len(pos), R), m, box_walls([0, 0, 0], [6e-3] * 3),
            0.05 * rayleigh_time(R, m), gravity=(0, 0, 0))
    e0 = sum(d.kinetic_energy())
    d.run(steps)
    return Check("energy_drift", abs(sum(d.kinetic_energy()) - e0) / e0, 0.0, 1e-4, absolute=True,
                 note=f"{steps} steps")


def rolling_distance(mu_r: float = 0.2, v0: float = 0.05) -> Check:
    """A sphere rolling on a plane with the cdt rolling torque ``mu_r F_n R`` stops after
    ``s = 7 v0² / (10 mu_r g)``: rolling without slip, ``m a = F_t`` and ``(2/5) m R a = -R F_t - mu_r m g R``
    give ``a = -(5/7) mu_r g`` (5 %)."""
    m = Material(density=RHO, young=1e7, poisson=0.2, restitution=0.3, friction=0.5, rolling_friction=mu_r,
                 rolling_model="cdt")
    g = 9.81
    d = DEM([[0, 0, R - 1e-6]], np.zeros((1, 3)), np.zeros((1, 3)), [R], m, PlaneWalls([[0, 0, 0]], [[0, 0, 1]]),
            0.05 * rayleigh_time(R, m))
    d.run(20000)  # settle onto the plane
    x0 = d.pos[0, 0]
    d.vel[0] = [v0, 0, 0]
    d.omega[0] = [0, v0 / R, 0]
    for _ in range(2000):
        d.run(50)
        if d.vel[0, 0] <= 1e-3 * v0:
            break
    expected = 7 * v0**2 / (10 * mu_r * g)
    return Check("rolling_distance", float(d.pos[0, 0] - x0), expected, 0.05, note="m")


def _plane_mesh(half: float = 3e-3, n: int = 7) -> TriangleWalls:
    xs = np.linspace(-half, half, n)
    x, y = np.meshgrid(xs, xs, indexing="ij")
    v = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, e = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return TriangleWalls(v, np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, e])]))


def mesh_impact() -> Check:
    """A sphere hitting a triangulated plane on a vertex shared by six triangles rebounds as from the
    analytic plane (1 %; one contact, not six)."""
    m = _material(0.7)
    out = []
    for mesh in (False, True):
        d = DEM([[1e-3, 1e-3, R + 1e-7]], [[0, 0, -0.2]], np.zeros((1, 3)), [R], m,
                None if mesh else PlaneWalls([[0, 0, 0]], [[0, 0, 1]]), 0.01 * rayleigh_time(R, m),
                mesh=_plane_mesh() if mesh else None, gravity=(0, 0, 0))
        d.run(3000)
        out.append(float(d.vel[0, 2]))
    return Check("mesh_impact", out[1], out[0], 0.01, note="rebound speed on a mesh vertex vs the plane [m/s]")


def clump_energy(steps: int = 100000) -> Check:
    """A torque-free asymmetric clump keeps its kinetic energy (1e-6 relative over 1e5 steps)."""
    t = clump_template(np.array([[0, 0, 0], [1.2, 0, 0], [0, 0.9, 0.3]]) * R, np.array([1.0, 0.8, 0.6]) * R,
                       resolution=60)
    m = _material(0.5)
    c = Clumps([t], [0], [[0, 0, 0]], omega=[[150.0, -80.0, 300.0]])
    d = DEM(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), m, None,
            0.05 * rayleigh_time(0.6 * R, m), clumps=c, gravity=(0, 0, 0))
    e0 = sum(d.kinetic_energy())
    d.run(steps)
    w = body_omega(d.bq[0], d.bL[0], d.bmoments[0], np.empty((3, 3)))
    return Check("clump_energy", abs(sum(d.kinetic_energy()) / e0 - 1), 0.0, 1e-6, absolute=True,
                 note=f"{steps} steps, body-frame omega {np.round(w, 1).tolist()} rad/s")


DEM_CASES = {
    "restitution_0.3": lambda: restitution(0.3),
    "restitution_0.7": lambda: restitution(0.7),
    "restitution_0.9": lambda: restitution(0.9),
    "hertz_contact_time": contact_time,
    "wall_restitution_0.7": wall_restitution,
    "energy_drift": energy_drift,
    "rolling_distance": rolling_distance,
    "mesh_impact": mesh_impact,
    "clump_energy": clump_energy,
}


def run_cases(cases: dict, names=None) -> list[Check]:
    """Run the named cases of a case table (all by default); an unknown name is refused with the list."""
    names = list(cases) if not names else list(names)
    unknown = [n for n in names if n not in cases]
    if unknown:
        raise ValueError(f"unknown case(s) {unknown}; cases are {list(cases)}")
    return [cases[n]() for n in names]


def run_dem_cases(names=None) -> list[Check]:
    """Run the named DEM cases (all by default)."""
    return run_cases(DEM_CASES, names)
