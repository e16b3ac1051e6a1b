"""Proppant injection: loading units, stages and sequences, and the injector that draws the grains.

Loading, as the industry means "lb/gal" (also written ppa, pounds of proppant
added): the mass of proppant **added to one gallon of clean fluid**, not the
mass per gallon of slurry. Inside the code a loading is ``c`` [kg/m³]: kilograms
of proppant per cubic metre of *clean* fluid. With grain density ``rho_p`` the
slurry carries solids at the volume fraction (notes 003 §5.1)::

    phi = (c / rho_p) / (1 + c / rho_p)

and a clean-fluid rate ``Q_c`` becomes the slurry rate ``Q_c (1 + c / rho_p)``.

Conversions use the exact definitions of the pound, 0.45359237 kg (the 1959
international yard and pound agreement; NIST SP 811, appendix B.8), and of the
US liquid gallon, 231 in³ = 3.785411784e-3 m³ (NIST Handbook 44, appendix C),
so 1 lb/gal = 119.826427... kg/m³ and 003's 0.84 lb/gal is 100.65 kg/m³.

A stage injects one size distribution (discrete classes with **mass**
fractions, as a sieve analysis reports them; one class for a fixed size) and a
shape mix (fractions of the built-in grains S1, S2, S3 of
:mod:`transport.dem.clumps`; the three have equal volume, so mass and number
fractions are the same within a size class) for a duration or a clean-fluid
volume. The :class:`Injector` turns clean-fluid volume into grains: cumulative
inserted mass never exceeds ``loading x clean volume`` and never falls short of
it by a grain's mass (the remainder is carried from call to call).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "LB",
    "US_GALLON",
    "PPG",
    "SHAPES",
    "SEQUENCES",
    "RSA_JAMMING_FRACTION",
    "kg_per_m3_from_ppg",
    "ppg_from_kg_per_m3",
    "solid_volume_fraction",
    "loading_from_volume_fraction",
    "slurry_rate",
    "clean_rate",
    "grain_mass",
    "check_inlet_loading",
    "Stage",
    "build_sequence",
    "Insertion",
    "Injector",
]

LB = 0.45359237  # kg, exact (NIST SP 811, B.8)
US_GALLON = 3.785411784e-3  # m³, exact: 231 in³ x (0.0254 m/in)³ (NIST Handbook 44, C)
PPG = LB / US_GALLON  # kg/m³ per lb/gal = 119.82642731689663
SHAPES = ("S1", "S2", "S3")  # the built-in grains of transport.dem.clumps (003 Table 1)
SEQUENCES = ("mixed", "small_to_large", "large_to_small")  # 003 §5.4: Mix, S:M:L, L:M:S
# Random sequential addition of equal spheres jams at phi = 0.384 (Torquato, Uche & Stillinger 2006,
# Phys. Rev. E 74, 061308: 0.38413): no inserter that places grains one by one without overlap can
# fill an insertion region more densely, so an inlet loading above it cannot be inserted.
RSA_JAMMING_FRACTION = 0.38413


def _positive(name: str, value, unit: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} must be a finite number > 0 [{unit}]")
    return value


def _non_negative(name: str, value, unit: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{name} = {value!r} must be a finite number >= 0 [{unit}]")
    return value


def kg_per_m3_from_ppg(loading_ppg: float) -> float:
    """Loading in kg of proppant per m³ of clean fluid from lb per US gallon of clean fluid.

    ``c = loading_ppg x 0.45359237 / 3.785411784e-3`` (exact unit definitions, NIST SP 811).
    """
    return _non_negative("loading_ppg", loading_ppg, "lb/gal") * PPG


def ppg_from_kg_per_m3(loading: float) -> float:
    """Loading in lb per US gallon of clean fluid from kg per m³ of clean fluid (inverse of the above)."""
    return _non_negative("loading", loading, "kg/m³") / PPG


def solid_volume_fraction(loading: float, density: float) -> float:
    """Solids volume fraction of the slurry, ``phi = (c/rho_p) / (1 + c/rho_p)`` [-].

    Parameters
    ----------
    loading : float [kg/m³ of clean fluid]
    density : float [kg/m³], the grain density (no default: the reference study gives none).
    """
    a = _non_negative("loading", loading, "kg/m³") / _positive("density", density, "kg/m³")
    return a / (1.0 + a)


def loading_from_volume_fraction(phi: float, density: float) -> float:
    """Inverse of :func:`solid_volume_fraction`: ``c = rho_p phi / (1 - phi)`` [kg/m³ of clean fluid]."""
    phi = float(phi)
    if not (0 <= phi < 1):
        raise ValueError(f"phi = {phi!r} must lie in [0, 1)")
    return _positive("density", density, "kg/m³") * phi / (1.0 - phi)


def slurry_rate(clean_rate_m3s: float, loading: float, density: float) -> float:
    """Slurry volume rate ``Q_c (1 + c/rho_p)`` [m³/s] from the clean-fluid rate [m³/s]."""
    a = _non_negative("loading", loading, "kg/m³") / _positive("density", density, "kg/m³")
    return _non_negative("clean_rate", clean_rate_m3s, "m³/s") * (1.0 + a)


def clean_rate(slurry_rate_m3s: float, loading: float, density: float) -> float:
    """Clean-fluid rate ``Q_s / (1 + c/rho_p)`` [m³/s] from the slurry rate [m³/s]."""
    a = _non_negative("loading", loading, "kg/m³") / _positive("density", density, "kg/m³")
    return _non_negative("slurry_rate", slurry_rate_m3s, "m³/s") / (1.0 + a)


def grain_mass(diameter, density: float):
    """Mass ``rho_p pi d³ / 6`` [kg] of a grain of volume-equivalent diameter ``d`` [m] (any shape: S1–S3
    have the volume of that sphere)."""
    rho = _positive("density", density, "kg/m³")
    d = np.asarray(diameter, dtype=np.float64)
    if not np.all(np.isfinite(d) & (d > 0)):
        raise ValueError(f"diameter = {diameter!r} must be finite and > 0 [m]")
    m = rho * np.pi * d**3 / 6.0
    return float(m) if m.ndim == 0 else m


def check_inlet_loading(loading: float, density: float, *, max_volume_fraction: float) -> float:
    """Check that the inlet can carry a loading; return the slurry's solids fraction ``phi``.

    The inserter fills the slurry entering in each interval with grains, at the
    volume fraction ``phi`` of :func:`solid_volume_fraction`. Above
    ``max_volume_fraction`` it cannot (random sequential addition jams at
    :data:`RSA_JAMMING_FRACTION` = 0.384; a slurry above a few tens of percent is
    no longer a suspension the fluid carries).

    Raises
    ------
    ValueError
        Naming the loading in both units, its ``phi`` and the largest loading allowed.
    """
    mx = float(max_volume_fraction)
    if not (0 < mx < 1):
        raise ValueError(f"max_volume_fraction = {mx!r} must lie in (0, 1)")
    phi = solid_volume_fraction(loading, density)
    if phi > mx:
        c_max = loading_from_volume_fraction(mx, density)
        raise ValueError(
            f"the inlet cannot carry loading = {loading:.6g} kg/m³ ({ppg_from_kg_per_m3(loading):.4g} lb/gal) of "
            f"grains of density {density:g} kg/m³: its solids volume fraction {phi:.4g} exceeds the maximum "
            f"{mx:.4g}; allowed loading range [0, {c_max:.6g}] kg/m³ ([0, {ppg_from_kg_per_m3(c_max):.4g}] lb/gal)"
        )
    return phi


def _fractions(name: str, values, n: int) -> tuple[float, ...]:
    f = tuple(float(v) for v in values)
    if len(f) != n:
        raise ValueError(f"{name} has {len(f)} entries; it needs {n} (one per class)")
    if not all(np.isfinite(v) and v >= 0 for v in f):
        raise ValueError(f"{name} = {f!r} must be finite numbers >= 0")
    if abs(sum(f) - 1.0) > 1e-9:
        raise ValueError(f"{name} = {f!r} must sum to 1 (they sum to {sum(f)!r})")
    return f


@dataclass(frozen=True)
class Stage:
    """One injection stage.

    Parameters
    ----------
    loading : float [kg of proppant per m³ of clean fluid]
    diameters : tuple of float [m]
        Volume-equivalent diameters of the size classes (one class: a fixed size).
    size_fractions : tuple of float [-]
        **Mass** fractions of the classes, summing to 1 (default: one class, 1.0).
    shapes : tuple of str
        Names among :data:`SHAPES` (default ``("S3",)``, spheres).
    shape_fractions : tuple of float [-]
        Mass (= number, at equal volume) fractions of the shapes, summing to 1.
    duration : float or None [s]
        Length of the stage in time, or
    clean_volume : float or None [m³]
        its length in clean fluid. Give one, or neither for an open-ended
        last stage (it lasts until the run ends).
    name : str
    """

    loading: float
    diameters: tuple
    size_fractions: tuple = (1.0,)
    shapes: tuple = ("S3",)
    shape_fractions: tuple = (1.0,)
    duration: float | None = None
    clean_volume: float | None = None
    name: str = ""

    def __post_init__(self):
        _non_negative("loading", self.loading, "kg/m³")
        d = tuple(float(v) for v in np.atleast_1d(self.diameters))
        if not d or not all(np.isfinite(v) and v > 0 for v in d):
            raise ValueError(f"diameters = {self.diameters!r} must be one or more finite numbers > 0 [m]")
        if len(set(d)) != len(d):
            raise ValueError(f"diameters = {d!r} must be distinct (merge repeated classes)")
        object.__setattr__(self, "diameters", d)
        object.__setattr__(self, "size_fractions", _fractions("size_fractions", self.size_fractions, len(d)))
        shapes = tuple(str(s) for s in self.shapes)
        bad = [s for s in shapes if s not in SHAPES]
        if not shapes or bad or len(set(shapes)) != len(shapes):
            raise ValueError(f"shapes = {self.shapes!r} must be distinct names among {SHAPES}")
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "shape_fractions", _fractions("shape_fractions", self.shape_fractions, len(shapes)))
        if self.duration is not None and self.clean_volume is not None:
            raise ValueError(f"give duration ({self.duration!r} s) or clean_volume ({self.clean_volume!r} m³), "
                             "not both")
        if self.duration is not None:
            object.__setattr__(self, "duration", _positive("duration", self.duration, "s"))
        if self.clean_volume is not None:
            object.__setattr__(self, "clean_volume", _positive("clean_volume", self.clean_volume, "m³"))

    @property
    def open_ended(self) -> bool:
        return self.duration is None and self.clean_volume is None

    def class_number_probabilities(self, density: float) -> np.ndarray:
        """``(n_sizes, n_shapes)`` probabilities that a drawn grain falls in each class [-].

        Mass fraction ``w_i`` of size ``d_i`` becomes the number fraction
        ``(w_i / m_i) / sum_k (w_k / m_k)``; shapes split each size by their fractions.
        """
        per_size = np.asarray(self.size_fractions) / grain_mass(np.asarray(self.diameters), density)
        per_size = per_size / per_size.sum()
        return per_size[:, None] * np.asarray(self.shape_fractions)[None, :]

    def mean_grain_mass(self, density: float) -> float:
        """Expected mass of a drawn grain, ``1 / sum_i (w_i / m_i)`` [kg]."""
        return float(1.0 / np.sum(np.asarray(self.size_fractions) / grain_mass(np.asarray(self.diameters), density)))


def build_sequence(kind: str, diameters, *, loading: float, duration: float | None = None,
                   clean_volume: float | None = None, size_fractions=None, shapes=("S3",),
                   shape_fractions=(1.0,)) -> tuple[Stage, ...]:
    """Stages of one of the sequences of 003 §5.4.

    ``"mixed"``: one stage injecting all sizes together at ``size_fractions``
    (default equal mass fractions); ``"small_to_large"`` (S:M:L) and
    ``"large_to_small"`` (L:M:S): one stage per size, in that order, each a
    ``size_fraction`` share of the total duration or clean volume (default equal
    shares), so over the same total all three inject the same mass of each
    size. The total is ``duration`` [s] or ``clean_volume`` [m³]; a mixed
    sequence without either is open-ended, a staged one needs a total to split.
    """
    if kind not in SEQUENCES:
        raise ValueError(f"sequence = {kind!r} must be one of {SEQUENCES}")
    d = tuple(float(v) for v in np.atleast_1d(diameters))
    w = tuple(size_fractions) if size_fractions is not None else tuple(1.0 / len(d) for _ in d)
    if kind == "mixed":
        return (Stage(loading, d, w, tuple(shapes), tuple(shape_fractions), duration, clean_volume, "mixed"),)
    if duration is None and clean_volume is None:
        raise ValueError(f"sequence {kind!r} needs a total duration or clean_volume to split between its stages")
    w = _fractions("size_fractions", w, len(d))
    order = np.argsort(d, kind="stable")
    if kind == "large_to_small":
        order = order[::-1]
    stages = []
    for k, i in enumerate(order):
        share = w[i]
        if share == 0:
            continue
        stages.append(Stage(loading, (d[i],), (1.0,), tuple(shapes), tuple(shape_fractions),
                            None if duration is None else duration * share,
                            None if clean_volume is None else clean_volume * share, f"{kind}_{k}_{d[i]:.6g}m"))
    return tuple(stages)


@dataclass(frozen=True)
class Insertion:
    """Grains to insert in one interval (structure of arrays, ``k`` grains, in order of insertion).

    Attributes
    ----------
    diameter : (k,) float64 [m], volume-equivalent
    mass : (k,) float64 [kg]
    shape : (k,) int64, index into ``shape_names``
    stage : (k,) int64, index of the stage that inserted the grain
    time : (k,) float64 [s], the moment the cumulative target mass reached the grain
        (place the grain ``U (t_end - time)`` downstream of the inlet to spread them)
    shape_names : tuple of str (:data:`SHAPES`)
    """

    diameter: np.ndarray
    mass: np.ndarray
    shape: np.ndarray
    stage: np.ndarray
    time: np.ndarray
    shape_names: tuple = SHAPES

    @property
    def n(self) -> int:
        return int(self.diameter.size)


@dataclass
class _Ledger:
    time: float = 0.0
    clean_volume: float = 0.0
    target_mass: float = 0.0  # sum of loading x clean volume [kg]
    inserted_mass: float = 0.0
    n_inserted: int = 0
    stage: int = 0
    stage_start_time: float = 0.0
    stage_start_volume: float = 0.0
    pending: tuple | None = None  # (size index, shape index) of the next grain, drawn in advance
    log: list = field(default_factory=list)


class Injector:
    """Turns clean-fluid volume into grains, stage after stage.

    Rule: the next grain (size and shape drawn with the caller's ``rng`` from its
    stage's number probabilities) is inserted as soon as the cumulative inserted
    mass plus its mass does not exceed the cumulative target ``sum(c dV)``. So at
    every moment ``0 <= target - inserted < mass of the next grain`` (at most one
    grain of the largest class). At a stage boundary the remainder carries over
    and the next grain is drawn again from the new stage.

    Parameters
    ----------
    stages : sequence of :class:`Stage`
        Only the last may be open-ended; after a closed last stage, clean fluid
        only.
    density : float [kg/m³], grain density (explicit: no default).
    """

    def __init__(self, stages, density: float):
        self.stages = tuple(stages)
        if not self.stages or not all(isinstance(s, Stage) for s in self.stages):
            raise TypeError(f"stages = {stages!r} must be a non-empty sequence of Stage")
        for k, s in enumerate(self.stages[:-1]):
            if s.open_ended:
                raise ValueError(f"stage {k} ({s.name!r}) is open-ended; only the last stage may be")
        self.density = _positive("density", density, "kg/m³")
        self._mass = [grain_mass(np.asarray(s.diameters), self.density) for s in self.stages]
        self._cdf = [np.cumsum(s.class_number_probabilities(self.density).ravel()) for s in self.stages]
        self._last = [int(np.flatnonzero(s.class_number_probabilities(self.density).ravel() > 0)[-1])
                      for s in self.stages]
        self._shape_index = [np.array([SHAPES.index(n) for n in s.shapes]) for s in self.stages]
        self._ledger = _Ledger()

    # read-only view of the ledger
    @property
    def time(self) -> float:
        """Clean-fluid injection time so far [s]."""
        return self._ledger.time

    @property
    def clean_volume(self) -> float:
        """Clean fluid injected so far [m³]."""
        return self._ledger.clean_volume

    @property
    def target_mass(self) -> float:
        """``sum(loading x dV)`` so far [kg]."""
        return self._ledger.target_mass

    @property
    def inserted_mass(self) -> float:
        return self._ledger.inserted_mass

    @property
    def n_inserted(self) -> int:
        return self._ledger.n_inserted

    @property
    def stage(self) -> int:
        """Index of the current stage (``len(stages)`` once all closed stages are done)."""
        return self._ledger.stage

    @property
    def finished(self) -> bool:
        return self._ledger.stage >= len(self.stages)

    @property
    def pending_mass(self) -> float:
        """Mass of the grain drawn next [kg] (0 before the first draw or after the last stage)."""
        p = self._ledger.pending
        if p is None or self.finished:
            return 0.0
        return float(self._mass[self._ledger.stage][p[0]])

    def _draw(self, rng) -> tuple:
        k = self._ledger.stage
        st = self.stages[k]
        # one uniform number per grain: class c when cdf[c-1] <= u < cdf[c] (classes of zero probability
        # are never drawn; u beyond a cdf that rounds below 1 goes to the last class that can be drawn)
        c = min(int(np.searchsorted(self._cdf[k], rng.random(), side="right")), self._last[k])
        return divmod(c, len(st.shapes))

    def _accrue(self, dv: float, t0: float, dt: float, rng, out: list) -> None:
        """Add ``dv`` [m³] of clean fluid over ``[t0, t0 + dt]`` within the current stage, inserting the
        grains that fall due."""
        lg = self._ledger
        st = self.stages[lg.stage]
        m = self._mass[lg.stage]
        dm = st.loading * dv
        target0 = lg.target_mass
        lg.target_mass = target0 + dm
        lg.clean_volume += dv
        if lg.pending is None:
            lg.pending = self._draw(rng)
        while lg.inserted_mass + m[lg.pending[0]] <= lg.target_mass:
            i, j = lg.pending
            lg.inserted_mass = lg.inserted_mass + m[i]
            lg.n_inserted += 1
            # the moment the target reached the inserted mass (the rate is constant within the piece)
            frac = 0.0 if dm <= 0 else min(1.0, max(0.0, (lg.inserted_mass - target0) / dm))
            out.append((st.diameters[i], m[i], self._shape_index[lg.stage][j], lg.stage, t0 + frac * dt))
            lg.pending = self._draw(rng)

    def insert(self, clean_rate: float, dt: float, *, rng: np.random.Generator) -> Insertion:
        """Advance by ``dt`` [s] at the clean-fluid rate ``clean_rate`` [m³/s]; return the grains due.

        The interval is split at stage boundaries (a stage ends at its duration
        or at its clean volume, whichever it has); the clean volume of a stage
        ended by volume is booked exactly.
        """
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng = {rng!r} must be a numpy.random.Generator")
        rate = _non_negative("clean_rate", clean_rate, "m³/s")
        left = _non_negative("dt", dt, "s")
        lg = self._ledger
        out: list = []
        t = lg.time
        while left > 0 and not self.finished:
            st = self.stages[lg.stage]
            t_end = np.inf if st.duration is None else lg.stage_start_time + st.duration
            v_end = np.inf if st.clean_volume is None else lg.stage_start_volume + st.clean_volume
            rem_t = max(t_end - t, 0.0)
            rem_v = max(v_end - lg.clean_volume, 0.0)
            t_for_v = rem_v / rate if rate > 0 else np.inf
            if min(rem_t, t_for_v) <= left:  # the stage ends inside this interval
                by_volume = t_for_v <= rem_t
                piece = t_for_v if by_volume else rem_t
                self._accrue(rem_v if by_volume else rate * piece, t, piece, rng, out)
                t = t + piece if by_volume else t_end
                if by_volume:
                    lg.clean_volume = v_end
                left -= piece
                lg.stage += 1
                lg.stage_start_time, lg.stage_start_volume = t, lg.clean_volume
                lg.pending = None
                if not self.finished:  # the remainder carries: insert what the new stage's grain allows
                    self._accrue(0.0, t, 0.0, rng, out)
            else:
                self._accrue(rate * left, t, left, rng, out)
                t += left
                left = 0.0
        if left > 0:  # after the last closed stage: clean fluid only
            lg.clean_volume += rate * left
            t += left
        lg.time = t
        if out:
            d, m, s, k, tt = (np.array(col) for col in zip(*out))
        else:
            d, m, tt = (np.zeros(0) for _ in range(3))
            s, k = np.zeros(0, np.int64), np.zeros(0, np.int64)
        return Insertion(d.astype(np.float64), m.astype(np.float64), s.astype(np.int64), k.astype(np.int64),
                         tt.astype(np.float64))

    def state(self) -> dict:
        """The ledger as plain numbers (for a checkpoint); restore with :meth:`restore`."""
        lg = self._ledger
        return {"time": lg.time, "clean_volume": lg.clean_volume, "target_mass": lg.target_mass,
                "inserted_mass": lg.inserted_mass, "n_inserted": lg.n_inserted, "stage": lg.stage,
                "stage_start_time": lg.stage_start_time, "stage_start_volume": lg.stage_start_volume,
                "pending": None if lg.pending is None else [int(v) for v in lg.pending]}

    def restore(self, state: dict) -> None:
        """Continue from :meth:`state` (the caller restores its ``rng`` too)."""
        p = state["pending"]
        self._ledger = _Ledger(float(state["time"]), float(state["clean_volume"]), float(state["target_mass"]),
                               float(state["inserted_mass"]), int(state["n_inserted"]), int(state["stage"]),
                               float(state["stage_start_time"]), float(state["stage_start_volume"]),
                               None if p is None else (int(p[0]), int(p[1])))
