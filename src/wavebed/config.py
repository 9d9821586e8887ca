"""Case files: TOML, validated on load into typed, SI-valued objects.

Every quantity may be written as a plain number (SI) or as ``"value unit"``; see
:mod:`wavebed.units`. An unknown key or a bad value is a :class:`~wavebed.errors.CaseFileError`
that names the key, the value given and what is allowed. ``docs/case-file.md`` documents every key.
"""

from __future__ import annotations

import math
import tomllib
import typing

import numpy as np
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PrivateAttr, ValidationError, create_model, model_validator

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
from wavebed.errors import CaseFileError
from wavebed.output import output_writers
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.physics.closures import closures
from wavebed.physics.contact import LAW_KEYS, SLOTS, ContactLaw, damping_models, incompatibility, normal_models, parameters_of_every_model, rolling_models, tangential_models
from wavebed.physics.drag import drag_laws
from wavebed.physics.forcing import forcing_kinds, free_stream_laws, read_series
from wavebed.physics.porosity import porosity_schemes
from wavebed.physics.sizes import size_distributions
from wavebed.physics import walls, waves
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
    count: int | None = Field(default=None, gt=0, le=MAX_GRAINS)
    """Number of mobile grains; give this or `layers`."""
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
    """Bed file, relative to the case file: written by `wavebed bed`, read by `wavebed run`."""
    seed: int = Field(default=1, ge=0, lt=2**63)
    """Seed of the random placement: the same seed gives the same bed."""
    placement_spacing: Annotated[float, Field(gt=1.0, le=3.0)] = 1.3
    """Grains start on a randomly jittered, randomly filled lattice of this spacing × the largest diameter."""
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
    """The fluid steps once every this many grain steps (1 reproduces the paper); limited by the fluid CFL, diffusion and drag-relaxation numbers."""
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
        if self.kind == "tunnel" and self.free_stream in ("sine", "stokes2", "skewed", "csv"):
            law_keys = {"sine": ("velocity_amplitude", "period"), "stokes2": ("velocity_amplitude", "period", "second_harmonic"),
                        "skewed": ("velocity_amplitude", "period", "skewness", "skewness_phase"), "csv": ("file", "repeat")}
            read = law_keys[self.free_stream]
            every = {key for keys in law_keys.values() for key in keys}
            self._refuse_unread("forcing", sorted(every - set(read)), f"forcing.free_stream = {self.free_stream!r}", list(read))
        return self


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
    velocity_fluctuations: bool = False
    """Grains see turbulent velocity fluctuations: a discrete random walk of the Reynolds stress's scale √(ν_t |∂u/∂z|), renewed after the eddy time 0.33/|∂u/∂z|, at most 1 s (Maurin et al. 2015); seeded by bed.seed, so runs repeat and restart to the bit."""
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


class TimeConfig(Section):
    """Time stepping and the checks that stop an unstable run."""

    dt: Annotated[Time, Field(ge=1.0e-10, le=1)] = 1.0e-5
    """Time step, shared by grains and fluid."""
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


