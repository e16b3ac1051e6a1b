"""A run from a TOML file: validated, frozen dataclasses, and a dry-run estimate.

Sections (docs/studies.md lists every key): ``[run]`` (duration, seed, dt),
``[geometry.fracture]`` (a fracture spec built later through roughfrac at the
CLI edge) or ``[geometry.mesh]`` (mesh files), ``[fluid]``, ``[particles]``
(density, material, default size and shapes), ``[injection]`` (loading with its
unit; a sequence or explicit ``[[injection.stages]]``), ``[outputs]`` (cadences)
and ``[metrics]`` (thresholds).

Dimensional values are a number in SI units or a string ``"value unit"``
(``"0.6 mm"``, ``"5 cP"``, ``"1e7 Pa"``); the loading always carries its unit
(``"0.84 lb/gal"``, pounds added per gallon of clean fluid, or ``"100 kg/m3"``).
Unknown keys, units of the wrong kind and values out of range raise
``ValueError`` naming the key path (``particles.density``), the value and the
allowed range or units. The cost estimate of a config is :func:`transport.estimate.dry_run`.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from .config import Material
from .estimate import min_rayleigh_time
from .injection import RSA_JAMMING_FRACTION, SEQUENCES, SHAPES, Stage, build_sequence, check_inlet_loading
from .metrics import DepositionCriteria, FractureLayout
from .units import in_range, quantity

__all__ = [
    "WALL_KINDS",
    "RunControl",
    "FractureGeometry",
    "MeshGeometry",
    "FluidConfig",
    "ParticlesConfig",
    "InjectionConfig",
    "OutputsConfig",
    "MetricsConfig",
    "KERNEL_DIAMETERS",
    "RunConfig",
    "load_config",
    "parse_config",
]

# roughfrac.walls.WALL_KINDS, repeated (transport does not import roughfrac; a test compares them)
WALL_KINDS = ("gaussian", "planar", "pyramid-horizontal", "pyramid-vertical", "pyramid-checkerboard", "pyramid-random")
KERNEL_DIAMETERS = 1.5
"""The coupling kernel's width (its standard deviation) in diameters of the smallest grain (the runner's)."""
JRC_MAX = 85.2671  # the Xie–Pariseau coefficient: JRC = 85.2671 (D - 1)^0.5679 reaches it at D = 2


class _Table:
    """A TOML table being read: typed getters that name the key path; leftovers are errors."""

    def __init__(self, data, path: str):
        if not isinstance(data, dict):
            raise ValueError(f"{path or 'the config'} must be a table, not {type(data).__name__} {data!r}")
        self.data, self.path, self.used, self.allowed = data, path, set(), ()

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default=None, *, required=False):
        if name not in self.data:
            if required:
                raise ValueError(f"{self.key(name)} is missing (required)")
            return default
        self.used.add(name)
        return self.data[name]

    def table(self, name: str, *, required=False):
        value = self.raw(name, None, required=required)
        return None if value is None else _Table(value, self.key(name))

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            where = f"in [{self.path}]" if self.path else "at the top level"
            raise ValueError(f"unknown key(s) {', '.join(self.key(k) for k in unknown)} {where}; "
                             f"allowed here: {', '.join(self.allowed)}")

    def quantity(self, name, dimension, default=None, *, required=False, lo=None, hi=None, lo_open=True,
                 hi_open=False, unit_required=False):
        value = self.raw(name, default, required=required)
        if value is None:
            return None
        return quantity(self.key(name), value, dimension, lo, hi, lo_open, hi_open, unit_required)

    def number(self, name, default=None, *, required=False, lo=None, hi=None, lo_open=False, hi_open=False):
        value = self.raw(name, default, required=required)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{self.key(name)} = {value!r} must be a number")
        return in_range(self.key(name), float(value), lo, hi, lo_open, hi_open, "")

    def integer(self, name, default=None, *, required=False, lo=None):
        value = self.raw(name, default, required=required)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{self.key(name)} = {value!r} must be an integer")
        if lo is not None and value < lo:
            raise ValueError(f"{self.key(name)} = {value!r} must be an integer >= {lo}")
        return int(value)

    def choice(self, name, choices, default=None, *, required=False):
        value = self.raw(name, default, required=required)
        if value is None:
            return None
        if value not in choices:
            raise ValueError(f"{self.key(name)} = {value!r} must be one of {tuple(choices)}")
        return value

    def boolean(self, name, default=None):
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise ValueError(f"{self.key(name)} = {value!r} must be true or false")
        return value

    def list(self, name, default=None, *, required=False):
        value = self.raw(name, default, required=required)
        if value is None:
            return None
        if not isinstance(value, list) or not value:
            raise ValueError(f"{self.key(name)} = {value!r} must be a non-empty list")
        return value


def quantities(key, values, dimension, **kw):
    return tuple(quantity(f"{key}[{i}]", v, dimension, **kw) for i, v in enumerate(values))


@dataclass(frozen=True)
class RunControl:
    """``[run]``: simulated time [s], seed, DEM step [s] (None: automatic) and the impact speed [m/s] the
    automatic step resolves; ``dem_steps_per_fluid_step`` (003: the DEM step is 1/10 of the CFD step), an int
    or ``"auto"`` (chosen before every fluid step from the Courant number and the drag's relaxation times,
    ``transport.substeps``)."""

    duration: float
    seed: int
    dt: float | None
    max_impact_speed: float
    dem_steps_per_fluid_step: int | str


@dataclass(frozen=True)
class FractureGeometry:
    """``[geometry.fracture]``: the fields of roughfrac's ``FractureSpec`` [m, deg] and its wall / mesh
    options, for the CLI to build the fracture at the edge."""

    main_length: float
    height: float
    main_aperture: float
    branch_length: float
    branch_aperture: float
    angle_deg: float
    position: float
    layout: str
    walls: str
    jrc: float | None
    corr_length: float | None
    rms: float | None
    mated: bool
    shear: float
    spacing: float
    mesh: str
    cell_size: float | None
    junction_size: float | None
    layers: int
    seed: int

    @property
    def inlet_area(self) -> float:
        """The inlet face, the main fracture's end: ``height x main_aperture`` [m²]."""
        return self.height * self.main_aperture

    def spec_fields(self) -> dict:
        """Keyword arguments for ``roughfrac.solids.FractureSpec``."""
        return {k: getattr(self, k) for k in ("main_length", "height", "main_aperture", "branch_length",
                                              "branch_aperture", "angle_deg", "position", "layout")}


