"""The schema's sections, one class per ``[section]`` of a case file: its keys, their units,
ranges and defaults, and the checks within a section."""

from __future__ import annotations

import math

import numpy as np
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PrivateAttr, create_model, field_serializer, model_validator

from wavebed import units
from wavebed.quantities import (
    Acceleration,
    Density,
    Friction,
    KinematicViscosity,
    Length,
    PressureGradient,
    Rate,
    SIUnit,
    Time,
    Velocity,
    quantity,
    registered,
)
from wavebed.output import output_writers
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.physics.closures import closures
from wavebed.physics.contact import LAW_KEYS, SLOTS, ContactLaw, damping_models, incompatibility, normal_models, parameters_of_every_model, rolling_models, tangential_models
from wavebed.physics.drag import drag_laws
from wavebed.physics.fluctuations import fluctuation_models
from wavebed.physics.forcing import SERIES_KEYS, forcing_kinds, free_stream_laws
from wavebed.physics.porosity import porosity_schemes
from wavebed.physics.sizes import size_distributions
from wavebed.physics import walls
from wavebed.physics.walls import side_wall_laws
from wavebed.physics.sizes import MassCurve, lognormal_curve


MAX_GRAINS = 10_000_000
"""The most grains a case may ask for (about 5 GB of state on the host)."""


DEEP_WATER_KH = 20.0
"""Largest kh of [waves]: beyond it the orbital motion at the bed (∝ 1/sinh kh) is below 1e-8 of the surface's."""


def _device(value: Any) -> Any:
    if isinstance(value, str) and (value in ("cpu", "cuda") or (value.startswith("cuda:") and value[5:].isdigit())):
        return value
    raise ValueError(f"unknown device {value!r}; allowed: 'cpu', 'cuda', 'cuda:N'")


class Section(BaseModel):
    # strict: a boolean is not a number, nor a float an integer; inf and nan are never a value
    model_config = ConfigDict(extra="forbid", validate_assignment=True, use_attribute_docstrings=True, strict=True, allow_inf_nan=False)

    def written(self, key: str) -> Any:
        """The value a case file writes for ``key``: the key's own, unless the section derived it from a word ("auto")."""
        return getattr(self, key)

    def _refuse_unread(self, section: str, unread: list[str], by: str, reads: list[str]) -> None:
        """Refuse a key in ``unread`` (not read by ``by``) that was changed from its default; a
        written-out case holds every key at its default, so only a changed one is an error."""
        for key in sorted(set(unread) & self.model_fields_set):
            if getattr(self, key) != type(self).model_fields[key].default:
                raise ValueError(f"{section}.{key} = {getattr(self, key)!r} is not read by {by}; it reads: {', '.join(reads)}")


class DomainConfig(Section):
    """The vertical x–z slice the grains live in."""

    length: Annotated[Length, Field(le=100)] = 0.20
    """Length of the domain along the wave, x."""
    height: Annotated[Length, Field(le=100)] = 0.10
    """Height of the domain, z; a grain above it stops the run."""
    periodic_x: bool = True
    """Grains leaving through x = L re-enter at x = 0 with their velocity; if false, walls at x = 0 and x = L."""
    width: Annotated[Length, Field(le=10)] | None = None
    """Width of a 3D bed along y (grains move and spin freely in space, and the fluid is the water column); default none: the paper's quasi-2D slice, grain centres in y = 0."""
    periodic_y: bool = True
    """For a 3D bed: grains leaving through y = width re-enter at y = 0; if false, smooth side walls at y = 0 and y = width (a narrow flume, whose walls also drag on the water column)."""


