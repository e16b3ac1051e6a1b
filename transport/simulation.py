"""A coupled run: proppant injected into a fracture, carried by the gap-averaged flow, settling on the walls.

The step order, once (STYLE.md principle 6)::

    Simulation.step():                        (one fluid step = n_sub DEM steps)
        couple():
          loc <- fluid.locate(grains)          (gap: nearest mid-surface cell and the distance from the
                                                mid-surface; volume: the kernel matrix W of coupling.exchange)
          void fraction per cell <- fluid.spread(loc, V_p)  -> fluid ; alpha at the grains <- fluid.gather
          u_f at each grain <- fluid.velocity_at(loc)   (gap: parabolic profile across the local aperture;
                                                          volume: W U, the adjoint of the spread)
          K <- Di Felice (spheres) / Hölzer–Sommerfeld (clumps, at the volume-equivalent sphere)
          [fluid.lift] L, T <- Saffman–Mei + Magnus lift, rotational drag torque, from
                              fluid.vorticity_at(loc) and the grains' spin
          explicit (gap):       fluid source <- -spread(loc, K (u_f - u_p) + L)
                                [gap_closure "brinkman"] fluid β <- spread(loc, K) / V, for its λ
          implicit (volume):    fluid K_imp = W.T K / V, S_exp = W.T (K u_p - L) / V   (seed 004 eqs. 4–5)
        [n_sub "auto"] n_sub <- transport.substeps: the flow's Courant number, the drag's relaxation times
        fluid.step(n_sub dt)
        apply_fluid_forces():
          exchange <- K (u_f - u_p) + L        (implicit: u_f <- fluid.velocity_at(loc) after the step)
          DEM external force <- exchange - rho_f V_p g (buoyancy) ; torque <- T   (held over the sub-steps)
        dem.run(n_sub)
        grains beyond an outlet          -> removed, counted per outlet
        injector: clean volume pumped    -> new grains placed in the inlet slab

Either split balances the momentum exchange exactly: the DEM applies an external force set before
``run`` from the first half kick on, so the grains receive ``n_sub dt_DEM sum exchange``, and the fluid's
source integrates to minus that (``transport.coupling.exchange``; the implicit split holds because the
grains see the gathered ``W U`` of the velocity the fluid step ended with).

Outputs are data, not scattered ``if``s: :class:`Every` triggers decide when
a time-series row, a snapshot and a checkpoint are due.

The fluid sits behind :mod:`transport.fluid_models` (the gap-averaged model on
the mid-surfaces, or the 3-D volume-averaged one); neither pressure carries a
hydrostatic head, so buoyancy ``-rho_f V g`` is applied explicitly and only
once; with ``pressure_force`` the grains also get model A's pressure-gradient force of the dynamic
pressure, ``-V_p grad p`` at the grain (the kernel mean, as the velocity), from the pressure the fluid
step ended with. It is not part of the exchange: the fluid's source holds the drag (and lift) only,
and its ``-alpha grad p`` is the rest of the pressure's force on the mixture.
Lift and torque on a clump are those of its volume-equivalent sphere at its centre, spinning with the
body (the correlations are for spheres: an approximation, off unless ``lift`` is on).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from .coupling.drag import drag_coefficients
from .coupling.lift import LiftRange, lift_range, sphere_lift
from .coupling.shape import clump_drag_coefficients, clump_shape_factors
from .dem import DEM, Clumps, TriangleWalls, builtin_template
from .dem.insertion import FaceInserter
from .injection import Injector
from .io.atomic import write_atomic
from .metrics import FractureLayout
from .substeps import GROWTH, SubSteps, auto_sub_steps

__all__ = ["Every", "Domain", "Simulation"]


@dataclass
class Every:
    """A trigger: due at ``0, interval, 2 interval, ...`` of simulated time (``interval`` [s], > 0)."""

    interval: float
    next_time: float = 0.0

    def due(self, t: float) -> bool:
        if t + 1e-12 >= self.next_time:
            self.next_time = (math.floor((t + 1e-12) / self.interval) + 1) * self.interval
            return True
        return False


@dataclass(frozen=True)
class Domain:
    """What a run needs of the geometry, as plain arrays (built at the CLI edge from roughfrac).

    walls : TriangleWalls, the fracture walls (inlet and outlets open)
    layout : FractureLayout, the segments (for outlets and metrics)
    inlet : FaceInserter, the slab behind the inlet face where grains enter
    """

    walls: TriangleWalls
    layout: FractureLayout
    inlet: FaceInserter

    def outlet_of(self, position) -> np.ndarray:
        """For each grain: -1 inside, else the index into ``outlets`` of the end it left through."""
        lay = self.layout
        p = np.asarray(position, float)
        out = np.full(len(p), -1, np.int64)
        out[p[:, 0] < 0] = 0  # back out of the inlet
        main_end = p[:, 0] > lay.main_length
        if lay.branch_length > 0:
            a = np.deg2rad(lay.angle_deg)
            rel = p[:, :2] - np.array([lay.position * lay.main_length, 0.0])
            s = rel @ np.array([np.cos(a), np.sin(a)])
            t = rel @ np.array([-np.sin(a), np.cos(a)])
            wing = lay.segment_length("branch_1")
            in_branch = np.abs(t) < lay.branch_aperture
            out[in_branch & (s > wing)] = 2
            if lay.layout == "x":
                out[in_branch & (s < -wing)] = 3
            main_end &= ~in_branch
        out[main_end] = 1
        return out

    @property
    def outlets(self) -> tuple:
        names = ["inlet", "outlet_main"]
        if self.layout.branch_length > 0:
            names.append("outlet_branch_1")
            if self.layout.layout == "x":
                names.append("outlet_branch_2")
        return tuple(names)


class Simulation:
    """Grains in the gap-averaged flow of a fracture (see the module docstring for the step).

    Parameters
    ----------
    dem : DEM (may start with one parked grain; see ``transport.cli``)
    fluid : GapModel or VolumeModel (``transport.fluid_models``)
    domain : Domain
    injector : Injector
    clean_rate : float [m³/s], clean fluid pumped
    rho_f, mu_f : fluid density [kg/m³] and viscosity [Pa s]
    n_sub : int, DEM steps per fluid step, or ``"auto"``: chosen before each fluid step from the flow's Courant
        number and the drag's relaxation times (``transport.substeps``), at most ``max_sub``
    max_sub : int, with ``"auto"``: the most DEM steps a fluid step may hold (default: no cap but the run's end)
    rng : numpy Generator (placement of new grains)
    min_void_fraction : float, floor of the cell void fraction passed to the fluid (a bed's ~0.4)
    inlet_speed : float [m/s], the speed of new grains along the inlet normal
    lift : bool, Saffman–Mei and Magnus lift and the rotational drag torque on the grains (``[fluid] lift``)
    pressure_force : bool, model A's pressure-gradient force of the dynamic pressure, ``-V_p grad p`` at the
        grains, beside the buoyancy (``[fluid] pressure_force``; default False: drag and buoyancy only)
    """

    def __init__(self, dem: DEM, fluid, domain: Domain, injector: Injector, *, clean_rate: float,
                 rho_f: float, mu_f: float, n_sub, rng: np.random.Generator, min_void_fraction: float = 0.35,
                 inlet_speed: float = 0.0, lift: bool = False, pressure_force: bool = False,
                 max_sub: int | None = None):
        self.auto = isinstance(n_sub, str) and n_sub == "auto"
        if not self.auto and (isinstance(n_sub, str) or int(n_sub) != n_sub or n_sub < 1):
            raise ValueError(f"n_sub = {n_sub!r} must be an integer >= 1 or 'auto'")
        if max_sub is not None and (int(max_sub) != max_sub or max_sub < 1):
            raise ValueError(f"max_sub = {max_sub!r} must be an integer >= 1 (or None: no cap)")
        self.dem, self.fluid, self.domain, self.injector = dem, fluid, domain, injector
        self.clean_rate, self.rho_f, self.mu_f = float(clean_rate), float(rho_f), float(mu_f)
        self.n_sub = 1 if self.auto else int(n_sub)  # with "auto": the last fluid step's (sub_steps())
        self.max_sub = None if max_sub is None else int(max_sub)
        self.last_choice = None  # with "auto": the last step's transport.substeps.SubSteps
        self.rng = rng
        self.min_void_fraction = float(min_void_fraction)
        self.inlet_speed = float(inlet_speed)
        if not isinstance(lift, (bool, np.bool_)):
            raise TypeError(f"lift = {lift!r} must be True or False")
        self.lift = bool(lift)
        if not isinstance(pressure_force, (bool, np.bool_)):
            raise TypeError(f"pressure_force = {pressure_force!r} must be True or False")
        self.pressure_force = bool(pressure_force)
        self._held = None  # what couple() hands apply_fluid_forces() within one step
        self._hint = None  # last step's cell of each grain (a hint for locate; any value is safe)
        self._candidates = None  # the volume model's kernel candidate lists (a shortcut; any value is safe)
        self._slot_pid = None  # the grain id in each DEM slot when the two above were made
        self.lift_range = LiftRange(0, 0, 0, 0)  # lift evaluations outside their correlations' fitted ranges
        self.last_exchange = None  # (n, 3) [N], the fluid force on the grains besides buoyancy, last step
        self.pending = {"diameter": np.zeros(0), "shape": np.zeros(0, np.int64)}
        self.time = 0.0
        self.exited = {name: 0 for name in domain.outlets}
        self._templates = {}
        self._phi = []

    @property
    def dt(self) -> float:
        """The fluid step [s] (``n_sub`` DEM steps; with ``"auto"``, the last step's)."""
        return self.n_sub * self.dem.dt

    def steps_left(self, end: float) -> int:
        """Fluid steps (fixed ``n_sub``) or DEM steps (``"auto"``) left before time ``end`` [s]: the run goes on
        while this is > 0. A fixed step ends on the fluid step nearest ``end``, the chosen ones on the DEM step."""
        if self.auto:
            return int(round((end - self.time) / self.dem.dt))
        return int(round(end / self.dt)) - int(round(self.time / self.dt))

    def sub_steps(self, until: float | None = None) -> SubSteps:
        """The DEM steps of the coming fluid step with ``"auto"``, from the flow and the drag ``couple()`` has just
        set (``transport.substeps``): the fluid's Courant number per second, the grains' shortest ``m_p / K_p``
        and, where the fluid takes the drag explicitly, its cells' shortest ``rho_f alpha V / sum K``; capped by
        ``max_sub`` and by the DEM steps left before ``until`` [s]."""
        cap = self.max_sub if self.max_sub is not None else 10**9
        cap = min(cap, GROWTH * self.n_sub)  # at most twice the last step (the run's first: 1 DEM step before it)
        if until is not None:
            cap = max(1, min(cap, int(round((until - self.time) / self.dem.dt))))
        grain_time = fluid_time = math.inf
        h = self._held
        if h is not None:
            k = h["kernel"].k if "kernel" in h else h["k"]
            mass = h.get("mass", self.dem.mass)  # the general path's grains (clumps as bodies); else free spheres
            positive = k > 0
            if positive.any():
                grain_time = float(np.min(mass[positive] / k[positive]))
            if not self.fluid.implicit_drag:
                fluid_time = self.fluid.drag_relaxation_time(h["loc"], k, self.rho_f)
        return auto_sub_steps(self.dem.dt, courant_rate=self.fluid.courant_rate(), grain_time=grain_time,
                              fluid_time=fluid_time, cap=cap)

    # --------------------------------------------------------------- coupling

    def couple(self) -> None:
        """Grains -> fluid, before the fluid step: void fraction, momentum source (module docstring).

        Free spheres without lift take one fused path: in the gap model's own cells
        ``GapModel.cell_exchange`` (three passes over arrays, with last step's cells as the hint of where the
        grains are), in the volume model ``VolumeModel.kernel_exchange`` (the kernel rows, from candidate
        lists kept across steps while the grains move less than a skin, then three passes, and one more
        in apply_fluid_forces; with ``spread = "diffusion"`` the grains' cells, tracked across steps, and
        the diffusion sweeps of ``coupling.diffusion``);
        both give the same numbers as the general path, to the bit."""
        d = self.dem
        if self._fused():
            self._follow_slots()
            n = d.n
            if n == 0:
                self.fluid.set_void_fraction(np.ones(self.fluid.n_cells))
                self.fluid.set_particle_force(np.zeros((self.fluid.n_cells, 3)))
                self._held = None
                return
            if self.fluid.implicit_drag:  # the volume model: K taken implicitly by the fluid
                ex = self.fluid.kernel_exchange(d.pos, d.vel, d.radius, rho_f=self.rho_f, mu_f=self.mu_f,
                                                floor=self.min_void_fraction, candidates=self._candidates)
                self._candidates = ex.candidates
                self.fluid.set_void_fraction(ex.alpha)
                self.fluid.set_momentum_source(ex.implicit, ex.explicit)
                self._held = {"kernel": ex, "u_p": d.vel.copy()}
                return
            ex = self.fluid.cell_exchange(d.pos, d.vel, d.radius, rho_f=self.rho_f, mu_f=self.mu_f,
                                          floor=self.min_void_fraction, gravity=d.gravity, hint=self._hint)
            self._hint = ex.loc.cell
            self.fluid.set_void_fraction(ex.alpha)
            self.fluid.set_particle_force(ex.source)
            self._held = {"loc": ex.loc, "k": ex.k, "u_p": d.vel, "lift": None, "torque": None,
                          "exchange": ex.exchange, "volume": ex.volume, "force": ex.force}
            return
        g = d.grains()
        n = len(g["mass"])
        k = self.fluid.n_cells
        if n == 0:
            self.fluid.set_void_fraction(np.ones(k))
            self.fluid.set_particle_force(np.zeros((k, 3)))
            if getattr(self.fluid, "set_grain_drag", None) is not None:
                self.fluid.set_grain_drag(None, None)
            self._held = None
            return
        loc = self.fluid.locate(g["position"])
        vol = 4.0 / 3.0 * np.pi * g["radius"] ** 3
        solid = self.fluid.spread(loc, vol)
        alpha = np.clip(1.0 - solid / self.fluid.cell_volume, self.min_void_fraction, 1.0)
        self.fluid.set_void_fraction(alpha)
        alpha_p = self.fluid.gather(loc, alpha)
        u_p = g["velocity"]
        u_rel = self.fluid.velocity_at(loc) - u_p
        k_drag = self._drag_coefficients(2 * g["radius"], alpha_p, u_rel)
        lift = torque = None
        if self.lift:
            vort, spin = self.fluid.vorticity_at(loc), self._spin()
            lift, torque = sphere_lift(2 * g["radius"], u_rel, vort, spin, self.rho_f, self.mu_f)
            self.lift_range = self.lift_range + lift_range(2 * g["radius"], u_rel, vort, spin, self.rho_f, self.mu_f)
        exchange = None
        if self.fluid.implicit_drag:
            self.fluid.set_drag_exchange(loc, k_drag, u_p, np.zeros((n, 3)) if lift is None else lift)
        else:
            exchange = k_drag[:, None] * u_rel
            if lift is not None:
                exchange = exchange + lift
            self.fluid.set_particle_force(self.fluid.spread(loc, -exchange))
            self.fluid.set_grain_drag(loc, k_drag)
        self._held = {"loc": loc, "k": k_drag, "u_p": u_p, "lift": lift, "torque": torque, "exchange": exchange,
                      "volume": vol, "mass": g["mass"]}

    def _follow_slots(self) -> None:
        """Carry the last step's cells and candidate lists to the grains' slots now: the DEM sorts its grains into
        cell order at each neighbour-list rebuild, and grains leave and enter (only a shortcut: any value is
        safe, but a slot holding another grain's track is searched afresh)."""
        pid, last = self.dem.pid, self._slot_pid
        self._slot_pid = pid.copy()
        if last is None or (len(last) == len(pid) and np.array_equal(last, pid)):
            return
        index = np.full(int(max(last.max(initial=-1), pid.max(initial=-1))) + 1, -1, np.int64)
        index[last] = np.arange(len(last))
        slot = index[pid]
        if self._candidates is not None:
            self._candidates = self._candidates.permuted(slot)
        if self._hint is not None and len(self._hint):
            hint = np.asarray(self._hint, dtype=np.int64)
            ok = (slot >= 0) & (slot < len(hint))
            self._hint = np.where(ok, hint[np.where(ok, slot, 0)], -1)

    def _fused(self) -> bool:
        """The fused path applies: free spheres only, no lift, and the volume model, or the gap model in its own
        cells with the parabolic profile."""
        if self.lift or len(self.dem.bmass):
            return False
        if getattr(self.fluid, "kernel_exchange", None) is not None:
            return True
        return (getattr(self.fluid, "cell_exchange", None) is not None and self.fluid.kernel_width is None
                and self.fluid.closure == "parabolic" and not self.fluid.implicit_drag)

    def apply_fluid_forces(self) -> None:
        """Fluid -> grains, after the fluid step: drag (+ lifts) and buoyancy into the DEM's external forces,
        the rotational drag torque into its external torques (module docstring)."""
        h, self._held = self._held, None
        if h is None:
            self.last_exchange = None
            return
        d = self.dem
        if "force" in h:  # the fused path: free spheres, drag and buoyancy already summed
            force = h["force"]
            if self.pressure_force:  # -V_p grad p of the pressure the fluid step ended with (model A)
                force = force - h["volume"][:, None] * self.fluid.pressure_gradient_at(h["loc"])
            d.fext[:] = force
            self.last_exchange = h["exchange"]
            return
        if "kernel" in h:  # the volume model's fused path: the drag at the velocity the fluid step ended with
            ex = h["kernel"]
            exchange, force = self.fluid.kernel_forces(ex, h["u_p"], rho_f=self.rho_f, gravity=d.gravity)
            if self.pressure_force:
                force = force - ex.volume[:, None] * self.fluid.kernel_pressure_gradient(ex)
            d.fext[:] = force
            self.last_exchange = exchange
            return
        exchange = h["exchange"]
        if exchange is None:  # implicit: the drag on the velocity the fluid step ended with
            exchange = h["k"][:, None] * (self.fluid.velocity_at(h["loc"]) - h["u_p"])
            if h["lift"] is not None:
                exchange = exchange + h["lift"]
        force = exchange - (self.rho_f * h["volume"])[:, None] * d.gravity[None, :]  # + buoyancy
        if self.pressure_force:  # model A's -V_p grad p of the dynamic pressure, outside the exchange
            force = force - h["volume"][:, None] * self.fluid.pressure_gradient_at(h["loc"])
        free = d.body < 0
        nf = int(free.sum())
        d.fext[:] = 0.0
        d.fext[free] = force[:nf]
        if len(d.bmass):
            d.bfext[:, :3] = force[nf:]
        if h["torque"] is not None:
            d.text[:] = 0.0
            d.text[free] = h["torque"][:nf]
            if len(d.bmass):
                d.bfext[:, 3:] = h["torque"][nf:]
        self.last_exchange = exchange

    def _drag_coefficients(self, diameter, alpha, u_rel) -> np.ndarray:
        """``K`` [kg/s] per grain: Di Felice for free spheres, Hölzer–Sommerfeld at a clump's centre for the
        volume-equivalent sphere (not its member spheres)."""
        d = self.dem
        nf = int(np.sum(d.body < 0))
        k = np.empty(len(diameter))
        k[:nf] = drag_coefficients("di_felice", diameter[:nf], alpha[:nf], u_rel[:nf], self.rho_f, self.mu_f)
        if len(diameter) > nf:
            if np.any(d.btag < 0):
                raise ValueError("a clump without a template tag: insert clumps through the Simulation")
            phi = np.asarray(self._phi, dtype=np.float64)[d.btag]
            k[nf:] = clump_drag_coefficients(diameter[nf:], alpha[nf:], u_rel[nf:], self.rho_f, self.mu_f, phi,
                                             phi, phi)
        return k

    def _spin(self) -> np.ndarray:
        """Angular velocity per grain (n, 3) [rad/s]: a free sphere's, a clump's body's (its members share it)."""
        d = self.dem
        return np.concatenate([d.omega[d.body < 0], d.omega[d.bmember[d.bstart[:-1]]]])

    # ------------------------------------------------------------------ step

    def _remove_exited(self) -> None:
        d = self.dem
        g = d.grains()
        where = self.domain.outlet_of(g["position"])
        if not np.any(where >= 0):
            return
        nf = int(np.sum(d.body < 0))
        for k, name in enumerate(self.domain.outlets):
            sel = where == k
            if not sel.any():
                continue
            spheres = np.zeros(d.n, bool)
            rows = np.nonzero(d.body < 0)[0]
            spheres[rows[sel[:nf]]] = True
            removed = d.remove(spheres, sel[nf:] if len(d.bmass) else None, name=name)
            self.exited[name] += removed
            g = d.grains()
            where = self.domain.outlet_of(g["position"])
            nf = int(np.sum(d.body < 0))

    def _inject(self, dt: float) -> None:
        ins = self.injector.insert(self.clean_rate, dt, rng=self.rng)
        diam = np.concatenate([self.pending["diameter"], ins.diameter])
        shape = np.concatenate([self.pending["shape"], ins.shape])
        if diam.size == 0:
            return
        names = np.asarray(ins.shape_names)[shape]
        bound = np.array([d / 2 if n == "S3" else self._template(n, d).d_c / 2 for n, d in zip(names, diam)])
        placed = self.domain.inlet.place(bound, self.dem.pos, self.dem.radius, rng=self.rng)
        k = placed.index.size
        if k:
            v = self.inlet_speed * self.domain.inlet.normal
            sphere = names[:k] == "S3"
            ks = int(sphere.sum())
            if ks:
                self.dem.insert_spheres(placed.position[sphere], np.tile(v, (ks, 1)), np.zeros((ks, 3)),
                                        diam[:k][sphere] / 2)
            if ks < k:
                keys = [(n, d) for n, d in zip(names[:k][~sphere], diam[:k][~sphere])]
                uniq = list(dict.fromkeys(keys))
                q = self.rng.normal(size=(k - ks, 4))  # uniform random orientations
                self.dem.insert_clumps(Clumps([self._template(*u) for u in uniq], [uniq.index(t) for t in keys],
                                              placed.position[~sphere], orientation=q,
                                              velocity=np.tile(v, (k - ks, 1))),
                                       tag=[list(self._templates).index(t) for t in keys])
        self.pending = {"diameter": diam[k:], "shape": shape[k:]}

    def _template(self, name: str, diameter: float):
        """The built-in clump of a shape and size, and (in ``_phi``, by the same index) its Wadell
        sphericity; Hölzer–Sommerfeld's crosswise and lengthwise sphericities are taken equal to it
        (the orientation-free choice, ``transport.coupling.shape``)."""
        key = (str(name), float(diameter))
        if key not in self._templates:
            t = builtin_template(key[0], key[1], resolution=80)
            self._templates[key] = t
            self._phi.append(clump_shape_factors(t.centres, t.radii, t.volume, [1.0, 0.0, 0.0]).phi)
        return self._templates[key]

    def step(self, until: float | None = None) -> None:
        """One fluid step and its DEM sub-steps (see the module docstring); with ``"auto"`` the sub-steps are
        chosen after ``couple()`` (:meth:`sub_steps`), and none runs past ``until`` [s]."""
        self.couple()
        if self.auto:
            self.last_choice = self.sub_steps(until)
            self.n_sub = self.last_choice.n
        self.fluid.step(self.dt)
        self.apply_fluid_forces()
        self.dem.run(self.n_sub)
        self.time += self.dt
        self._remove_exited()
        self._inject(self.dt)

    # --------------------------------------------------------------- outputs

    def row(self) -> dict:
        """One time-series row: time [s], grains injected / present / exited per outlet, flow split [m³/s]."""
        d = self.dem
        out = {"time_s": self.time, "injected": int(d.ledger.inserted), "present": int(d.n_grains),
               "pending": int(self.pending["diameter"].size)}
        for name in self.domain.outlets:
            out[f"exited_{name}"] = int(self.exited[name])
        if self.auto:  # the last fluid step's DEM steps, and what bound them (transport.substeps)
            out["sub_steps"] = int(self.n_sub)
            out["sub_step_limit"] = "" if self.last_choice is None else self.last_choice.limit
        for name, q in self.fluid.flow_rates().items():
            out[f"flow_{name}_m3s"] = q
        # outlets are at p = 0, and p carries no hydrostatic head: the inlet's mean is the pressure drop
        out["pressure_drop_Pa"] = self.fluid.pressure_drop()
        return out

    def save_checkpoint(self, folder) -> None:
        """DEM, fluid, injector and rng state, and the counters, into ``folder`` (atomically, file by file)."""
        from pathlib import Path

        folder = Path(folder)
        import pickle

        self.dem.save_checkpoint(folder / "dem.npz")
        state = {"fluid": self.fluid.state(), "pending": self.pending}
        write_atomic(folder / "fluid.pkl", lambda s: pickle.dump(state, s, protocol=pickle.HIGHEST_PROTOCOL))
        meta = {"time": self.time, "exited": self.exited, "templates": [list(k) for k in self._templates],
                "injector": self.injector.state(), "rng": self.rng.bit_generator.state, "fluid_model": self.fluid.name,
                "n_sub": self.n_sub,
                "lift_range": [self.lift_range.n, self.lift_range.saffman, self.lift_range.magnus,
                               self.lift_range.torque]}
        write_atomic(folder / "state.json", lambda s: s.write(json.dumps(meta).encode()))
        # both the uninterrupted and a resumed run refactorise the fluid matrix after a checkpoint
        self.fluid.refactor()

    def load_checkpoint(self, folder, material, **dem_kw) -> None:
        from pathlib import Path

        import pickle

        folder = Path(folder)
        meta = json.loads((folder / "state.json").read_text())
        if meta["fluid_model"] != self.fluid.name:
            raise ValueError(f"{folder}: the checkpoint is of a {meta['fluid_model']!r} fluid, the config asks for "
                             f"{self.fluid.name!r}")
        self.dem = DEM.load_checkpoint(folder / "dem.npz", material, **dem_kw)
        with open(folder / "fluid.pkl", "rb") as f:
            state = pickle.load(f)
        self.fluid.restore(state["fluid"])
        self.pending = state["pending"]
        self.time = float(meta["time"])
        if self.auto:  # the last step's choice (the next one is made afresh from the state)
            self.n_sub = int(meta.get("n_sub", 1))
        self.exited = {k: int(v) for k, v in meta["exited"].items()}
        self._templates, self._phi = {}, []
        for name, diameter in meta["templates"]:
            self._template(name, diameter)
        self.injector.restore(meta["injector"])
        self.rng.bit_generator.state = meta["rng"]
        self.lift_range = LiftRange(*meta.get("lift_range", (0, 0, 0, 0)))