class Case(Section):
    """A whole case file."""

    name: str = "case"
    """Short name of the case (used in output attributes)."""
    description: str = ""
    """Free text."""
    device: Annotated[str, BeforeValidator(_device)] = "cpu"
    """Where the kernels run: "cpu" or "cuda" (or "cuda:N")."""
    domain: DomainConfig = DomainConfig()
    grains: GrainsConfig = GrainsConfig(layers=6)
    bed: BedConfig = BedConfig()
    contact: ContactConfig = ContactConfig()
    fluid: FluidConfig = FluidConfig()
    waves: WavesConfig = WavesConfig()
    coupling: CouplingConfig = CouplingConfig()
    forcing: ForcingConfig = ForcingConfig()
    column: ColumnConfig = ColumnConfig()
    grid: GridConfig = GridConfig()
    time: TimeConfig = TimeConfig()
    output: OutputConfig = OutputConfig()

    _source: Path | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _consistent(self) -> "Case":
        """Checks across sections; each message starts with the key to change."""
        g, f, t = self.grains, self.fluid, self.time
        if f.density >= g.density:
            raise ValueError(f"fluid.density = {f.density:g} kg/m^3 is not below grains.density = {g.density:g} kg/m^3: the grains would float; allowed: a fluid lighter than the grains")
        count = g.number(self.domain.length, self.domain.width)
        if self.domain.width is not None and self.coupling.mode == "two_way" and self.coupling.fluid == "in_bed":
            raise ValueError("domain.width = {:g} m (a 3D bed) needs coupling.fluid = 'column' or 'grid', or coupling.mode = 'none': "
                             "the 'in_bed' grid is x–z only".format(self.domain.width))
        if self.coupling.fluid == "grid":
            if self.domain.width is not None and not self.domain.periodic_y:
                raise ValueError("domain.periodic_y = false: the extended grid (coupling.fluid = 'grid') is periodic in y; "
                                 "a flume between side walls runs with coupling.fluid = 'column'")
            if forcing_kinds[self.forcing.kind].reads_waves:
                length = 2.0 * math.pi / waves.wavenumber(self.waves.depth, self.waves.period, self.fluid.gravity)
                whole = round(self.domain.length / length)
                if whole < 1 or abs(self.domain.length / length - whole) > 0.01:
                    nearest = ", ".join(f"{n * length:.4g} m" for n in (max(whole, 1), max(whole, 1) + 1))
                    raise ValueError(
                        f"domain.length = {self.domain.length:g} m: under waves the extended grid (coupling.fluid = 'grid') is periodic "
                        f"along a whole number of wavelengths (L = {length:.4g} m), within 1 %; allowed e.g. {nearest}, "
                        "or coupling.fluid = 'column' for a domain shorter than a wavelength")
            column_only = {"channel_width": None, "side_wall_friction": walls.DEFAULT, "lift_coefficient": 0.0, "added_mass_coefficient": 0.0, "velocity_fluctuations": False}
            for key, default in column_only.items():
                if getattr(self.column, key) != default:
                    raise ValueError(f"column.{key} = {getattr(self.column, key)!r} is not read by the extended grid (coupling.fluid = 'grid'); "
                                     f"it is a water-column option (coupling.fluid = 'column')")
        if self.column.side_wall_friction != walls.DEFAULT and not self.column.channel_width and (self.domain.width is None or self.domain.periodic_y):
            raise ValueError(f"column.side_wall_friction = {self.column.side_wall_friction!r}: this case has no side walls for it to act on "
                             "(set column.channel_width, or a 3D bed with domain.periodic_y = false)")
        if self.domain.width is None and not self.domain.periodic_y:
            raise ValueError("domain.periodic_y = false needs a 3D bed (domain.width): the quasi-2D slice has no y extent")
        if self.domain.width is not None and self.column.channel_width is not None and (
            self.domain.periodic_y or not math.isclose(self.column.channel_width, self.domain.width)
        ):
            raise ValueError(f"column.channel_width = {self.column.channel_width:g} m: a 3D bed's flume is its own width between side walls "
                             "(domain.periodic_y = false, channel width taken from domain.width); leave it out")
        if count > MAX_GRAINS:
            raise ValueError(f"grains.layers = {g.layers:g} gives {count} grains over domain.length = {self.domain.length:g} m; allowed: at most {MAX_GRAINS}")
        curve = g.curve()
        d_min = curve.smallest if curve is not None else g.diameter * (1.0 - g.polydispersity)
        lightest = g.density * math.pi * d_min**3 / 6.0
        law = ContactLaw.of(self.contact)
        # the lightest pair of grains has the smallest effective mass, m/2, so the most damping
        problem = law.problem(0.5 * lightest)
        if problem:
            raise ValueError(problem)
        t_c = law.duration(0.5 * lightest, 0.25 * d_min)
        if t.dt * t.steps_per_contact > t_c:
            raise ValueError(
                f"time.dt = {t.dt:g} s resolves the shortest contact (t_c = {t_c:.4g} s, the lightest grain pair) in "
                f"{t_c / t.dt:.1f} steps; time.steps_per_contact = {t.steps_per_contact:g} are needed: allowed dt <= {t_c / t.steps_per_contact:.4g} s"
            )
        kh = waves.wavenumber(self.waves.depth, self.waves.period, f.gravity) * self.waves.depth
        if kh > DEEP_WATER_KH:
            raise ValueError(
                f"waves.depth = {self.waves.depth:g} m with waves.period = {self.waves.period:g} s is deep water (kh = {kh:.3g}): "
                f"the orbital motion at the bed is e^-kh of the surface's; allowed: kh <= {DEEP_WATER_KH:g}"
            )
        b = self.bed
        nx, ny = b.tiles
        if nx > 1 and not self.domain.periodic_x:
            raise ValueError(f"bed.tiles = [{nx}, {ny}]: tiles repeat along a periodic x; domain.periodic_x = false allows n_x = 1 only")
        if ny > 1 and not (self.domain.width is not None and self.domain.periodic_y):
            raise ValueError(f"bed.tiles = [{nx}, {ny}]: tiles repeat along y only in a 3D bed periodic in y (domain.width, domain.periodic_y = true); allowed: n_y = 1")
        # only a tiled direction makes a new periodic length (the domain's own is the grains' model's to check)
        shortest = min(self.domain.length / nx if nx > 1 else math.inf, self.domain.width / ny if ny > 1 else math.inf)
        if shortest < 4.0 * g.largest():
            # a tile is a periodic box of its own: more than twice the neighbour cut-off across
            raise ValueError(f"bed.tiles = [{nx}, {ny}] makes tiles {shortest:.4g} m across, under 4 grain diameters ({4.0 * g.largest():.4g} m); allowed: fewer tiles")
        if g.count is not None and g.count % (nx * ny):
            raise ValueError(f"grains.count = {g.count} is not a whole number of grains for each of the {nx * ny} tiles of bed.tiles; allowed: a multiple of {nx * ny}")
        if not t.dt <= b.check_interval <= b.max_settling_time:
            raise ValueError(f"bed.check_interval = {b.check_interval:g} s; allowed: from time.dt = {t.dt:g} s to bed.max_settling_time = {b.max_settling_time:g} s")
        self._keys_that_agree(count)
        for key, interval in (("output.interval", self.output.interval), ("output.checkpoint.interval", self.output.checkpoint.interval),
                              ("output.tracks.interval", self.output.tracks.interval)):
            if interval is not None and interval < t.dt:
                raise ValueError(f"{key} = {interval:g} s is shorter than time.dt = {t.dt:g} s; allowed: at least one step")
        return self

    def _keys_that_agree(self, count: int) -> None:
        """Keys each valid alone that together make no sense, and sections the chosen kinds never read."""
        g, c, f, t = self.grains, self.column, self.forcing, self.time
        largest = g.largest()
        if largest > 0.1 or largest > 0.5 * self.domain.height:
            raise ValueError(f"grains.{'geometric_std' if g.distribution == 'lognormal' else 'diameter'}: the largest grain drawn is {largest:.4g} m, "
                             f"above {min(0.1, 0.5 * self.domain.height):.4g} m (0.1 m, and half of domain.height); allowed: a narrower or finer distribution")
        # a periodic length holds more than twice the neighbour list's reach (the grain model's own rule)
        reach = 2.0 * (1.0 + t.neighbor_skin) * largest
        for key, extent, periodic in (("domain.length", self.domain.length, self.domain.periodic_x), ("domain.width", self.domain.width, self.domain.periodic_y)):
            if extent is None:
                continue
            least = reach if periodic else largest
            if extent <= least:
                why = "twice the neighbour list's reach, 2 (1 + time.neighbor_skin) × the largest grain" if periodic else "the largest grain"
                raise ValueError(f"{key} = {extent:g} m is not longer than {why}, {least:.4g} m; allowed: more than {least:.4g} m")
        if count < 1:
            raise ValueError(f"grains.layers = {g.layers:g} gives no grain over domain.length = {self.domain.length:g} m; allowed: at least one grain")
        column_fluid = self.coupling.mode == "two_way" and self.coupling.fluid in ("column", "grid")
        if column_fluid:
            if c.floor_roughness is not None and c.floor_roughness > 10.0 * largest:
                raise ValueError(f"column.floor_roughness = {c.floor_roughness:g} m under grains of at most {largest:.4g} m; "
                                 f"allowed: at most 10 grain diameters ({10.0 * largest:.4g} m): the floor under a bed is its own fixed grains")
            if c.top is not None and c.uniform_height is not None and c.uniform_height >= c.top:
                raise ValueError(f"column.uniform_height = {c.uniform_height:g} m is not below column.top = {c.top:g} m; allowed: a height inside the column")
            if c.top is not None and c.cell_size is not None and c.cell_size > 0.5 * c.top:
                raise ValueError(f"column.cell_size = {c.cell_size:g} m is coarser than half the column (column.top = {c.top:g} m); allowed: at most {0.5 * c.top:.4g} m")
            if not forcing_kinds[self.forcing.kind].reads_waves:
                self.waves._refuse_unread("waves", ["theory", "depth", "period", "steepness"], f"forcing.kind = {f.kind!r}", ["none: the forcing is the tunnel's or the current's"])
        if self.coupling.fluid == "grid":
            for key, extent, name in (("cell_size_x", self.domain.length, "domain.length"), ("cell_size_y", self.domain.width, "domain.width")):
                size = getattr(self.grid, key)
                if size is not None and extent is not None and size > extent:
                    raise ValueError(f"grid.{key} = {size:g} m is larger than {name} = {extent:g} m; allowed: at most {extent:g} m (one column)")
                if size is not None and size < largest:
                    raise ValueError(f"grid.{key} = {size:g} m is narrower than the largest grain ({largest:.4g} m): a volume average over a "
                                     f"column needs grains whole within a few cells; allowed: at least {largest:.4g} m (default 4 grain diameters)")
            if self.domain.width is None and self.grid.cell_size_y is not None:
                raise ValueError(f"grid.cell_size_y = {self.grid.cell_size_y:g} m is not read by a 2D bed (no domain.width): plane grains take one cell across")
        else:
            self.grid._refuse_unread("grid", list(type(self.grid).model_fields), f"coupling.fluid = {self.coupling.fluid!r}", ["none: [grid] is for coupling.fluid = 'grid'"])
        check = forcing_kinds[f.kind].check
        problem = check(f, t.dt) if check is not None else None
        if problem:
            raise ValueError(problem)
        if f.bed_slope * f.pressure_gradient > 0.0:
            raise ValueError(f"forcing.bed_slope = {f.bed_slope:g} and forcing.pressure_gradient = {f.pressure_gradient:g} Pa/m drive opposite currents "
                             "(a slope down +x drives +x, a positive gradient drives -x); allowed: one of them, or both driving the same way")
        if ContactLaw.of(self.contact).models()["normal"].speed_dependent:
            settling = math.sqrt(2.0 * buoyant_gravity(self) * largest)
            if self.contact.impact_speed < settling:
                raise ValueError(f"contact.impact_speed = {self.contact.impact_speed:g} m/s is below a grain's speed after falling one diameter "
                                 f"(sqrt(2 g' d) = {settling:.3g} m/s, in water), the slowest impact a bed sees; allowed: at least {settling:.3g} m/s")

    @property
    def source(self) -> Path | None:
        """The case file this case was read from (bed files are relative to it)."""
        return self._source

    @source.setter
    def source(self, path: Path | None) -> None:
        self._source = path

    def resolve(self, file: str) -> Path:
        """A file named in the case, relative to the case file when it is not absolute."""
        path = Path(file)
        if not path.is_absolute() and self.source is not None:
            path = self.source.parent / path
        return path

    def bed_path(self) -> Path:
        return self.resolve(self.bed.file)