class GrainsConfig(Section):
    """The mobile grains: spheres whose centres move in the x–z plane."""

    diameter: Annotated[Length, Field(ge=1.0e-6, le=0.1)] = 2.0e-3
    """Grain diameter d (the mean one when polydisperse)."""
    density: Density = 2650.0
    """Grain density ρ_s (quartz: 2650)."""
    count: int | None = Field(default=None, ge=0, le=MAX_GRAINS)
    """Number of mobile grains; give this or `layers`. 0: clear water over the fixed floor (`bed.roughness`), a column or grid case only."""
    layers: float | None = Field(default=None, gt=0, le=10000)
    """Number of grain layers instead of `count`: count = layers × length / diameter (a 3D bed: layers × length × width / diameter²)."""
    distribution: Annotated[str, registered(size_distributions), size_distributions] = "uniform"
    """How the diameters are drawn: "uniform" d (1 ± polydispersity) by number; "lognormal" by mass, d50 = diameter and geometric_std; "sieve" a sieve curve by mass (sieve_curve). Cells and the neighbour list are sized from the largest grain."""
    polydispersity: Annotated[float, Field(ge=0, lt=0.5)] = 0.0
    """For "uniform": diameters drawn uniformly from d (1 ± polydispersity); 0 for one size."""
    geometric_std: Annotated[float, Field(ge=1.0, le=2.0)] = 1.2
    """For "lognormal": σ_g = √(d84/d16) by mass (a well-sorted sand: 1.2–1.4); the curve is cut at d50 σ_g^±2.5."""
    sieve_curve: list[list[float]] = []
    """For "sieve": [[diameter in m, percent finer by mass], ...], diameters increasing, from 0 % to 100 %; grains.diameter is then its d50."""

    @model_validator(mode="after")
    def _count_or_layers(self) -> "GrainsConfig":
        if (self.count is None) == (self.layers is None):
            raise ValueError("give exactly one of 'count' and 'layers'")
        by_kind = {"polydispersity": "uniform", "geometric_std": "lognormal", "sieve_curve": "sieve"}
        self._refuse_unread("grains", [k for k, kind in by_kind.items() if kind != self.distribution],
                            f"grains.distribution = {self.distribution!r}", [k for k, kind in by_kind.items() if kind == self.distribution])
        if self.distribution == "sieve":
            curve = self.curve()
            d50 = curve.percentile(50.0)
            if "diameter" in self.model_fields_set and not math.isclose(self.diameter, d50, rel_tol=1e-6):
                raise ValueError(f"grains.diameter = {self.diameter:g} m is not the sieve curve's d50 = {d50:.6g} m; leave it out")
            object.__setattr__(self, "diameter", d50)
        return self

    def curve(self):
        """The mass curve of a "sieve" or "lognormal" distribution (None for "uniform")."""
        if self.distribution == "lognormal":
            return lognormal_curve(self.diameter, self.geometric_std)
        if self.distribution != "sieve":
            return None
        table = self.sieve_curve
        if len(table) < 2 or any(len(row) != 2 for row in table):
            raise ValueError(f"grains.sieve_curve = {table}: give at least two [diameter, percent finer] pairs")
        d, pct = np.array([row[0] for row in table]), np.array([row[1] for row in table])
        if not (np.all(d > 0) and np.all(d <= 0.1) and np.all(np.diff(d) > 0)):
            raise ValueError(f"grains.sieve_curve = {table}: diameters must increase, from above 0 to at most 0.1 m")
        if not (np.all(np.diff(pct) >= 0) and pct[0] == 0 and pct[-1] == 100):
            raise ValueError(f"grains.sieve_curve = {table}: percent finer must rise from 0 to 100")
        if pct[1] == 0 or pct[-2] == 100:
            tail = "finest" if pct[1] == 0 else "coarsest"
            raise ValueError(f"grains.sieve_curve = {table}: its {tail} rows hold no mass (percent finer stays at {pct[1] if pct[1] == 0 else 100:g}); "
                             "allowed: one row at 0 % and one at 100 %, the sizes between holding mass")
        return MassCurve(d, pct)

    def smallest(self) -> float:
        """The smallest diameter the distribution can draw [m]: the lightest grain, whose contacts are the shortest."""
        curve = self.curve()
        return curve.smallest if curve is not None else self.diameter * (1.0 - self.polydispersity)

    def largest(self) -> float:
        """The largest diameter the distribution can draw [m]."""
        return size_distributions[self.distribution].largest(self.diameter, self.polydispersity, self.geometric_std, self.curve())

    def sample(self, count: int, rng) -> "np.ndarray":
        """``count`` diameters [m] drawn from the distribution."""
        return size_distributions[self.distribution].sample(self.diameter, self.polydispersity, self.geometric_std, self.curve(), count, rng)

    def number(self, domain_length: float, domain_width: float | None = None) -> int:
        if self.count is not None:
            return self.count
        per_layer = domain_length / self.diameter * (domain_width / self.diameter if domain_width else 1.0)
        return int(round(self.layers * per_layer))