@dataclass(frozen=True)
class MeshGeometry:
    """``[geometry.mesh]``: a gmsh volume mesh, wall STL files, the inlet area [m²] (optional) and a
    roughfrac ``summary.json`` (optional, gives the segment layout for the metrics)."""

    msh: Path
    walls: tuple
    inlet_area: float | None
    summary: Path | None


@dataclass(frozen=True)
class FluidConfig:
    """``[fluid]``: viscosity [Pa s], density [kg/m³], and the clean-fluid inlet velocity [m/s] (superficial,
    over the inlet face) or the clean-fluid rate [m³/s] (one of the two); ``model``: ``"gap"`` (gap-averaged
    flow on the mid-surfaces, default) or ``"volume"`` (3-D volume-averaged flow on the fracture's
    ``geometry.fracture.mesh``: tetrahedra, or layered prisms with hexahedra in the junction); ``lift``:
    Saffman–Mei and Magnus lift and the rotational drag torque on the grains (default false: drag and
    buoyancy only); ``spread``: how grains are handed to the cells and the fluid back to the grains. Gap
    model: ``"cell"`` (each into its own mid-surface cell, default) or ``"gaussian"`` (the 3-D model's
    kernel, 1.5 grain diameters wide, for spreading and gathering alike). Volume model: ``"gaussian"``
    (its kernel matrix, default) or ``"diffusion"`` (each grain into its cell, the cell fields smoothed by
    diffusion on the mesh to the same width, ``transport.coupling.diffusion``); read as ``"gaussian"``
    when the volume model is given the dataclass's default ``"cell"``; ``gap_closure``: the gap model's
    profile across the gap, ``"parabolic"`` (the clean-gap parabola and cubic-law friction, default) or
    ``"brinkman"`` (the Brinkman slot of the grains' drag per unit volume: friction ``(12 μ/b²) φ(λ)``
    and the Brinkman profile, docs/gap_model.md); ``gap_edges``: ``"free_slip"`` (no in-plane viscous
    stress, default) or ``"no_slip"`` (the in-plane viscous stress ``μ ∇²ū`` with no-slip wall edges: the
    floor and ceiling of a slot); ``kernel_width_across`` [m]: the volume model's diffusion kernel's
    standard deviation across the gap (None, default: isotropic, the kernel width 1.5 d every way), in
    (0, 1.5 d] of the smallest grain: narrow across the gap, wide in its plane (docs/gap_model.md, "An
    anisotropic 3-D kernel"); ``pressure_force``: model A's pressure-gradient force of the dynamic pressure,
    ``-V_p grad p``, on the grains beside the buoyancy (default false; docs/physics.md, "Coupling model");
    ``gap_drag``: the gap model's drag on the fluid, ``"explicit"`` (default: a force of the last velocity) or
    ``"implicit"`` (as the volume model: on each cell's own velocity, ``transport.fluid_models.GapModel``)."""

    viscosity: float
    density: float
    inlet_velocity: float | None
    rate: float | None
    model: str = "gap"
    lift: bool = False
    spread: str = "cell"
    gap_closure: str = "parabolic"
    gap_edges: str = "free_slip"
    kernel_width_across: float | None = None
    pressure_force: bool = False
    gap_drag: str = "explicit"