def buoyant_gravity(case: "Case") -> float:
    """g (1 − ρ_f/ρ_s) [m/s²]: the weight of a grain in still water per unit mass."""
    return case.fluid.gravity * (1.0 - case.fluid.density / case.grains.density)


def _allowed(model: type[BaseModel], loc: tuple) -> list[str]:
    """Keys allowed in the section at ``loc`` (for error messages)."""
    for key in loc[:-1]:
        field = model.model_fields.get(str(key))
        annotation = getattr(field, "annotation", None)
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return sorted(model.model_fields)


def _lookup(data: Any, loc: tuple) -> Any:
    for key in loc:
        if isinstance(data, dict) and key in data:
            data = data[key]
        elif isinstance(data, list) and isinstance(key, int) and key < len(data):
            data = data[key]
        else:
            return None
    return data


def format_validation_error(error: ValidationError, data: dict, origin: str) -> str:
    """One line per bad key: where it came from, the key, the value given and what is allowed."""
    lines = []
    for item in error.errors():
        loc = tuple(k for k in item["loc"] if k not in ("function-after",))
        key = ".".join(str(k) for k in loc) or "(top level)"
        if item["type"] == "extra_forbidden":
            allowed = ", ".join(_allowed(Case, loc)) or "none"
            section = ".".join(str(k) for k in loc[:-1]) or "top level"
            if isinstance(item["input"], dict):  # a misspelled section: its table would bury the name
                lines.append(f"{origin}: unknown section [{key}]; allowed in [{section}]: {allowed}")
            else:
                lines.append(f"{origin}: unknown key '{key}' (value {item['input']!r}); allowed in [{section}]: {allowed}")
            continue
        message = item["msg"].removeprefix("Value error, ")
        if not loc:  # a check across sections names its keys itself
            lines.append(f"{origin}: {message}")
            continue
        value = _lookup(data, loc)
        # a check of a whole section names its keys itself: its table would bury them
        shown = f" = {value!r}" if value is not None and not isinstance(value, dict) else ""
        lines.append(f"{origin}: {key}{shown}: {message}{_bare_number_hint(loc, value, item['type'])}")
    return "\n".join(lines)