class BedConfig(Section):
    """How the settled bed is made and where it is kept."""

    roughness: Literal["hemispheres", "random", "stepped", "flat"] = "hemispheres"
    """"hemispheres": fixed hemispheres of the grain diameter densely along z = 0 (a square array over a 3D bed's floor: a glued layer); "random": fixed grains at random places over the floor, none overlapping, their centres at random depths down to d/2 below it (a disordered floor that imposes no lattice on the bed); "stepped": the hemispheres' array with each grain at a random height, 12 levels d/12 apart around z = 0 (Frey 2014's flume bottom, beads glued at random heights); "flat": a plane wall."""
    file: str = "bed.nc"
    """Bed file, relative to the case file: written by `wavebed bed`, read by `wavebed run`; `wavebed init` names it after the case file (`case.toml`: `case.bed.nc`), and a bed file made for another case is replaced only with `wavebed bed --overwrite`."""
    seed: int = Field(default=1, ge=0, lt=2**63)
    """Seed of the random placement: the same seed gives the same bed."""
    placement_spacing: Annotated[float, Field(gt=1.0, le=3.0)] = 1.3
    """Grains start on a randomly jittered, randomly filled lattice of this spacing × the largest diameter; smaller grains share its sites, k along an axis where k fit at this spacing × their own diameter."""
    buoyancy: bool = True
    """Settle under the buoyant weight, gravity × (1 − ρ_f/ρ_s), as in still water."""
    settling_damping: Rate = 20.0
    """Rate c of a drag −c m v that acts only while settling; stands in for the water (gravity × (1 − ρ_f/ρ_s) / w_s ≈ 21 1/s for 2 mm quartz)."""
    settling_friction: Friction | None = None
    """Coulomb friction while settling (default: contact.friction); lower values pack denser, 0 gives frictionless deposition."""
    kinetic_energy_tolerance: Annotated[float, Field(gt=0, lt=1)] = 1.0e-10
    """Static equilibrium is reached when the total kinetic energy < tolerance × N m g' d."""
    max_settling_time: Annotated[Time, Field(le=1000)] = 5.0
    """Stop with an error if equilibrium is not reached by this simulated time."""
    tiles: Annotated[list[Annotated[int, Field(ge=1, le=1000)]], Field(min_length=2, max_length=2)] = [1, 1]
    """[n_x, n_y]: settle one tile of domain.length/n_x × domain.width/n_y and repeat it n_x × n_y times, contact springs and all: a large periodic bed at rest for the cost of one tile (its grains repeat at the tile's period; each tile at least 4 grain diameters across)."""
    check_interval: Annotated[Time, Field(le=10)] = 0.01
    """Simulated time between evaluations of the kinetic-energy criterion (at most max_settling_time)."""


class ContactLawKeys(Section):
    """The contact law (grain–grain, grain–hemisphere and grain–wall alike): sub-models and the
    law's own constants. :data:`ContactConfig` adds the constants each sub-model declares
    (``physics/contact.py``)."""

    normal: Annotated[str, registered(normal_models), normal_models] = "hooke"
    """Elastic normal sub-model."""
    damping: Annotated[str, registered(damping_models), damping_models] = "viscous"
    """Normal damping sub-model."""
    tangential: Annotated[str, registered(tangential_models), tangential_models] = "history"
    """Tangential sub-model."""
    friction: Friction = LAW_KEYS["friction"]
    """Coulomb friction coefficient μ (the paper's tan 30°)."""
    rolling_friction: Annotated[float, Field(ge=0, le=1)] = LAW_KEYS["rolling_friction"]
    """Rolling resistance μ_r: a torque of at most μ_r R* |F_n| against the contact's relative rotation, grain–grain and grain–wall alike; real sand is not spherical (0.05–0.3 are usual); 0: none, the paper's."""
    rolling: Annotated[str, registered(rolling_models), rolling_models] = "constant"
    """Rolling-resistance sub-model (Ai et al. 2011): "constant" torque (model A) or the elastic–plastic spring–dashpot "epsd" (model C), whose spring holds a resting grain still."""

    @model_validator(mode="after")
    def _keys_of_the_models(self) -> "ContactLawKeys":
        problem = incompatibility(self.normal, self.damping, self.tangential)
        if problem:
            raise ValueError(f"contact.{problem}")
        reads = ContactLaw.of(self).reads() + (["rolling"] if self.rolling_friction > 0.0 else [])
        unread = [key for key in [*parameters_of_every_model(), "rolling"] if key not in reads]
        by = f"the contact law {self.normal}/{self.damping}/{self.tangential} with rolling {self.rolling!r} at μ_r = {self.rolling_friction:g}"
        self._refuse_unread("contact", unread, by, reads)
        return self