@dataclass(frozen=True)
class ParticlesConfig:
    """``[particles]``: the material (its density is the grains' [kg/m³]), and the default grain size [m]
    and shape mix of stages that name none."""

    material: Material
    diameter: float
    shapes: tuple
    shape_fractions: tuple

    @property
    def density(self) -> float:
        return self.material.density


@dataclass(frozen=True)
class InjectionConfig:
    """``[injection]``: loading [kg/m³ of clean fluid] as given (value, unit), the stages, the sequence
    name (or ``"stages"``) and the largest solids fraction the inlet may carry."""

    loading: float
    loading_given: str
    stages: tuple
    sequence: str
    max_inlet_volume_fraction: float


@dataclass(frozen=True)
class OutputsConfig:
    """``[outputs]``: cadences in simulated time [s]."""

    timeseries: float
    snapshots: float
    checkpoints: float


@dataclass(frozen=True)
class MetricsConfig:
    """``[metrics]``: bed-profile bin width [m], deposition thresholds, front bin count, wall margin [m]."""

    bin_width: float
    criteria: DepositionCriteria
    front_min_count: int
    wall_margin: float
    dune_window: float | None


@dataclass(frozen=True)
class RunConfig:
    """A validated run; ``source`` is the TOML file (None when parsed from a mapping)."""

    run: RunControl
    geometry: FractureGeometry | MeshGeometry
    fluid: FluidConfig
    particles: ParticlesConfig
    injection: InjectionConfig
    outputs: OutputsConfig
    metrics: MetricsConfig
    source: Path | None = None

    @property
    def inlet_area(self) -> float | None:
        return self.geometry.inlet_area

    @property
    def clean_rate(self) -> float:
        """Clean-fluid rate [m³/s]: the given rate, or inlet velocity x inlet area."""
        if self.fluid.rate is not None:
            return self.fluid.rate
        return self.fluid.inlet_velocity * self.inlet_area

    @property
    def inlet_velocity(self) -> float | None:
        if self.fluid.inlet_velocity is not None:
            return self.fluid.inlet_velocity
        return None if self.inlet_area is None else self.fluid.rate / self.inlet_area

    @property
    def diameters(self) -> tuple:
        """All grain sizes injected [m], ascending."""
        return tuple(sorted({d for s in self.injection.stages for d in s.diameters}))

    @property
    def shapes(self) -> tuple:
        return tuple(n for n in SHAPES if any(n in s.shapes for s in self.injection.stages))

    def layout(self) -> FractureLayout:
        """The segment layout for the metrics: from the fracture block, or from the mesh's roughfrac
        ``summary.json``; ``metrics.wall_margin`` as its margin."""
        margin = self.metrics.wall_margin
        if isinstance(self.geometry, FractureGeometry):
            return FractureLayout(**self.geometry.spec_fields(), wall_margin=margin)
        if self.geometry.summary is None:
            raise ValueError("the segment metrics need the fracture layout: give geometry.mesh.summary "
                             "(roughfrac's summary.json)")
        import json

        spec = json.loads(self.geometry.summary.read_text(encoding="utf-8")).get("spec")
        if not isinstance(spec, dict):
            raise ValueError(f"geometry.mesh.summary = {str(self.geometry.summary)!r} has no 'spec' table")
        return FractureLayout.from_spec(spec, wall_margin=margin)