SMALLER_UNITS = {"m": "mm", "s": "ms"}
"""The unit a bare number too large for a length or a time was probably meant in."""


def _bare_number_hint(loc: tuple, value: Any, kind: str) -> str:
    """For a bare number above a length's or a time's range: that bare numbers are SI, and the
    quantity it was probably meant as (``grains.diameter = 2`` -> '2 mm')."""
    if kind not in ("less_than_equal", "less_than") or isinstance(value, bool) or not isinstance(value, (int, float)):
        return ""
    try:
        field = key_field(".".join(str(k) for k in loc))
    except CaseFileError:
        return ""
    unit = field_units(field)
    if unit not in SMALLER_UNITS:
        return ""
    return f" (a bare number is in {unit}: did you mean '{value:g} {SMALLER_UNITS[unit]}'?)"


def case_from_dict(data: dict, origin: str = "case") -> Case:
    try:
        return Case.model_validate(data)
    except ValidationError as error:
        raise CaseFileError(format_validation_error(error, data, origin)) from None


def case_from_options(options: dict[str, tuple[str, Any]], origin: str, base: dict | None = None) -> Case:
    """A case from command-line options, each given as ``option: (dotted key, value)``, over the
    sections of ``base``, validated like a case file; an error names the option, not the key."""
    data = _option_data(options, base)
    try:
        return Case.model_validate(data)
    except ValidationError as error:
        raise _option_error(error, options, origin, ()) from None