def _default_models_first(key: str) -> tuple[int, int]:
    """Where a constant goes in the section: the default sub-models' first (the paper's law reads
    at the top), in the order of the slots."""
    for rank, (slot, registry) in enumerate(SLOTS.items()):
        default = ContactLawKeys.model_fields[slot].default
        if key in registry[default].parameters:
            return 0, rank
    return 1, next(rank for rank, registry in enumerate(SLOTS.values()) if any(key in registry[n].parameters for n in registry.names()))


ContactConfig = create_model(
    "ContactConfig",
    __base__=ContactLawKeys,
    __module__=__name__,
    __doc__="The contact law (grain–grain, grain–hemisphere and grain–wall alike): sub-models, the law's own constants and those its sub-models read.",
    **{key: (parameter.annotation, Field(default=parameter.default, description=parameter.description))
       for key, parameter in sorted(parameters_of_every_model().items(), key=lambda item: _default_models_first(item[0]))},
)
"""The ``[contact]`` section: :class:`ContactLawKeys` and every constant a registered sub-model
declares, with its unit, range and default (a new sub-model's keys appear here by its registration)."""


class FluidConfig(Section):
    """The water."""

    density: Density = 1000.0
    """Fluid density ρ_f (below the grains' density)."""
    kinematic_viscosity: KinematicViscosity = 1.0e-6
    """Kinematic viscosity ν."""
    gravity: Acceleration = 9.81
    """Gravitational acceleration g (acts in −z)."""


class WavesConfig(Section):
    """The waves over the bed."""

    theory: Literal["linear", "stokes2"] = "linear"
    """Wave theory: imposed above the bed in the in-bed mode (linear only), the near-bed free stream of the water column ("stokes2": second-order Stokes, velocity-skewed)."""
    depth: Annotated[Length, Field(ge=1.0e-3, le=1000)] = 0.05
    """Still-water depth h above the bed surface."""
    period: Annotated[Time, Field(ge=0.1, le=1000)] = 2.0
    """Wave period T."""
    steepness: Annotated[float, quantity(units.DIMENSIONLESS), Field(gt=0, lt=0.2), SIUnit("1")] = 0.05
    """Wave steepness H/L; the height H follows from the dispersion relation. "1/20" is accepted."""