def _run_section(t: _Table) -> RunControl:
    t.allowed = ("duration", "seed", "dt", "max_impact_speed", "dem_steps_per_fluid_step")
    duration = t.quantity("duration", "time", required=True, lo=0)
    seed = t.integer("seed", required=True, lo=0)
    dt = t.raw("dt", "auto")
    if dt != "auto":
        dt = quantity(t.key("dt"), dt, "time", lo=0, hi=duration)
    else:
        dt = None
    v = t.quantity("max_impact_speed", "velocity", 1.0, lo=0)
    if t.has("dem_steps_per_fluid_step") and isinstance(t.data["dem_steps_per_fluid_step"], str):
        k = t.raw("dem_steps_per_fluid_step")
        if k != "auto":
            raise ValueError(f"{t.key('dem_steps_per_fluid_step')} = {k!r} must be an integer >= 1 or \"auto\"")
    else:
        k = t.integer("dem_steps_per_fluid_step", 10, lo=1)
    t.finish()
    return RunControl(duration, seed, dt, v, k)


def _fracture_section(t: _Table) -> FractureGeometry:
    t.allowed = ("main_length", "height", "main_aperture", "branch_length", "branch_aperture", "angle_deg",
                 "position", "layout", "walls", "jrc", "corr_length", "rms", "mated", "shear", "spacing", "mesh",
                 "cell_size", "junction_size", "layers", "seed")
    L = t.quantity("main_length", "length", required=True, lo=0)
    H = t.quantity("height", "length", required=True, lo=0)
    w = t.quantity("main_aperture", "length", required=True, lo=0)
    lb = t.quantity("branch_length", "length", 0.0, lo=0, lo_open=False)
    wb = t.quantity("branch_aperture", "length", None if lb > 0 else 1e-3, required=lb > 0, lo=0)
    angle = t.number("angle_deg", 90.0, lo=15, hi=90)
    pos = t.number("position", 0.5, lo=0, hi=1, lo_open=True, hi_open=True)
    layout = t.choice("layout", ("x", "t"), "x")
    walls = t.choice("walls", WALL_KINDS, "gaussian")
    jrc = t.number("jrc", None, lo=0, hi=JRC_MAX, hi_open=True)
    corr = t.quantity("corr_length", "length", None, lo=0)
    if walls == "gaussian":
        if jrc is not None and corr is not None:
            raise ValueError(f"give {t.key('jrc')} or {t.key('corr_length')}, not both")
        if jrc is None and corr is None:
            raise ValueError(f"gaussian walls need {t.key('jrc')} (in [0, {JRC_MAX})) or {t.key('corr_length')}")
    elif jrc is not None or corr is not None:
        raise ValueError(f"{t.key('jrc')} / {t.key('corr_length')} are for walls = 'gaussian', not {walls!r}")
    rms = t.quantity("rms", "length", None, lo=0)
    mated = t.boolean("mated", True)
    shear = t.quantity("shear", "length", 0.0)
    spacing = t.quantity("spacing", "length", 5e-4, lo=0, hi=min(w, wb) if lb > 0 else w)
    mesh = t.choice("mesh", ("tet", "layered"), "tet")
    cell = t.quantity("cell_size", "length", None, lo=0)
    junction = t.quantity("junction_size", "length", None, lo=0)
    layers = t.integer("layers", 8, lo=1)
    seed = t.integer("seed", 0, lo=0)
    t.finish()
    return FractureGeometry(L, H, w, lb, wb, angle, pos, layout, walls, jrc, corr, rms, mated, shear, spacing,
                            mesh, cell, junction, layers, seed)


