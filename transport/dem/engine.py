"""The DEM system: spheres and rigid clumps, planar and triangle-mesh walls, one material; the step loop.

Step order (velocity Verlet, as LIGGGHTS' ``fix nve/sphere`` and ``fix multisphere``)::

    v += dt/2 F/m ; w += dt/2 T/I          (first half kick, from the last forces)
    clumps: v += dt/2 F/M ; L += dt/2 T      (sums of their spheres' forces, gravity, external)
    x += dt v ; clumps: x += dt v, q rotated with L     (drift; spheres of a clump follow it)
    planar walls: x += dt v                 (moving and servo walls)
    if a grain moved > skin/2 (or a wall did): sort grains by cell, rebuild the half list,
                                  carry contact history through the old list, re-list near walls
    else if a grain moved > inner skin/2: re-list the inner pairs (those of the half list within
                                  r_i + r_j + inner skin, or touching), the only ones the pair pass tests
    mesh-wall forces -> per-grain rows       (parallel over grains, if there is a mesh)
    pair forces -> F, T of grain i (+ mesh + external); a row per pair for grain j
                                             (parallel over list rows, one writer per grain and per pair row)
    gather pair rows as j + planar walls + gravity -> F, T  (parallel, one writer per grain)
    v += dt/2 F/m ; w += dt/2 T/I ; clumps likewise   (second half kick)
    servo walls: velocity from the load they carry

The two half kicks of consecutive steps and the next drift are fused into the
gather pass inside :meth:`DEM.run` (two parallel regions per step for spheres);
the velocities are synchronised (whole-step) when ``run`` returns, so grains
may be inserted or removed, and a checkpoint written, between runs.
"""

from __future__ import annotations

import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass

import numba
import numpy as np

from ..config import Material, rayleigh_time, stability_limit
from . import _clump_kernels as CK
from . import _kernels as K
from . import _list_kernels as L
from . import _mesh_kernels as MK
from . import checkpoint as _checkpoint
from . import ledger as _ledger
from .clumps import Clumps, clump_rows
from .layout import OPTIONAL_ARRAYS, SPHERE_ARRAYS, hist_width
from .ledger import Ledger
from .meshwalls import TriangleWalls
from .walls import PeriodicBox, PlaneWalls, ServoWall, box_walls

__all__ = ["PlaneWalls", "DEM", "box_walls", "RunStats", "BlowUpError", "MAX_OVERLAP_FRACTION"]

MAX_OVERLAP_FRACTION = 0.05
"""A pair or wall overlap above this fraction of a diameter stops the run (contacts too soft or dt too large)."""

SERIAL_BELOW = 500
"""Systems of fewer spheres run their kernels on one thread: a parallel region costs a few
microseconds on an idle machine (more than the work of a few hundred grains) and a scheduler
time slice (milliseconds) on a loaded one. Results do not depend on the number of threads
(one writer per pair row)."""


@contextmanager
def threads_for(n: int):
    """One numba thread while fewer than ``SERIAL_BELOW`` grains (or cells of work) are handled, all of
    them otherwise; the previous count is restored on exit. Results do not depend on the thread count
    (one writer per element), only the time does."""
    threads = numba.get_num_threads()
    if n < SERIAL_BELOW:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(threads)


class BlowUpError(FloatingPointError):
    """The state went bad (NaN, a deep overlap, a grain outside the walls); the message says where."""


@dataclass
class RunStats:
    """What a run did: grains, steps, wall-clock seconds of the step loop, list rebuilds, contacts at the end."""

    n: int = 0
    steps: int = 0
    loop_seconds: float = 0.0
    rebuilds: int = 0
    inner_refreshes: int = 0
    pair_contacts: int = 0
    wall_contacts: int = 0
    mesh_contacts: int = 0

    @property
    def particle_steps_per_s(self) -> float:
        return self.n * self.steps / self.loop_seconds if self.loop_seconds > 0 else 0.0


_NONE3 = np.zeros((0, 3))  # "no per-grain external force" for the kernels