class CouplingConfig(Section):
    """How grains and fluid act on each other, and the fluid solver in the bed (MODEL.md §1–§4)."""

    mode: Literal["none", "two_way"] = "two_way"
    """"two_way": the volume-averaged fluid and the grains exchange drag and pressure forces; "none": grains alone under their buoyant weight."""
    fluid: Annotated[str, registered(fluid_discretisations), fluid_discretisations] = "in_bed"
    """The fluid's discretisation: "in_bed", the paper's x–z grid in the bed with linear wave theory imposed above it; "column", the water column from the floor through the bed to above the boundary layer, horizontally averaged, driven by [forcing] with the closure of [column]; "grid", the same column on x–y columns of [grid], periodic, for flows that vary along the bed."""
    drag: Annotated[str, registered(drag_laws), drag_laws] = "oda1995"
    """Drag law β(ε, |u_f − u_p|)."""
    porosity: Annotated[str, registered(porosity_schemes), porosity_schemes] = "area"
    """How grains make the porosity ε of a cell ("area" is the paper's)."""
    smoothing_width: Annotated[Length, Field(le=1)] | None = None
    """Half-width of the "smoothed" porosity kernel (default: one cell)."""
    cell_size: Annotated[Length, Field(le=1)] = 5.0e-3
    """Fluid cell size Δx = Δz (the paper's 5 mm; Δx is adjusted to divide the domain length)."""
    computed_height: Annotated[Length, Field(le=100)] | None = None
    """Top of the computed fluid region; default: the whole cells below the bed surface of the bed file, so the surface layer feels the imposed wave (MODEL.md §1)."""
    fluid_every: int = Field(default=1, ge=1, le=10000)
    """The fluid steps once every this many grain steps (1 reproduces the paper); limited by the fluid CFL and diffusion numbers, and a run stops when fluid_every × dt exceeds a quarter of the shortest drag relaxation time (m + m_a)/c of a grain (docs/model.md, "The fluid's coupling interval")."""
    top: Literal["waves", "open"] = "waves"
    """Top of the computed region: wave-theory pressure and velocity, or p' = 0 with zero-gradient velocity."""
    bottom: Literal["wall", "inflow"] = "wall"
    """Bottom: impermeable no-slip wall, or a uniform upward inflow."""
    inflow_velocity: Annotated[float, quantity(units.VELOCITY), Field(ge=-10, le=10), SIUnit("m/s")] = 0.0
    """Superficial velocity through the bottom when bottom = "inflow"."""
    sides: Literal["open", "periodic"] = "open"
    """Fluid side boundaries: zero normal gradient of u, w, p' ("open", the paper's plain reading) or periodic."""
    min_porosity: Annotated[float, Field(gt=0, lt=1)] = 0.05
    """Floor on a cell's porosity (overlapping grains can fill a cell)."""
    pressure_solver: Literal["direct", "sor"] = "direct"
    """How the in-bed grid solves its pressure equation: "direct", a banded Cholesky factorisation, exact to round-off, its cost N b²/2 for N cells and a band b of the shorter side's cell count (2× when periodic); "sor", successive over-relaxation to pressure_tolerance, cheaper when both sides hold many cells."""
    pressure_tolerance: Annotated[float, quantity(units.PRESSURE), Field(gt=0, le=1.0e4), SIUnit("Pa")] = 1.0e-4
    """SOR stops when no cell changes by more than this; the direct solve stops the run if one more sweep would still change a cell by more."""
    max_pressure_iterations: int = Field(default=20000, gt=0, le=10_000_000)
    """More SOR sweeps than this stops the run as a diverging pressure solve."""
    relaxation: Annotated[float, Field(gt=0, lt=2)] = 1.7
    """Over-relaxation factor of SOR."""

    @model_validator(mode="after")
    def _solver_reads(self):
        if self.pressure_solver == "direct":
            self._refuse_unread("coupling", ["max_pressure_iterations", "relaxation"], 'pressure_solver = "direct"', ["pressure_tolerance"])
        return self