def _mesh_section(t: _Table, base: Path) -> MeshGeometry:
    t.allowed = ("msh", "walls", "inlet_area", "summary")

    def existing(key, value, suffixes):
        if not isinstance(value, str):
            raise ValueError(f"{key} = {value!r} must be a file name")
        p = Path(value)
        p = p if p.is_absolute() else base / p
        if p.suffix.lower() not in suffixes:
            raise ValueError(f"{key} = {value!r} must end in {' or '.join(suffixes)}")
        if not p.is_file():
            raise FileNotFoundError(f"{key} = {value!r}: no such file {p}")
        return p

    msh = existing(t.key("msh"), t.raw("msh", required=True), (".msh",))
    walls = t.list("walls", None)
    walls = () if walls is None else tuple(existing(f"{t.key('walls')}[{i}]", v, (".stl",))
                                           for i, v in enumerate(walls))
    area = t.quantity("inlet_area", "area", None, lo=0)
    summary = t.raw("summary", None)
    summary = None if summary is None else existing(t.key("summary"), summary, (".json",))
    t.finish()
    return MeshGeometry(msh, walls, area, summary)


def _fluid_section(t: _Table) -> FluidConfig:
    t.allowed = ("viscosity", "density", "inlet_velocity", "rate", "model", "lift", "spread", "gap_closure",
                 "gap_edges", "kernel_width_across", "pressure_force", "gap_drag")
    mu = t.quantity("viscosity", "viscosity", required=True, lo=0)
    rho = t.quantity("density", "density", required=True, lo=0)
    u = t.quantity("inlet_velocity", "velocity", None, lo=0)
    q = t.quantity("rate", "rate", None, lo=0)
    if (u is None) == (q is None):
        raise ValueError(f"give one of {t.key('inlet_velocity')} [m/s] or {t.key('rate')} [m³/s, clean fluid]")
    model = t.choice("model", ("gap", "volume"), "gap")
    lift = t.boolean("lift", False)
    spreads = {"gap": ("cell", "gaussian"), "volume": ("gaussian", "diffusion")}[model]
    spread = t.raw("spread", spreads[0])
    if spread not in spreads:
        raise ValueError(f"{t.key('spread')} = {spread!r} must be one of {spreads} for model = {model!r}")
    closure = t.choice("gap_closure", ("parabolic", "brinkman"), "parabolic")
    if closure != "parabolic" and model != "gap":
        raise ValueError(f"{t.key('gap_closure')} = {closure!r} is for model = 'gap' (the volume model resolves "
                         "the flow across the gap)")
    edges = t.choice("gap_edges", ("free_slip", "no_slip"), "free_slip")
    if edges != "free_slip" and model != "gap":
        raise ValueError(f"{t.key('gap_edges')} = {edges!r} is for model = 'gap' (the volume model has no-slip "
                         "walls)")
    across = t.quantity("kernel_width_across", "length", None, lo=0)
    if across is not None and (model, spread) != ("volume", "diffusion"):
        raise ValueError(f"{t.key('kernel_width_across')} = {t.raw('kernel_width_across')!r} is for model = "
                         f"'volume' with spread = 'diffusion', not model = {model!r}, spread = {spread!r}")
    pressure_force = t.boolean("pressure_force", False)
    gap_drag = t.choice("gap_drag", ("explicit", "implicit"), "explicit")
    if gap_drag != "explicit" and model != "gap":
        raise ValueError(f"{t.key('gap_drag')} = {gap_drag!r} is for model = 'gap' (the volume model always takes "
                         "the drag implicitly)")
    t.finish()
    return FluidConfig(mu, rho, u, q, model, lift, spread, closure, edges, across, pressure_force, gap_drag)


