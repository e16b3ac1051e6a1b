"""The fluid as the coupled run sees it: one small interface, two models behind it.

What the run needs of a fluid model (DESIGN.md: "keep the fluid behind a small
interface")::

    locate(x)              -> cells of grain centres, and a per-grain offset (gap: distance
                              from the mid-surface; volume: unused)
    cell_volume            -> (k,) fluid-cell volumes [m³] (for the void fraction)
    velocity_at(cells, y)  -> (n, 3) fluid velocity at the grains [m/s]
    spread(cells, x, v)    -> per-cell sums of per-grain values (volumes, forces): the gap model
                              puts each in the grain's cell; the volume model spreads it with a
                              Gaussian kernel over the cells near the grain
    set_void_fraction(a)   -> per cell, (0, 1]
    set_particle_force(f)  -> (k, 3) force of the grains on the fluid per cell [N]
    step(dt)               -> one fluid step
    flow_rates(), pressure_drop(), write_vtu(path), state(), restore(state)

``GapModel`` wraps :class:`transport.gap.flow.GapFlow` (gap-averaged, on the
mid-surfaces: the grain's velocity is the parabolic profile across the local
aperture); ``VolumeModel`` wraps :class:`transport.fluid.solver.FluidSolver`
(3-D, volume-averaged, model A, on a tetrahedral mesh of the fracture: the
grain's velocity is the cell value reconstructed with its gradient). Neither
model's pressure carries a hydrostatic head, so the run applies buoyancy
explicitly, once.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["GapModel", "VolumeModel"]


class GapModel:
    """The gap-averaged flow behind the run's fluid interface (see the module docstring)."""

    name = "gap"

    def __init__(self, flow):
        self.flow = flow
        m = flow.mesh
        self._tree = cKDTree(m.centre)
        self.cell_volume = m.area * m.aperture
        self.n_cells = m.n_cells

    def locate(self, pos):
        _, cell = self._tree.query(pos)
        m = self.flow.mesh
        y_hat = np.einsum("ij,ij->i", pos - m.centre[cell], m.normal[cell]) - m.mid_offset[cell]
        return cell.astype(np.int64), y_hat

    def velocity_at(self, cells, offset):
        return self.flow.velocity_at(cells, offset)

    def spread(self, cells, pos, values):
        """Per-cell sums of per-grain ``values`` ((n,) or (n, 3)): each into the grain's own cell."""
        v = np.asarray(values, float)
        if v.ndim == 1:
            return np.bincount(cells, weights=v, minlength=self.n_cells)
        return np.stack([np.bincount(cells, weights=v[:, c], minlength=self.n_cells) for c in range(v.shape[1])], 1)

    def set_void_fraction(self, alpha):
        self.flow.set_void_fraction(alpha)

    def set_particle_force(self, force):
        self.flow.set_particle_force(force)

    def step(self, dt):
        return self.flow.step(dt)

    def flow_rates(self) -> dict:
        return self.flow.flow_rates()

    def pressure_drop(self) -> float:
        """Mean inlet pressure [Pa] (outlets at 0)."""
        return float(np.mean(self.flow.boundary_pressure("inlet")))

    def write_vtu(self, path):
        self.flow.write_vtu(path)

    def state(self) -> dict:
        return self.flow.state()

    def restore(self, state: dict) -> None:
        self.flow.restore(state)

    def refactor(self) -> None:
        """Drop the cached factorisation: the next solve factorises afresh (done at every checkpoint,
        so a resumed run and an uninterrupted one solve alike)."""
        self.flow.drop_factorisation()


class VolumeModel:
    """The 3-D volume-averaged solver behind the run's fluid interface (see the module docstring)."""

    name = "volume"

    def __init__(self, solver, *, kernel_width: float):
        """``kernel_width`` [m]: the standard deviation of the Gaussian that spreads each grain's volume
        and force over the cells near it (a few grain radii, so cells may be smaller than a grain)."""
        if not kernel_width > 0:
            raise ValueError(f"kernel_width = {kernel_width!r} must be > 0 [m]")
        self.solver = solver
        self.cell_volume = solver.mesh.cell_volume
        self.n_cells = solver.mesh.n_cells
        self.kernel_width = float(kernel_width)
        self._centres = cKDTree(solver.mesh.cell_centre)
        self._sampled = None

    def locate(self, pos):
        s = self.solver.sample(pos)
        self._sampled = s
        cell = s["cell"].copy()
        outside = cell < 0
        if np.any(outside):  # a grain touching a rough wall may sit a hair outside the tetrahedra
            if getattr(self, "_tree", None) is None:
                self._tree = cKDTree(self.solver.mesh.cell_centre)
            cell[outside] = self._tree.query(pos[outside])[1]
        return cell.astype(np.int64), np.zeros(len(pos))

    def velocity_at(self, cells, offset):
        s = self._sampled
        u = np.where(np.isfinite(s["U"]), s["U"], 0.0)
        bad = s["cell"] < 0
        if np.any(bad):
            u[bad] = self.solver.U[cells[bad]]
        return u

    def spread(self, cells, pos, values):
        """Per-cell sums of per-grain ``values``, each grain's share over the cells within 3 kernel widths
        weighted by ``V_cell exp(-r²/2σ²)`` and normalised (the grain's own cell if none is that close)."""
        v = np.asarray(values, float)
        flat = v.reshape(len(v), -1)
        out = np.zeros((self.n_cells, flat.shape[1]))
        sigma = self.kernel_width
        near = self._centres.query_ball_point(pos, 3 * sigma)
        for g, idx in enumerate(near):
            idx = np.asarray(idx, np.int64) if len(idx) else np.array([cells[g]])
            r2 = np.sum((self.solver.mesh.cell_centre[idx] - pos[g]) ** 2, axis=1)
            w = self.cell_volume[idx] * np.exp(-0.5 * r2 / sigma**2)
            w /= w.sum()
            out[idx] += w[:, None] * flat[g]
        return out.reshape((self.n_cells,) + v.shape[1:])

    def set_void_fraction(self, alpha):
        self.solver.set_void_fraction(alpha)

    def set_particle_force(self, force):
        self.solver.set_momentum_source(explicit=np.asarray(force) / self.cell_volume[:, None])

    def step(self, dt):
        return self.solver.step(dt)

    def flow_rates(self) -> dict:
        return {k: float(v) for k, v in self.solver.flow_rates().items()}

    def pressure_drop(self) -> float:
        """Area-weighted mean inlet pressure [Pa] (outlets at 0)."""
        m = self.solver.mesh
        p_b = self.solver.boundary_pressure()
        sl = m.patch_faces(m.patches_of_kind("inlet")[0])
        ni = m.n_internal_faces
        area = np.linalg.norm(m.face_area[sl], axis=1)
        return float(np.sum(p_b[sl.start - ni:sl.stop - ni] * area) / area.sum())

    def write_vtu(self, path):
        self.solver.write_vtu(path)

    def state(self) -> dict:
        return {"solver": self.solver.state()}

    def restore(self, state: dict) -> None:
        self.solver.restore(state["solver"])

    def refactor(self) -> None:
        pass