class DEM:
    """Soft-sphere DEM of one material: free spheres and rigid clumps in planar and mesh walls.

    Parameters
    ----------
    position, velocity, omega : (n, 3) float64 [m], [m/s], [rad/s] of the free spheres (n may be 0)
    radius : (n,) float64 [m]
    material : Material
    walls : PlaneWalls or None
    dt : float [s]
        Refused above the explicit stability limit (``config.stability_limit``);
        a warning above ``max_dt_fraction`` (0.2) of the Rayleigh time.
    mesh : TriangleWalls, optional
        Static triangle walls (e.g. the rough fracture walls).
    clumps : Clumps, optional
        Rigid multi-sphere grains (their spheres are listed after the free spheres).
    periodic : PeriodicBox, optional
    servo : ServoWall, optional
        One planar wall moved to hold a normal load.
    domain : TriangleWalls, optional
        A closed surface the grains must stay inside (refused if it does not close); a grain
        outside its bounding box stops the run, :meth:`escaped` counts grains outside it.
    skin : float [m]
        Neighbour-list skin (default: the smallest radius).
    gravity : (3,) [m/s²]
    min_radius : float [m], optional
        The smallest grain the DEM will hold (needed to start without grains: it sets the dt
        check, the skin and the cells; grains inserted later are checked against it).
    max_radius : float [m], optional
        The largest grain it will hold (sizes the cells and the mesh bins up front; a larger grain
        inserted later re-bins the mesh).
    """

    MAX_WALLS = 62  # walls are tracked per grain in a 64-bit mask
    INNER_FRACTION = 0.125
    """Inner skin of the pair pass's inner list (``_kernels.pair_forces``) over the list's skin. Only
    the time depends on it: a pair left out cannot touch before the next refresh."""
    MESH_SLOTS = 8  # mesh contacts one sphere may have at once (grows on overflow, up to MAX_MESH_SLOTS)
    MAX_MESH_SLOTS = 48

    def __init__(self, position, velocity, omega, radius, material: Material, walls: PlaneWalls | None, dt: float,
                 *, mesh: TriangleWalls | None = None, clumps: Clumps | None = None,
                 periodic: PeriodicBox | None = None, servo: ServoWall | None = None,
                 domain: TriangleWalls | None = None, skin: float | None = None,
                 gravity=(0.0, 0.0, -9.81), max_dt_fraction: float = 0.2, min_radius: float | None = None,
                 max_radius: float | None = None):
        if not isinstance(material, Material):
            raise TypeError(f"material must be a Material, got {type(material).__name__}")
        walls = PlaneWalls.none() if walls is None else walls
        if not isinstance(walls, PlaneWalls):
            raise TypeError(f"walls must be PlaneWalls or None, got {type(walls).__name__}")
        if len(walls) > self.MAX_WALLS:
            raise ValueError(f"{len(walls)} planar walls; at most {self.MAX_WALLS} are supported")
        if mesh is not None and not isinstance(mesh, TriangleWalls):
            raise TypeError(f"mesh must be TriangleWalls, got {type(mesh).__name__}")
        if servo is not None and not (0 <= servo.wall < len(walls)):
            raise ValueError(f"servo wall {servo.wall} must index one of the {len(walls)} planar walls")
        if domain is not None:
            domain.check_closed()
        self.domain = domain
        self._set_material(material)
        self.gravity = np.asarray(gravity, dtype=np.float64).reshape(3)
        self.mesh = mesh
        self.periodic = periodic
        self.period = np.zeros(3) if periodic is None else periodic.period
        self.servo = servo
        self.wall_p = walls.points.copy()
        self.wall_n = walls.normals.copy()
        self.wall_v = walls.velocities.copy()
        self.wall_ref = self.wall_p.copy()
        self.time = 0.0
        self.ledger = Ledger()
        self.next_pid = 0
        self.next_bid = 0
        self._empty_state()
        spheres = _ledger.sphere_rows(material, position, velocity, omega, radius)
        bodies = clump_rows(clumps, material.density) if clumps is not None and len(clumps) else None
        r_all = np.concatenate([spheres["radius"]] + ([bodies[1]["radius"]] if bodies else []))
        if r_all.size == 0 and min_radius is None:
            raise ValueError("a DEM without grains needs min_radius (the smallest grain it will hold) [m]")
        if min_radius is not None:
            if not min_radius > 0:
                raise ValueError(f"min_radius = {min_radius!r} must be > 0 [m]")
            r_all = np.append(r_all, float(min_radius))
        if max_radius is not None:
            if not max_radius > 0:
                raise ValueError(f"max_radius = {max_radius!r} must be > 0 [m]")
            r_all = np.append(r_all, float(max_radius))
        r_min = float(r_all.min())
        t_r = rayleigh_time(r_min, material)
        limit = stability_limit(r_min, material, MAX_OVERLAP_FRACTION)
        if not (dt > 0 and dt < limit):
            raise ValueError(
                f"dt = {dt!r} s must lie in (0, {limit:.4g} s): the explicit stability limit of the stiffest "
                f"contact (0.2 x Rayleigh time is {0.2 * t_r:.4g} s)"
            )
        if dt > max_dt_fraction * t_r:
            warnings.warn(f"dt = {dt:.4g} s is {dt / t_r:.2f} of the Rayleigh time (above {max_dt_fraction}): "
                          "contacts may be under-resolved", stacklevel=2)
        self.dt = float(dt)
        self.skin = float(r_min if skin is None else skin)
        if not self.skin > 0:
            raise ValueError(f"skin = {skin!r} must be > 0 [m]")
        self._r_max = float(r_all.max())
        if mesh is not None:
            self._bin_mesh()
        _ledger.append_rows(self, spheres, bodies)
        self._rebuild(None)
        self._forces()
        self._mark_external()

    def _set_material(self, material: Material) -> None:
        self.material = material
        self._law = (material.y_star, material.g_star, material.beta, material.friction,
                     material.rolling_friction, material.rolling_code, material.cohesion_energy_density)
        self._hist_width = hist_width(material)

    def _admit_radii(self, radius) -> None:
        """Check grains about to be inserted against dt; a larger grain than any before re-bins the mesh."""
        r_min = float(np.min(radius))
        if not self.dt < stability_limit(r_min, self.material, MAX_OVERLAP_FRACTION):
            raise ValueError(f"radius {r_min:.4g} m is too small for dt = {self.dt:.4g} s (explicit stability limit)")
        if np.max(radius) > self._r_max:
            self._r_max = float(np.max(radius))
            if self.mesh is not None:
                self._bin_mesh()

    @property
    def fext(self) -> np.ndarray:
        """(n, 3) float64 [N]: external force on each sphere (storage order; e.g. the fluid's), acting
        from the next :meth:`run` on. Allocated, with :attr:`text`, on first access: a DEM whose
        grains feel no external force spends no memory on it."""
        self._allocate_external()
        return self._fext

    @property
    def text(self) -> np.ndarray:
        """(n, 3) float64 [N m]: external torque on each sphere (see :attr:`fext`)."""
        self._allocate_external()
        return self._text

    def _allocate_external(self) -> None:
        if self._fext is None:
            self._fext, self._text = np.zeros((self.n, 3)), np.zeros((self.n, 3))

    def _mark_external(self) -> None:
        """Remember the external forces the stored ``force``/``torque`` hold (see :meth:`run`)."""
        # no copy while there are none (the common case: no memory per grain spent on it)
        has = self._fext is not None
        self._fext_in = self._fext.copy() if has and self._fext.any() else None
        self._text_in = self._text.copy() if has and self._text.any() else None

    # ------------------------------------------------------------ building

    def _empty_state(self) -> None:
        s = self.MESH_SLOTS if self.mesh is not None else 0
        z3 = np.zeros((0, 3))
        self.pos, self.vel, self.omega, self.force, self.torque = (z3.copy() for _ in range(5))
        self._fext = self._text = None
        self.radius, self.mass, self.inertia = np.zeros(0), np.zeros(0), np.zeros(0)
        self.pid = np.zeros(0, np.int64)
        self.body = np.zeros(0, np.int64)
        self.wnear = np.zeros(0, np.int64)
        self.wstart = np.zeros(1, np.int64)
        self.whist = np.zeros((0, self._hist_width))
        self.wtouch = np.zeros(0, np.uint8)
        self.mkey = np.full((0, s), -1, np.int64)
        self.mhist = np.zeros((0, s, 6))
        self.mnorm = np.zeros((0, s, 3))
        self.bpos, self.bvel, self.bL = z3.copy(), z3.copy(), z3.copy()
        self.bq = np.zeros((0, 4))
        self.bmass = np.zeros(0)
        self.bvolume = np.zeros(0)
        self.bmoments = z3.copy()
        self.bstart = np.zeros(1, np.int64)
        self.bmember = np.zeros(0, np.int64)
        self.boffset = z3.copy()
        self.bid = np.zeros(0, np.int64)
        self.btag = np.zeros(0, np.int64)  # a label the caller may give each clump (-1: none)
        self.bfext = np.zeros((0, 6))
        self.n = 0

    def _bin_mesh(self) -> None:
        m = self.mesh
        pad = self._r_max + self.skin
        lo = m.vertices.min(axis=0) - pad
        hi = m.vertices.max(axis=0) + pad
        cell = max(2.0 * self._r_max + self.skin, float((hi - lo).max()) / 256.0)
        dims = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64))
        self._mesh_grid = (lo, cell, dims)
        self._mesh_cells = MK.bin_triangles(m.vertices, m.faces, lo, cell, dims, pad)

    # ---------------------------------------------------------------- list

    def _wrap(self) -> None:
        if self.periodic is None:
            return
        lo, per = self.periodic.lo, self.period
        for a in range(3):
            if per[a] > 0:
                self.pos[:, a] = lo[a] + np.mod(self.pos[:, a] - lo[a], per[a])
                if len(self.bpos):
                    self.bpos[:, a] = lo[a] + np.mod(self.bpos[:, a] - lo[a], per[a])

    def _rebuild(self, old=None) -> None:
        """Sort grains by cell, rebuild the half list, carry the history (see module docstring).

        ``old``: (pid, start, nbr, hist) of the list to carry the history from; by default the
        current one (an insertion or removal passes the list from before it changed the rows).
        """
        if old is None and hasattr(self, "start"):
            old = (self.pid, self.start, self.nbr, self.hist)
        self._wrap()
        cell = 2.0 * self._r_max + self.skin
        lo, hi = L.bounds(self.pos) if self.n else (np.zeros(3), np.zeros(3))
        lo, hi = lo - 1e-12, hi + 1e-12
        dims = np.maximum(1, np.ceil((hi - lo) / cell).astype(np.int64))
        for a in range(3):
            if self.period[a] > 0:
                lo[a] = self.periodic.lo[a]
                dims[a] = int(self.period[a] // cell)
                if dims[a] < 3:
                    raise ValueError(f"periodic axis {'xyz'[a]} is {self.period[a]:.4g} m long: it must hold 3 "
                                     f"neighbour cells of {cell:.4g} m (2 r_max + skin)")
        order, cid = L.cell_order(self.pos, lo, cell, dims)
        # what is rebuilt below is freed before the new list exists (the old list's rows and
        # history stay until the history is carried)
        self.jrow = self.jtouch = self._slot = self.rstart = self.rpos = self.touch = None
        self._ilist = None
        old_index = None
        if old is not None and old[2].size:  # storage row of each grain id in the old list
            old_index = np.full(max(self.next_pid, 1), -1, np.int64)
            old_index[old[0]] = np.arange(old[0].size)
        self._permute(order)
        if self.bmember.size:
            inverse = np.empty(self.n, np.int64)
            inverse[order] = np.arange(self.n)
            self.bmember = np.ascontiguousarray(inverse[self.bmember])
        # walls within reach before the next rebuild (grains and walls move < skin/2 until then), and
        # the walls a grain still touches (so their history is cleared when it leaves)
        self.wnear, self.wstart, self.whist, self.wtouch = L.wall_rows(
            order, self.wnear, self.wstart, self.whist, self.wtouch, self.pos, self.radius, self.skin, self.wall_p,
            self.wall_n, True)
        start, nbr, rstart, rpos = L.build_half_list(self.pos, self.radius, self.skin, lo, cell, dims, cid,
                                                      self.body, self.period)
        # (kept buffers, not new arrays: no pages to fault in at each rebuild; the old history is in
        # the other of the two history buffers)
        in_a = old is not None and old[3].base is getattr(self, "_bufs", {}).get("hist_a")
        hist = self._rows("hist_b" if in_a else "hist_a", nbr.size, (self._hist_width,), np.float64, zero=True)
        touch = self._rows("touch", nbr.size, (), np.uint8, zero=True)
        if old_index is not None:
            L.carry_history(old_index, old[1], old[2], old[3], self.pid, start, nbr, hist, touch)
        old = old_index = None
        self.start, self.nbr = start, nbr
        self.hist = hist
        # a carried history means the pair was touching: it counts until it separates
        self.touch = touch
        self._layout(rstart, rpos)
        if getattr(self, "ref", None) is None or self.ref.shape != self.pos.shape:
            self.ref = self.pos.copy()
        else:  # (in place: no new pages at each rebuild)
            self.ref[...] = self.pos
        self.wall_ref = self.wall_p.copy()
        self._refresh_inner()
        if self.mesh is not None:
            lo_m, cell_m, dims_m = self._mesh_grid
            m = self.mesh
            self.tstart, self.tlist = MK.near_triangles(self.pos, self.radius, self.skin, m.vertices, m.faces,
                                                        m.face_points, m.face_normals, lo_m, cell_m, dims_m,
                                                        *self._mesh_cells)
        else:
            self.tstart, self.tlist = np.zeros(1, np.int64), np.zeros(0, np.int64)  # not read without a mesh

    def _permute(self, order) -> None:
        """Per-sphere arrays in the storage order ``order`` (new row i = old row ``order[i]``), in place
        through one kept scratch buffer: no new arrays (and no heap left fragmented) at each rebuild.
        (Serial: a parallel pass per array would be twenty parallel regions a rebuild, each a
        scheduler time slice on a loaded machine.)"""
        arrays = [getattr(self, a) for a in SPHERE_ARRAYS + OPTIONAL_ARRAYS]
        arrays = [a for a in arrays if a is not None and a.size]
        if not arrays:
            return
        scratch = self._rows("permute", max(a.nbytes for a in arrays), (), np.uint8)
        for a in arrays:
            tmp = scratch[:a.nbytes].view(a.dtype).reshape(a.shape)
            np.take(a, order, axis=0, out=tmp)
            a[...] = tmp

    def _rows(self, key: str, rows: int, tail: tuple, dtype, zero: bool = False) -> np.ndarray:
        """A C-contiguous (rows,) + tail array of ``dtype``: the first rows of a buffer kept under
        ``key`` (grown by a quarter more than asked when too small), zeroed if ``zero``. Valid until
        the next call with the same key; what it held before is not kept."""
        if not hasattr(self, "_bufs"):
            self._bufs = {}
        buf = self._bufs.get(key)
        if buf is None or buf.shape[0] < rows or buf.shape[1:] != tail or buf.dtype != dtype:
            buf = np.empty((max(rows + rows // 4, 16),) + tail, dtype)
            self._bufs[key] = buf
        out = buf[:rows]
        if zero:
            out.fill(0)
        return out

    def _layout(self, rstart, rpos) -> None:
        """The reverse index and the per-pair force rows of the current list, and the mesh scratch."""
        self.rstart, self.rpos = rstart, rpos
        p = self.nbr.size
        self.jrow = self._rows("jrow", p, (6,), np.float64, zero=True)  # zero: no pair touches until a pair pass says so
        self.jtouch = self._rows("jtouch", p, (), np.uint8)  # touch in the order of the rows
        self.jtouch[rpos] = self.touch
        # pair-pass scratch: touching pairs, compacted (2, p)
        self._slot = self._rows("slot", 2 * p, (), np.int32).reshape(2, p)
        self._ilist = self._rows("ilist", p, (), np.int32)  # the inner list (filled by _refresh_inner)
        self._icount = np.empty(self.n, np.int32)
        self._iblock = np.empty((self.n + K.ROW_BLOCK - 1) // K.ROW_BLOCK, np.int64)
        # the passes' work per block in the last step (they share their blocks among the threads by it);
        # kept through a rebuild: the bed changes little from one list to the next
        for name, rows in (("_pair_work", K.ROW_BLOCK), ("_gather_work", K.GATHER_BLOCK)):
            blocks = (self.n + rows - 1) // rows
            if getattr(self, name, None) is None or getattr(self, name).size != blocks:
                setattr(self, name, np.zeros(blocks, np.int64))
        if getattr(self, "_scratch", None) is None:  # (the pair pass's and the planar walls' staged blocks)
            self._scratch = np.empty((numba.config.NUMBA_NUM_THREADS, K.pair_scratch_size()))
            self._wslot = np.empty((numba.config.NUMBA_NUM_THREADS, 3, K.LAW_BLOCK), np.uint64)
        self._mkey_new = np.full_like(self.mkey, -1)
        self._mhist_new = np.zeros_like(self.mhist)
        self._mnorm_new = np.zeros_like(self.mnorm)
        self._mgap = np.zeros(self.mkey.shape)
        if self.mesh is not None:  # external plus mesh-wall forces, written by each force pass
            self.fadd, self.tadd = np.zeros((self.n, 3)), np.zeros((self.n, 3))

    def _refresh_inner(self) -> None:
        """Have the next pair pass list the inner pairs again (``_kernels.pair_forces``): after a
        rebuild, a restore, or a drift of some grain beyond half the inner skin since the last
        listing (``_inner_trigger``).

        Why results do not depend on when this runs: a pair outside the inner list was at least the
        inner skin apart when listed and does not touch (``touch`` 0) after that pass; until the
        next listing each grain moves at most half the inner skin, so the pair stays apart, and a
        pass over all listed pairs would have left it as it is. So the forces, ``touch`` and the
        histories are those of a pass over all listed pairs, in the same order."""
        self._relist = True
        if getattr(self, "iref", None) is None or self.iref.shape != self.pos.shape:
            self.iref = self.pos.copy()  # (positions at the listing: the drift measures from them)
        else:
            self.iref[...] = self.pos

    @property
    def _inner_trigger(self) -> float:
        """Twice the drift that triggers a refresh of the inner list [m]: the inner skin less 1e-6
        of it (a margin far above the rounding of positions, so that the argument of
        ``_refresh_inner`` holds in floating point)."""
        return self.INNER_FRACTION * self.skin * (1.0 - 1e-6)

    # -------------------------------------------------------------- forces

    def _forces(self, half: float = 0.0) -> tuple[int, int, int, bool, bool]:
        """Forces at the current positions, then the kick by ``half`` (and the drift when ``half == 1``).
        Returns (pair, wall, mesh contacts, the list must be rebuilt, the inner list refreshed)."""
        y_star, g_star, beta, mu, mu_r, roll, k_coh = self._law
        fext = _NONE3 if self._fext is None else self._fext
        text = _NONE3 if self._text is None else self._text
        fadd, tadd = (fext, text) if self.mesh is None else (self.fadd, self.tadd)
        mc = 0
        if self.mesh is not None:
            m = self.mesh
            while True:
                mc, over = MK.mesh_wall_forces(self.pos, self.vel, self.omega, self.radius, self.mass, self.tstart,
                                               self.tlist, m.vertices, m.faces, m.tri_edges, m.edge_vertices,
                                               m.face_points, m.face_normals, self.mkey, self.mhist, self.mnorm,
                                               self._mkey_new, self._mhist_new, self._mnorm_new, self._mgap,
                                               fadd, tadd, fext, text,
                                               y_star, g_star, beta, mu, mu_r, roll, k_coh, self.dt)
                if not over:
                    break
                self._grow_mesh_slots(over)  # the pass only read the old slots: redo it with room
            self.mkey, self._mkey_new = self._mkey_new, self.mkey
            self.mhist, self._mhist_new = self._mhist_new, self.mhist
            self.mnorm, self._mnorm_new = self._mnorm_new, self.mnorm
        # pairs as i, plus fadd/tadd, into force/torque; pairs as j into jrow (each thread a run of blocks)
        parts = numba.get_num_threads()
        pc = K.pair_forces(self.pos, self.vel, self.omega, self.radius, self.mass, self.start, self.nbr, self.rpos,
                           self.hist, self.touch, self._ilist, self._icount, self._iblock, self._relist,
                           self.INNER_FRACTION * self.skin, fadd, tadd, self.force, self.torque, self.jrow, self.jtouch,
                           self._slot, self._scratch, self._pair_work, parts, y_star, g_star, beta, mu, mu_r, roll,
                           k_coh, self.period, self.dt)
        self._relist = False
        servo = -1 if self.servo is None else self.servo.wall
        wc, far, near, load = K.gather_and_kick(self.pos, self.vel, self.omega, self.radius, self.mass, self.inertia,
                                          self.body, self.rstart, self.jrow, self.jtouch, self.wall_p, self.wall_n,
                                          self.wall_v, self.wnear, self.wstart, self.whist, self.wtouch, self.force,
                                          self.torque, self.gravity, self._scratch, self._wslot, self._gather_work,
                                          parts, y_star, g_star, beta, mu, mu_r, roll, k_coh, servo, self.dt, half,
                                          self.ref, self.skin, self.iref, self._inner_trigger)
        if len(self.bmass):
            f, e = self._clump_step(half, half == 1.0)
            far += f
            near += e
        if self.servo is not None:
            self.servo_load = float(load)
            self.wall_v[servo] = self.servo.speed(load) * self.wall_n[servo]
        if half == 1.0:
            far += self._drift_walls()
        return int(pc), int(wc), int(mc), far > 0, near > 0

    def _grow_mesh_slots(self, over: int) -> None:
        """Double the mesh-contact slots per grain (a grain in a finely meshed pit touches many faces)."""
        s = self.mkey.shape[1]
        if 2 * s > self.MAX_MESH_SLOTS:
            raise BlowUpError(f"{over} mesh contacts beyond the {s} slots of a grain (the most is "
                              f"{self.MAX_MESH_SLOTS}): grains are jammed into a mesh corner (dt too large, or the "
                              "mesh much finer than the grains)")
        n = self.n
        for name, fill in (("mkey", -1), ("mhist", 0.0), ("mnorm", 0.0)):
            old = getattr(self, name)
            new = np.full((n, 2 * s) + old.shape[2:], fill, dtype=old.dtype)
            new[:, :s] = old
            setattr(self, name, new)
        self._mkey_new = np.full_like(self.mkey, -1)
        self._mhist_new = np.zeros_like(self.mhist)
        self._mnorm_new = np.zeros_like(self.mnorm)
        self._mgap = np.zeros(self.mkey.shape)

    def _clump_step(self, half: float, move: bool) -> tuple[int, int]:
        return CK.clump_step(self.pos, self.vel, self.omega, self.force, self.torque, self.bstart, self.bmember,
                             self.boffset, self.bpos, self.bvel, self.bq, self.bL, self.bmass, self.bmoments,
                             self.bfext, self.gravity, self.period, self.dt, half, move, self.ref, self.skin,
                             self.iref, self._inner_trigger)

    def _drift_walls(self) -> int:
        """Move the planar walls by ``dt v``; 1 if one moved more than skin/2 since the last rebuild."""
        if not len(self.wall_p) or not np.any(self.wall_v):
            return 0
        self.wall_p += self.dt * self.wall_v
        moved = np.sum((self.wall_p - self.wall_ref) ** 2, axis=1)
        return int(np.any(moved > 0.25 * self.skin**2))

    # ----------------------------------------------------------------- run

    def health(self) -> str | None:
        """A diagnostic if the state is bad (NaN, overlap > 5 % of a diameter, grain outside a wall), else None."""
        if not (np.all(np.isfinite(self.pos)) and np.all(np.isfinite(self.vel)) and np.all(np.isfinite(self.omega))):
            bad = int(np.nonzero(~np.isfinite(self.pos).all(axis=1) | ~np.isfinite(self.vel).all(axis=1))[0][0])
            return f"grain {int(self.pid[bad]) + 1} has a NaN or infinite position or velocity"
        if self.n == 0:
            return None
        if self.nbr.size:  # (kernels: no temporaries of the size of the list)
            k, i, overlap = K.worst_pair_overlap(self.pos, self.radius, self.start, self.nbr, self.period)
            if overlap > MAX_OVERLAP_FRACTION:
                return (f"grains {int(self.pid[i]) + 1} and {int(self.pid[self.nbr[k]]) + 1} overlap by "
                        f"{overlap:.3g} of a diameter (> {MAX_OVERLAP_FRACTION}): dt too large or contacts too soft")
        if getattr(self, "domain", None) is not None:
            lo = self.domain.vertices.min(axis=0)
            hi = self.domain.vertices.max(axis=0)
            out = np.nonzero(np.any((self.pos < lo) | (self.pos > hi), axis=1))[0]
            if out.size:
                return (f"grain {int(self.pid[out[0]]) + 1} left the domain (at {self.pos[out[0]].tolist()} m, "
                        f"outside {lo.tolist()}..{hi.tolist()}); {out.size} grains outside")
        if len(self.wall_p):
            i, w, depth, dist = K.worst_wall_depth(self.pos, self.radius, self.wall_p, self.wall_n)
            if dist < 0:
                return f"grain {int(self.pid[i]) + 1} is outside wall {w} (at {self.pos[i].tolist()} m)"
            if depth > MAX_OVERLAP_FRACTION:
                return f"grain {int(self.pid[i]) + 1} overlaps wall {w} by {depth:.3g} of a diameter"
        return None

    def run(self, n_steps: int, *, progress=None, check_every: int = 1000) -> RunStats:
        """Advance ``n_steps`` steps; velocities are whole-step values on return."""
        if int(n_steps) != n_steps or n_steps < 0:
            raise ValueError(f"n_steps = {n_steps!r} must be an integer >= 0")
        with self._threads():
            return self._run(int(n_steps), progress, check_every)

    def _threads(self):
        """One thread for small systems (see ``SERIAL_BELOW``), all of them otherwise."""
        return threads_for(self.n)

    def _run(self, n_steps: int, progress, check_every: int) -> RunStats:
        stats = RunStats(n=self.n)
        if n_steps == 0:
            return stats
        t0 = time.perf_counter()
        # external forces set since the last force pass act from this step's first half kick on
        for stored, now, total in ((self._fext_in, self._fext, self.force), (self._text_in, self._text, self.torque)):
            if stored is not None:
                total += now - stored
            elif now is not None and now.any():
                total += now
        K.kick(self.vel, self.omega, self.force, self.torque, self.mass, self.inertia, self.body, self.dt, 0.5)
        far, near = K.drift(self.pos, self.vel, self.body, self.dt, self.ref, self.skin, self.iref,
                            self._inner_trigger)
        if len(self.bmass):
            f, e = self._clump_step(0.5, True)
            far = f > 0 or far
            near = e > 0 or near
        far = self._drift_walls() > 0 or far
        pc = wc = mc = 0
        for step in range(int(n_steps)):
            if far:
                self._rebuild()  # (the inner list with it)
                stats.rebuilds += 1
            elif near:
                self._refresh_inner()
                stats.inner_refreshes += 1
            last = step == n_steps - 1
            # not last: the kick is fused with the next step's half kick and its drift
            pc, wc, mc, far, near = self._forces(0.5 if last else 1.0)
            if progress is not None and (step + 1) % 1000 == 0:
                progress(step + 1)
            if (step + 1) % check_every == 0 and not last:
                problem = self.health()
                if problem:
                    raise BlowUpError(f"step {step + 1} of {n_steps}: {problem}")
        self._mark_external()
        self.time += n_steps * self.dt
        stats.steps = int(n_steps)
        stats.loop_seconds = time.perf_counter() - t0
        stats.pair_contacts, stats.wall_contacts, stats.mesh_contacts = pc, wc, mc
        problem = self.health()
        if problem:
            raise BlowUpError(f"after {n_steps} steps: {problem}")
        return stats

    def escaped(self) -> int:
        """Grains (sphere centres) outside the closed ``domain`` surface (0 without one)."""
        if self.domain is None:
            return 0
        return int(np.sum(~self.domain.contains(self.pos)))

    # ------------------------------------------------- insertion and removal

    @property
    def n_grains(self) -> int:
        """Grains present: free spheres plus clumps."""
        return int(np.sum(self.body < 0)) + int(len(self.bmass))

    def insert_spheres(self, position, velocity, omega, radius) -> None:
        """Add free spheres (between runs); they count as inserted in the ledger (see :mod:`.ledger`)."""
        _ledger.insert_spheres(self, position, velocity, omega, radius)

    def insert_clumps(self, clumps: Clumps, *, tag=None) -> None:
        """Add rigid clumps (between runs); ``tag`` (m,) int labels them in ``btag`` (kept through
        removals and checkpoints; e.g. which template each came from)."""
        _ledger.insert_clumps(self, clumps, tag=tag)

    def remove_in_box(self, lo, hi, name: str = "outlet") -> int:
        """Remove the grains whose centre (a clump's centre of mass) lies in the box ``[lo, hi]``;
        counted under ``name`` in the ledger. Returns how many grains were removed."""
        return _ledger.remove_in_box(self, lo, hi, name)

    def remove(self, spheres_mask, clumps_mask=None, name: str = "removed") -> int:
        """Remove free spheres (mask over storage rows; rows of clumps are ignored) and clumps (mask over clumps)."""
        return _ledger.remove(self, spheres_mask, clumps_mask, name)

    # -------------------------------------------------------- checkpoints

    def save_checkpoint(self, path) -> None:
        """Everything the next step reads, written atomically (``.npz``); :meth:`load_checkpoint` resumes
        bit-identically (see :mod:`.checkpoint`)."""
        _checkpoint.save_checkpoint(self, path)

    @classmethod
    def load_checkpoint(cls, path, material: Material, *, mesh: TriangleWalls | None = None,
                        periodic: PeriodicBox | None = None, servo: ServoWall | None = None,
                        domain: TriangleWalls | None = None) -> "DEM":
        """A DEM continued from :meth:`save_checkpoint` (give the same material, mesh, periodic box, servo)."""
        self = cls.__new__(cls)
        _checkpoint.restore_checkpoint(self, path, material, mesh=mesh, periodic=periodic, servo=servo, domain=domain)
        return self

    # ------------------------------------------------------------- output

    def state_by_id(self) -> dict:
        """Sphere arrays in original sphere order (id 1..n; a clump's spheres follow the free spheres)."""
        inv = np.argsort(self.pid)
        return {
            "id": self.pid[inv] + 1,
            "position": self.pos[inv],
            "velocity": self.vel[inv],
            "omega": self.omega[inv],
            "radius": self.radius[inv],
            "clump": self.body[inv],
        }

    def grains(self) -> dict:
        """One row per grain (free sphere or clump): position (a clump's centre of mass) [m],
        velocity [m/s], mass [kg], equivalent radius [m] (of the sphere of equal volume), clump (bool)."""
        free = self.body < 0
        r_eq = np.cbrt(3.0 * self.bvolume / (4.0 * np.pi))
        return {
            "position": np.concatenate([self.pos[free], self.bpos]),
            "velocity": np.concatenate([self.vel[free], self.bvel]),
            "mass": np.concatenate([self.mass[free], self.bmass]),
            "radius": np.concatenate([self.radius[free], r_eq]),
            "clump": np.concatenate([np.zeros(int(free.sum()), bool), np.ones(len(self.bmass), bool)]),
        }

    def kinetic_energy(self) -> tuple[float, float]:
        """Translational and rotational kinetic energy of the grains [J]."""
        free = self.body < 0
        et = (0.5 * np.sum(self.mass[free, None] * self.vel[free] ** 2)
              + 0.5 * np.sum(self.bmass[:, None] * self.bvel**2))
        er = 0.5 * np.sum(self.inertia[free, None] * self.omega[free] ** 2)
        if len(self.bmass):
            er += 0.5 * float(np.sum(self.bL * self.omega[self.bmember[self.bstart[:-1]]]))
        return float(et), float(er)