def _shape_mix(t: _Table, key_shapes, key_fractions, default_shapes, default_fractions):
    shapes = t.list(key_shapes, None)
    if shapes is None:
        if t.has(key_fractions):
            raise ValueError(f"{t.key(key_fractions)} needs {t.key(key_shapes)}")
        return default_shapes, default_fractions
    for i, s in enumerate(shapes):
        if s not in SHAPES:
            raise ValueError(f"{t.key(key_shapes)}[{i}] = {s!r} must be one of {SHAPES}")
    fr = t.list(key_fractions, [1.0 / len(shapes)] * len(shapes))
    if len(fr) != len(shapes) or not all(isinstance(f, (int, float)) and not isinstance(f, bool) for f in fr):
        raise ValueError(f"{t.key(key_fractions)} = {fr!r} must hold {len(shapes)} numbers (one per shape)")
    if not all(f >= 0 for f in fr) or abs(sum(fr) - 1) > 1e-9:
        raise ValueError(f"{t.key(key_fractions)} = {fr!r} must be numbers >= 0 summing to 1")
    return tuple(shapes), tuple(float(f) for f in fr)


def _particles_section(t: _Table) -> ParticlesConfig:
    t.allowed = ("density", "young", "poisson", "restitution", "friction", "rolling_friction", "rolling_model",
                 "diameter", "shapes", "shape_fractions")
    rho = t.quantity("density", "density", required=True, lo=0)
    young = t.quantity("young", "pressure", required=True, lo=0)
    nu = t.number("poisson", required=True, lo=-1, hi=0.5, lo_open=True, hi_open=True)
    e = t.number("restitution", required=True, lo=0, hi=1, lo_open=True)
    mu = t.number("friction", required=True, lo=0)
    mur = t.number("rolling_friction", required=True, lo=0)
    model = t.choice("rolling_model", ("off", "cdt", "epsd2"), "cdt" if mur > 0 else "off")
    d = t.quantity("diameter", "length", required=True, lo=0)
    shapes, fr = _shape_mix(t, "shapes", "shape_fractions", ("S3",), (1.0,))
    t.finish()
    try:
        material = Material(density=rho, young=young, poisson=nu, restitution=e, friction=mu, rolling_friction=mur,
                            rolling_model=model)
    except ValueError as exc:  # Material names the field; add the section
        raise ValueError(f"particles.{exc}") from None
    return ParticlesConfig(material, d, shapes, fr)


def _check_fits(keys, diameters, shapes, aperture: float | None) -> None:
    """Every grain's circumscribed diameter ``d / sphericity`` must pass the inlet aperture."""
    if aperture is None:
        return
    from .dem.clumps import BUILTIN_SPHERICITY

    for key, d in zip(keys, diameters):
        for s in shapes:
            if d / BUILTIN_SPHERICITY[s] >= aperture:
                raise ValueError(
                    f"{key} = {d:g} m: a {s} grain (circumscribed diameter {d / BUILTIN_SPHERICITY[s]:.4g} m) does "
                    f"not pass the {aperture:g} m inlet aperture (geometry.fracture.main_aperture); {s} grains "
                    f"need a diameter in (0, {aperture * BUILTIN_SPHERICITY[s]:.4g}) m")