class ForcingConfig(Section):
    """What drives the water column (coupling.fluid = "column"): an oscillating tunnel, the waves of [waves], or a steady current; a current can be added to the first two. A key the kind does not read must keep its default."""

    kind: Annotated[str, registered(forcing_kinds), forcing_kinds] = "waves"
    """"tunnel": an oscillating water tunnel's free stream (the keys below); "waves": the near-bed orbital velocity of [waves]; "current": a steady current alone (pressure_gradient or bed_slope)."""
    free_stream: str = "sine"
    """Tunnel free stream U∞(t): "sine" U1 sin ωt, "stokes2" U1 sin ωt − U2 cos 2ωt (velocity-skewed), "skewed" Abreu et al. (2010) with skewness and skewness_phase (acceleration-skewed at phase 0), "csv" a time series from `file`."""
    velocity_amplitude: Annotated[Velocity, Field(gt=0, le=10)] = 1.0
    """Tunnel free-stream amplitude U1."""
    period: Annotated[Time, Field(le=1000)] = 5.0
    """Tunnel oscillation period T."""
    second_harmonic: Annotated[Velocity, Field(ge=0, le=10)] = 0.0
    """U2 of the "stokes2" free stream."""
    skewness: Annotated[float, quantity(units.DIMENSIONLESS), Field(ge=0, le=0.9), SIUnit("1")] = 0.0
    """Abreu et al.'s r of the "skewed" free stream (0: a sine)."""
    skewness_phase: Annotated[float, quantity(units.DIMENSIONLESS), Field(ge=-math.pi, le=math.pi), SIUnit("rad")] = 0.0
    """Abreu et al.'s φ: 0 acceleration-skewed, "-90 deg" velocity-skewed."""
    file: str | None = None
    """CSV of the "csv" free stream, relative to the case file: the header line `time_s,velocity_m_s`, then rows of two numbers separated by commas, times from 0 rising strictly, |U| <= 10 m/s; read and checked when the case is loaded."""
    repeat: bool = True
    """Repeat the CSV series with its length as period (else it holds its last value)."""
    pressure_gradient: Annotated[PressureGradient, Field(ge=-1.0e5, le=1.0e5)] = 0.0
    """A steady pressure gradient dp/dx that drives a current (negative for a current in +x); grains feel it too."""
    bed_slope: Annotated[float, quantity(units.DIMENSIONLESS), Field(gt=-0.2, lt=0.2), SIUnit("1")] = 0.0
    """Sine of the bed's slope, positive downhill along +x: gravity drives a current and pulls the grains along x."""

    @model_validator(mode="after")
    def _keys_of_the_kind(self) -> "ForcingConfig":
        reads = forcing_kinds[self.kind].keys
        self._refuse_unread("forcing", [k for k in type(self).model_fields if k not in reads and k != "kind"], f"forcing kind {self.kind!r}", list(reads))
        allowed = free_stream_laws.names() + ["csv"]
        if self.free_stream not in allowed:
            raise ValueError(f"forcing.free_stream = {self.free_stream!r}: unknown; known: {', '.join(allowed)}")
        if (self.free_stream == "csv") != (self.file is not None):
            raise ValueError("forcing.file is given exactly when forcing.free_stream = 'csv'")
        if "free_stream" in reads:
            read = SERIES_KEYS if self.free_stream == "csv" else free_stream_laws[self.free_stream].keys
            every = set(SERIES_KEYS).union(*(free_stream_laws[name].keys for name in free_stream_laws.names()))
            self._refuse_unread("forcing", sorted(every - set(read)), f"forcing.free_stream = {self.free_stream!r}", list(read))
        return self


def older_fluctuation_switch(value):
    """column.velocity_fluctuations as a switch, as case files wrote it before the models had names: refused with the names to write."""
    if isinstance(value, bool):
        raise ValueError(f"{str(value).lower()} is the older switch; write \"{'random_walk' if value else 'none'}\" for it "
                         f"(known: {', '.join(fluctuation_models.names())})")
    return value