def sections_from_options(options: dict[str, tuple[str, Any]], origin: str, sections: tuple[str, ...]) -> dict[str, Section]:
    """The named sections alone (e.g. ``("waves", "grains", "fluid")``) from command-line options,
    each validated on its own: for a command that reads only these, so that no check of a section
    it does not use (the contact of a grain size) can refuse it. An error names the option."""
    data = _option_data(options, None)
    result = {}
    for name in sections:
        model = Case.model_fields[name].annotation
        values = data.get(name, {})
        if name == "grains" and "count" not in values:
            values = {"layers": 1.0, **values}
        try:
            result[name] = model.model_validate(values)
        except ValidationError as error:
            raise _option_error(error, options, origin, (name,)) from None
    return result


def _option_data(options: dict[str, tuple[str, Any]], base: dict | None) -> dict:
    data: dict = {section: dict(values) for section, values in (base or {}).items()}
    for key, value in options.values():
        *sections, last = key.split(".")
        target = data
        for section in sections:
            target = target.setdefault(section, {})
        target[last] = value
    return data


def _option_error(error: ValidationError, options: dict[str, tuple[str, Any]], origin: str, prefix: tuple[str, ...]) -> CaseFileError:
    by_key = {tuple(key.split(".")): (option, value) for option, (key, value) in options.items()}
    lines = []
    for item in error.errors():
        loc = prefix + tuple(str(k) for k in item["loc"])
        message = item["msg"].removeprefix("Value error, ")
        if loc in by_key:
            option, value = by_key[loc]
            lines.append(f"{origin}: {option} {value!r}: {message}")
        else:
            lines.append(f"{origin}: {message}")
    return CaseFileError("\n".join(lines))