def _stage(t: _Table, loading: float, particles: ParticlesConfig, aperture: float | None) -> Stage:
    t.allowed = ("diameters", "size_fractions", "shapes", "shape_fractions", "duration", "clean_volume", "loading",
                 "name")
    d = t.list("diameters", None)
    keys = [f"{t.key('diameters')}[{i}]" for i in range(len(d))] if d is not None else ["particles.diameter"]
    d = (particles.diameter,) if d is None else quantities(t.key("diameters"), d, "length", lo=0)
    w = t.list("size_fractions", [1.0 / len(d)] * len(d))
    shapes, sf = _shape_mix(t, "shapes", "shape_fractions", particles.shapes, particles.shape_fractions)
    _check_fits(keys, d, shapes, aperture)
    dur = t.quantity("duration", "time", None, lo=0)
    vol = t.quantity("clean_volume", "volume", None, lo=0)
    c = t.quantity("loading", "loading", None, lo=0, lo_open=False, unit_required=True)
    name = t.raw("name", "")
    t.finish()
    try:
        return Stage(loading if c is None else c, d, tuple(w), shapes, sf, dur, vol, str(name))
    except ValueError as exc:
        raise ValueError(f"{t.path}: {exc}") from None


def _injection_section(t: _Table, particles: ParticlesConfig, duration: float,
                       aperture: float | None) -> InjectionConfig:
    t.allowed = ("loading", "sequence", "diameters", "size_fractions", "duration", "clean_volume", "stages",
                 "max_inlet_volume_fraction")
    given = t.raw("loading", required=True)
    c = quantity(t.key("loading"), given, "loading", lo=0, lo_open=False, unit_required=True)
    mx = t.number("max_inlet_volume_fraction", RSA_JAMMING_FRACTION, lo=0, hi=RSA_JAMMING_FRACTION, lo_open=True)
    if t.has("stages"):
        for k in ("sequence", "diameters", "size_fractions", "duration", "clean_volume"):
            if t.has(k):
                raise ValueError(f"{t.key(k)} is for a sequence; with [[{t.key('stages')}]] each stage carries it")
        raw = t.list("stages")
        stages = tuple(_stage(_Table(s, f"{t.key('stages')}[{i}]"), c, particles, aperture)
                       for i, s in enumerate(raw))
        seq = "stages"
    else:
        seq = t.choice("sequence", SEQUENCES, "mixed")
        d = t.list("diameters", None)
        keys = [f"{t.key('diameters')}[{i}]" for i in range(len(d))] if d is not None else ["particles.diameter"]
        d = (particles.diameter,) if d is None else quantities(t.key("diameters"), d, "length", lo=0)
        _check_fits(keys, d, particles.shapes, aperture)
        w = t.list("size_fractions", None)
        dur = t.quantity("duration", "time", None, lo=0, hi=duration)
        vol = t.quantity("clean_volume", "volume", None, lo=0)
        if seq != "mixed" and dur is None and vol is None:
            dur = duration
        try:
            stages = build_sequence(seq, d, loading=c, duration=dur, clean_volume=vol, size_fractions=w,
                                    shapes=particles.shapes, shape_fractions=particles.shape_fractions)
        except ValueError as exc:
            raise ValueError(f"{t.path}: {exc}") from None
    for k, s in enumerate(stages[:-1]):
        if s.open_ended:
            raise ValueError(f"{t.key('stages')}[{k}] has neither duration nor clean_volume; only the last "
                             "stage may be open-ended")
    for k, s in enumerate(stages):
        try:
            check_inlet_loading(s.loading, particles.density, max_volume_fraction=mx)
        except ValueError as exc:
            where = t.key("loading") if seq != "stages" else f"{t.key('stages')}[{k}].loading"
            raise ValueError(f"{where}: {exc}") from None
    t.finish()
    return InjectionConfig(c, str(given), stages, seq, mx)