class ColumnConfig(Section):
    """The water column (coupling.fluid = "column"): its cells, its top and its turbulence closure."""

    closure: Annotated[str, registered(closures), closures] = "mixing_length"
    """Turbulence closure of the column."""
    top: Annotated[Length, Field(le=100)] | None = None
    """Top of the column above the floor (free slip); default: bed surface + max(10 δ_w, 20 d), δ_w the wave boundary layer's thickness, at most the water depth for waves; needed for a current alone."""
    cell_size: Annotated[Length, Field(le=0.1)] | None = None
    """Cell height up to uniform_height (default d/10; cells may be finer than a grain)."""
    uniform_height: Annotated[Length, Field(le=100)] | None = None
    """Cells are cell_size up to this height above the floor, then grow by `stretching` (default: bed surface + 5 d)."""
    stretching: Annotated[float, Field(ge=1.0, le=1.5)] = 1.1
    """Ratio of each cell's height to the one below it above uniform_height."""
    floor_roughness: Annotated[float, quantity(units.LENGTH), Field(ge=0, le=1), SIUnit("m")] | None = None
    """Nikuradse k_s of the floor under the bed (0: smooth, van Driest damping); default the grain diameter."""
    max_solid_fraction: Annotated[float, Field(ge=0, lt=1)] = 0.0
    """φ_max of the mixing length's damping in the bed (Li & Sawamoto 1995); 0: the column's largest solid fraction."""
    smoothing: Annotated[float, Field(ge=0.5, le=5)] | None = None
    """Half-width of the biweight kernel over which a grain sees the bed's porosity, in largest grain diameters (default 1.25: each layer of a packed bed, the top one included, then feels Ergun's drag within 6 %)."""
    bed_solid_fraction: Annotated[float, Field(gt=0, lt=0.7)] = 0.3
    """φ_c: within the kernel a cell counts as bed in proportion to its solid fraction up to this value, so the clear water over a bed does not dilute the porosity its top grains see."""
    channel_width: Annotated[Length, Field(le=1)] | None = None
    """Width of a narrow flume (a quasi-2D channel of plane grains, as Frey 2014's): the grains fill it, and its two smooth side walls drag on the water; default: no side walls, the grains fill a slab one grain thick."""
    side_wall_friction: Annotated[str, registered(side_wall_laws), side_wall_laws] = walls.DEFAULT
    """Friction law of the flume's side walls on the water (column.channel_width, or a 3D bed between side walls): "smooth", smooth plane walls (plane Poiseuille flow when laminar, Prandtl's smooth-wall law when turbulent); "hydroforceengine", Graf & Altinakar's law as Yade's HydroForceEngine evaluates it (natural logarithm), to run like for like against that peer: it gives less friction than laminar flow would."""
    lift_coefficient: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Shear lift on the grains, F_L = ½ ρ C_L (π d²/4)(u_r,top² − u_r,bottom²) (Wiberg & Smith 1985 use 0.2); 0: none."""
    added_mass_coefficient: Annotated[float, Field(ge=0, le=1)] = 0.0
    """Added mass C_A ρ V (∂u_f/∂t − du_p/dt) on the grains (a sphere: 0.5); 0: none. Its reaction on the fluid is left out."""
    velocity_fluctuations: Annotated[str, registered(fluctuation_models), fluctuation_models, BeforeValidator(older_fluctuation_switch)] = "none"
    """How grains see the closure's turbulent fluctuations, of variance ν_t |∂u/∂z|: "none"; "random_walk", a draw held for 0.33/|∂u/∂z| (Maurin et al. 2015), whose eddy diffusivity is 0.165 ν_t; "langevin", an Ornstein–Uhlenbeck process with memory 1/|∂u/∂z|, whose diffusivity is ν_t (Wilson, Legg & Thomson 1983); "langevin_well_mixed", the same with Thomson's (1987) drift, which keeps tracers well mixed where σ varies, for suspensions over a fixed floor (a grain at rest on a bed sees the drift as an upward w′ of about κ u*). Seeded by bed.seed, so runs repeat and restart to the bit. The older switch (true, false) is refused with the name to write for it."""
    kappa: Annotated[float, Field(gt=0.2, lt=0.6)] = 0.41
    """von Kármán's constant κ of the mixing length."""
    implicitness: Annotated[float, Field(ge=0.5, le=1)] = 1.0
    """θ of the column's diffusion: 1 backward Euler (robust), 0.5 Crank–Nicolson (laminar cases)."""


class GridConfig(Section):
    """The extended grid (coupling.fluid = "grid"): the water column's cells and closure ([column]) on nx × ny columns, periodic in x and y, for flows that vary along the bed (a progressive wave's phase, ripples, a 3D bed's patches)."""

    cell_size_x: Annotated[Length, Field(le=1)] | None = None
    """Horizontal cell size along x (adjusted to divide domain.length); default 4 largest grain diameters."""
    cell_size_y: Annotated[Length, Field(le=1)] | None = None
    """Horizontal cell size along y of a 3D bed (adjusted to divide domain.width); default cell_size_x. Plane grains take one cell, a slab one grain thick."""
    pressure_tolerance: Annotated[float, Field(ge=1.0e-14, le=1.0e-2)] = 1.0e-8
    """The conjugate-gradient pressure solve stops when its residual is this fraction of the right side's norm."""
    max_pressure_iterations: int = Field(default=60, ge=1, le=10000)
    """Conjugate-gradient iterations recorded per fluid step (the converged solve skips the rest); a solve that needs more stops the run. A bed of a few layers takes 10–25, a 3D bed 40 layers deep (~450 cells a column) about 15."""


SHORTEST_DT, LONGEST_DT = 1.0e-10, 1.0
"""The range of time.dt [s]."""