def load_case(path: str | Path) -> Case:
    """Read and validate a case file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise CaseFileError(f"{path}: cannot read the case file ({error.strerror})") from None
    except UnicodeDecodeError as error:
        raise CaseFileError(f"{path}: not a UTF-8 text file (byte {error.start}: {error.reason}); a case file is TOML in UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseFileError(f"{path}: not valid TOML: {error}") from None
    case = case_from_dict(data, str(path))
    case.source = path.resolve()
    check_files(case)
    return case


def check_files(case: Case) -> None:
    """Read the files a case names besides its bed (a free-stream CSV) and refuse a bad one,
    naming the key, the file and what is allowed: at load, before any output is made."""
    if fluid_discretisations[case.coupling.fluid].forced and case.forcing.file is not None:
        read_series(case.resolve(case.forcing.file))


def annotation_markers(annotation, kind: type) -> list:
    """Metadata objects of type ``kind`` anywhere inside an annotation (unions, lists)."""
    found = [m for m in getattr(annotation, "__metadata__", ()) if isinstance(m, kind)]
    for arg in typing.get_args(annotation) or ():
        found += annotation_markers(arg, kind)
    return found


def field_units(field) -> str | None:
    """The SI unit of a case key's field ("1" for pure numbers), None where it is not a quantity."""
    units = [m for m in field.metadata if isinstance(m, SIUnit)] + annotation_markers(field.annotation, SIUnit)
    return str(units[0]) if units else None


def field_range(field) -> str:
    """The allowed range of a numeric case key, as text ("> 0, <= 100"): the tightest bound of each
    kind, from the key's own constraints and those of its quantity type."""
    import annotated_types as at

    lower = upper = None
    for marker in list(field.metadata) + annotation_markers(field.annotation, at.BaseMetadata):
        for kind, symbol, side in ((at.Gt, ">", "low"), (at.Ge, ">=", "low"), (at.Lt, "<", "high"), (at.Le, "<=", "high")):
            if isinstance(marker, kind):
                value = getattr(marker, {"low": "gt" if kind is at.Gt else "ge", "high": "lt" if kind is at.Lt else "le"}[side])
                if side == "low" and (lower is None or value > lower[1]):
                    lower = (symbol, value)
                if side == "high" and (upper is None or value < upper[1]):
                    upper = (symbol, value)
    return ", ".join(f"{symbol} {value:g}" for symbol, value in filter(None, (lower, upper)))


def key_field(dotted_key: str):
    """The pydantic field of a dotted case key (``waves.steepness``)."""
    model: type[BaseModel] = Case
    *sections, last = dotted_key.split(".")
    for section in sections:
        field = model.model_fields.get(section)
        if field is None or not (isinstance(field.annotation, type) and issubclass(field.annotation, BaseModel)):
            raise CaseFileError(f"unknown section '{section}' in key '{dotted_key}'")
        model = field.annotation
    if last not in model.model_fields:
        raise CaseFileError(f"unknown key '{dotted_key}'; allowed in [{'.'.join(sections) or 'top level'}]: {', '.join(sorted(model.model_fields))}")
    return model.model_fields[last]


def changed_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested case dicts (a key one lacks too)."""
    found = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            found += changed_keys(x, y, f"{prefix}{key}.")
        elif x != y:
            found.append(f"{prefix}{key}")
    return found


def changed_since(now: dict, recorded: dict, sections: set[str]) -> list[str]:
    """The dotted keys of ``sections`` in which the case dict ``now`` differs from ``recorded``, the
    one a bed file or a checkpoint was made for; a key ``recorded`` lacks is left out while its
    value is still its default: a later version added it, and its default keeps what the earlier
    one did (so upgrading does not orphan a user's beds and checkpoints). Nothing recorded:
    ["unknown"]."""
    if not recorded:
        return ["unknown"]
    defaults = case_from_dict({}, "defaults").model_dump(mode="json", include=sections)

    def lookup(data: dict, dotted: str):
        for part in dotted.split("."):
            if not isinstance(data, dict) or part not in data:
                return _ABSENT
            data = data[part]
        return data

    return [key for key in changed_keys(now, recorded)
            if not (lookup(recorded, key) is _ABSENT and lookup(now, key) == lookup(defaults, key))]


_ABSENT = object()


def key_value(case: Case, dotted_key: str) -> Any:
    """The validated (SI) value of a dotted case key."""
    value: Any = case
    for part in dotted_key.split("."):
        value = getattr(value, part)
    return value


def set_value(case: Case, dotted_key: str, value: Any, *, origin: str | None = None) -> Case:
    """A copy of ``case`` with one key changed (``waves.steepness``), validated like the file;
    ``origin`` names where the value came from in an error (default ``--set KEY``)."""
    data = case.model_dump(mode="json")
    *sections, last = dotted_key.split(".")
    target = data
    for section in sections:
        if not isinstance(target.get(section), dict):
            raise CaseFileError(f"unknown section '{section}' in key '{dotted_key}'")
        target = target[section]
    target[last] = value
    new = case_from_dict(data, origin or f"--set {dotted_key}")
    new.source = case.source
    return new