def _outputs_section(t: _Table, duration: float) -> OutputsConfig:
    t.allowed = ("timeseries", "snapshots", "checkpoints")
    vals = [t.quantity(k, "time", required=True, lo=0, hi=duration) for k in t.allowed]
    t.finish()
    return OutputsConfig(*vals)


def _metrics_section(t: _Table | None) -> MetricsConfig:
    t = t or _Table({}, "metrics")
    t.allowed = ("bin_width", "deposit_speed", "contact_gap", "wall_support", "front_min_count", "wall_margin",
                 "dune_window")
    bw = t.quantity("bin_width", "length", required=True, lo=0)
    crit = DepositionCriteria(t.quantity("deposit_speed", "velocity", DepositionCriteria.speed, lo=0),
                              t.quantity("contact_gap", "length", DepositionCriteria.contact_gap, lo=0,
                                         lo_open=False),
                              t.boolean("wall_support", DepositionCriteria.wall_support))
    n = t.integer("front_min_count", 1, lo=1)
    margin = t.quantity("wall_margin", "length", 0.0, lo=0, lo_open=False)
    window = t.quantity("dune_window", "length", None, lo=0)
    t.finish()
    return MetricsConfig(bw, crit, n, margin, window)


def parse_config(data: dict, base_dir=".", source: Path | None = None) -> RunConfig:
    """Validate a mapping (a parsed TOML document); relative file names are taken from ``base_dir``."""
    top = _Table(data, "")
    top.allowed = ("run", "geometry", "fluid", "particles", "injection", "outputs", "metrics")
    run = _run_section(top.table("run", required=True))
    g = top.table("geometry", required=True)
    g.allowed = ("fracture", "mesh")
    if g.has("fracture") == g.has("mesh"):
        raise ValueError("give exactly one of [geometry.fracture] (built by roughfrac) or [geometry.mesh] (files)")
    geometry = _fracture_section(g.table("fracture")) if g.has("fracture") else _mesh_section(g.table("mesh"),
                                                                                                Path(base_dir))
    g.finish()
    fluid = _fluid_section(top.table("fluid", required=True))
    if fluid.rate is None and geometry.inlet_area is None:
        raise ValueError("fluid.inlet_velocity needs the inlet area: give geometry.mesh.inlet_area [m²] "
                         "or fluid.rate [m³/s] instead")
    particles = _particles_section(top.table("particles", required=True))
    aperture = geometry.main_aperture if isinstance(geometry, FractureGeometry) else None
    injection = _injection_section(top.table("injection", required=True), particles, run.duration, aperture)
    outputs = _outputs_section(top.table("outputs", required=True), run.duration)
    metrics = _metrics_section(top.table("metrics", required=True))
    top.finish()
    cfg = RunConfig(run, geometry, fluid, particles, injection, outputs, metrics, source)
    if fluid.kernel_width_across is not None and fluid.kernel_width_across > KERNEL_DIAMETERS * min(cfg.diameters):
        raise ValueError(f"fluid.kernel_width_across = {fluid.kernel_width_across:g} m must be at most the kernel "
                         f"width {KERNEL_DIAMETERS:g} d = {KERNEL_DIAMETERS * min(cfg.diameters):g} m (d the "
                         "smallest grain)")
    if run.dt is not None:
        t_r = min_rayleigh_time(cfg)
        if run.dt > 0.2 * t_r:
            raise ValueError(f"run.dt = {run.dt:g} s must lie in (0, {0.2 * t_r:.4g}] s: at most 0.2 of the "
                             f"Rayleigh time {t_r:.4g} s of the smallest sphere (E = {particles.material.young:g} "
                             "Pa); reduce particles.young or dt (see docs/studies.md)")
    return cfg


def load_config(path) -> RunConfig:
    """Read and validate a TOML run file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"config file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    return parse_config(data, path.parent, path.resolve())