class TimeConfig(Section):
    """Time stepping and the checks that stop an unstable run."""

    dt: Annotated[Time, Field(ge=SHORTEST_DT, le=LONGEST_DT)] = 1.0e-5
    """Time step, shared by grains and fluid; "auto": the shortest contact time (the lightest pair) over steps_per_contact, rounded down to three digits."""
    end_time: Time = 2.0
    """Simulated time at which `wavebed run` stops."""
    steps_per_contact: Annotated[float, Field(ge=3.2, le=1000)] = 20.0
    """Refuse a dt that resolves the shortest contact in fewer steps (velocity Verlet is unstable below π)."""
    neighbor_skin: Annotated[float, Field(gt=0, le=2)] = 0.2
    """Verlet skin, in units of the largest grain diameter."""
    check_interval: int = Field(default=100, gt=0, le=10000)
    """Steps between checks for NaN, runaway overlap and grains outrunning the skin (at most 10000: checks cannot be switched off)."""
    max_overlap: Annotated[float, Field(gt=0, lt=1)] = 0.25
    """Runaway overlap, in units of the smaller diameter of the pair."""
    ordered_sums: bool = False
    """Each grain sums its contact forces in its partners' id order: the run's numbers are then the same to the bit on 1, 2 or any number of MPI ranks (docs/parallel.md), at about twice the cost of a step in a dense bed, a pair being evaluated from both sides; false: each pair once, the reactions added in the order the threads run, whose last bits depend on the grains' numbering and the rank count."""

    _automatic: bool = PrivateAttr(default=False)

    @model_validator(mode="wrap")
    @classmethod
    def _automatic_until_resolved(cls, data: Any, handler) -> "TimeConfig":
        automatic = isinstance(data, dict) and data.get("dt") == "auto"
        if automatic:
            data = {**data, "dt": 1.0}  # a valid stand-in: the case sets dt from its contacts (resolve_dt) before anything reads it
        section = handler(data)
        section._automatic = automatic or section._automatic
        return section

    @property
    def automatic_dt(self) -> bool:
        """Whether dt was given as "auto" (the case sets it from its contacts: :meth:`resolve_dt`)."""
        return self._automatic

    def written(self, key: str) -> Any:
        return "auto" if key == "dt" and self.automatic_dt else getattr(self, key)

    @field_serializer("dt")
    def _dt_as_given(self, dt: float) -> float | str:
        # a dumped case is read again (set_value, tiles, checkpoints): "auto" derives the same dt from the same grains
        return self.written("dt")

    def resolve_dt(self, shortest_contact: float) -> None:
        """dt = t_c / steps_per_contact, rounded down to three significant digits [s]."""
        exact = shortest_contact / self.steps_per_contact
        exponent = math.floor(math.log10(exact)) - 2
        object.__setattr__(self, "dt", float(f"{math.floor(exact / 10.0**exponent)}e{exponent}"))


class CheckpointConfig(Section):
    """Restart files."""

    interval: Time | None = 0.5
    """Simulated time between checkpoints (also written at the end and on Ctrl-C)."""
    wall_time_interval: Time | None = None
    """Wall-clock time between checkpoints (either or both)."""
    keep: int = Field(default=2, ge=1, le=1000)
    """How many of the latest checkpoints to keep."""


class TracksConfig(Section):
    """Tracked grains: a few chosen grains written far more often than the snapshots, to tracks.nc, so that their paths are resolved (the paper's Fig. 6)."""

    grains: list[Annotated[int, Field(ge=0, lt=MAX_GRAINS)]] = []
    """Indices of grains to track, as in the bed file and particles.nc (the fixed roughness grains come first)."""
    surface_near: list[Annotated[Length, Field(le=100)]] = []
    """Also track, for each x given, the highest mobile grain within one diameter of it at the start of the run (a surface grain)."""
    interval: Annotated[Time, Field(le=1)] = 1.0e-3
    """Simulated time between track records (at least time.dt)."""


class OutputConfig(Section):
    """What the run writes, and how often."""

    interval: Time = 0.05
    """Simulated time between particle snapshots."""
    formats: list[Annotated[str, registered(output_writers), output_writers]] = ["netcdf", "vtk"]
    """Particle output formats: "netcdf" (particles.nc, for analysis), "vtk" (.vtp + .pvd, for ParaView)."""
    checkpoint: CheckpointConfig = CheckpointConfig()
    """Restart files."""
    tracks: TracksConfig = TracksConfig()
    """Tracked grains (tracks.nc); none unless grains or surface_near are given."""
