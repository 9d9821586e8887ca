"""The whole case: its sections, and the checks across them (each message starts with the key to
change)."""

from __future__ import annotations

import math

from pathlib import Path
from typing import Annotated

from pydantic import BeforeValidator, PrivateAttr, model_validator

from wavebed.physics.contact import ContactLaw, normal_models
from wavebed.physics.forcing import forcing_kinds
from wavebed.physics import walls, waves
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.config.sections import (
    DEEP_WATER_KH,
    LONGEST_DT,
    MAX_GRAINS,
    SHORTEST_DT,
    BedConfig,
    ColumnConfig,
    ContactConfig,
    CouplingConfig,
    DomainConfig,
    FluidConfig,
    ForcingConfig,
    GrainsConfig,
    GridConfig,
    OutputConfig,
    Section,
    TimeConfig,
    WavesConfig,
    _device,
)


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

    def contact_law(self) -> ContactLaw:
        """The contact law of ``[contact]`` for these grains (a stiffness from a stated overlap
        follows from the largest grain)."""
        d = self.grains.largest()
        return ContactLaw.of(self.contact, heaviest=(self.grains.density * math.pi * d**3 / 6.0, d))

    @property
    def forced_fluid(self) -> bool:
        """The grains are coupled to a fluid driven by [forcing]: the water column or the extended grid."""
        return self.coupling.mode == "two_way" and fluid_discretisations[self.coupling.fluid].forced

    @property
    def clear_water(self) -> bool:
        """No mobile grain (``grains.count = 0``): the fluid over the fixed floor alone."""
        return self.grains.number(self.domain.length, self.domain.width) == 0

    @model_validator(mode="after")
    def _consistent(self) -> "Case":
        """Checks across sections, in this order; each message starts with the key to change."""
        self._fluid_fits_the_domain()
        count = self.grains.number(self.domain.length, self.domain.width)
        self._grains_can_be_resolved(count)
        self._waves_reach_the_bed()
        self._bed_can_be_settled()
        self._keys_that_agree(count)
        self._output_resolved()
        return self

    def _fluid_fits_the_domain(self) -> None:
        """The water is lighter than the grains, and the fluid's discretisation fits the domain."""
        g, f = self.grains, self.fluid
        if f.density >= g.density:
            raise ValueError(f"fluid.density = {f.density:g} kg/m^3 is not below grains.density = {g.density:g} kg/m^3: the grains would float; allowed: a fluid lighter than the grains")
        if self.domain.width is not None and self.coupling.mode == "two_way" and not fluid_discretisations[self.coupling.fluid].spatial:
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
            column_only = {"channel_width": None, "side_wall_friction": walls.DEFAULT, "lift_coefficient": 0.0, "added_mass_coefficient": 0.0, "velocity_fluctuations": "none"}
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

    def _grains_can_be_resolved(self, count: int) -> None:
        """Not too many grains, and contacts the time step resolves for the lightest pair."""
        g, t = self.grains, self.time
        if count > MAX_GRAINS:
            raise ValueError(f"grains.layers = {g.layers:g} gives {count} grains over domain.length = {self.domain.length:g} m; allowed: at most {MAX_GRAINS}")
        if count < 1 and g.count is None:
            over = f"domain.length = {self.domain.length:g} m" + (f" by domain.width = {self.domain.width:g} m" if self.domain.width else "")
            raise ValueError(f"grains.layers = {g.layers:g} gives no grain over {over}; allowed: at least one grain "
                             "(grains.count = 0 runs clear water)")
        d_min = g.smallest()
        lightest = g.density * math.pi * d_min**3 / 6.0
        law = self.contact_law()
        if count == 0:
            if not self.forced_fluid:
                raise ValueError(f"grains.count = 0 (clear water) needs a fluid to run: coupling.mode = 'two_way' with coupling.fluid = "
                                 f"'column' or 'grid' (now {self.coupling.mode!r}, {self.coupling.fluid!r})")
            if t.automatic_dt:
                raise ValueError('time.dt = "auto" takes the time step from the grains\' contacts, and clear water (grains.count = 0) has none; '
                                 "allowed: a time step in seconds, the fluid's to choose")
            return  # clear water: no contact to resolve, the fluid's step is the time step's only reader
        # the lightest pair of grains has the smallest effective mass, m/2, so the most damping
        problem = law.problem(0.5 * lightest)
        if problem:
            raise ValueError(problem)
        t_c = law.duration(0.5 * lightest, 0.25 * d_min)
        if t.automatic_dt:
            t.resolve_dt(t_c)
            if not SHORTEST_DT <= t.dt <= LONGEST_DT:
                keys = ", ".join(f"contact.{key}" for key in law.models()["normal"].parameters)
                raise ValueError(f'time.dt = "auto" gives {t.dt:.4g} s from the shortest contact time, {t_c:.4g} s (the lightest grain pair, '
                                 f"contact.normal = {law.normal!r}: {keys}); allowed: a contact law whose dt lies in {SHORTEST_DT:g}–{LONGEST_DT:g} s")
        if t.dt * t.steps_per_contact > t_c:
            raise ValueError(
                f"time.dt = {t.dt:g} s resolves the shortest contact (t_c = {t_c:.4g} s, the lightest grain pair) in "
                f"{t_c / t.dt:.1f} steps; time.steps_per_contact = {t.steps_per_contact:g} are needed: allowed dt <= {t_c / t.steps_per_contact:.4g} s"
            )

    def _waves_reach_the_bed(self) -> None:
        kh = waves.wavenumber(self.waves.depth, self.waves.period, self.fluid.gravity) * self.waves.depth
        if kh > DEEP_WATER_KH:
            raise ValueError(
                f"waves.depth = {self.waves.depth:g} m with waves.period = {self.waves.period:g} s is deep water (kh = {kh:.3g}): "
                f"the orbital motion at the bed is e^-kh of the surface's; allowed: kh <= {DEEP_WATER_KH:g}"
            )

    def _bed_can_be_settled(self) -> None:
        """Tiles that repeat along periodic directions and hold whole grains; a settling check the time step can make."""
        g, t, b = self.grains, self.time, self.bed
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

    def _output_resolved(self) -> None:
        t = self.time
        for key, interval in (("output.interval", self.output.interval), ("output.checkpoint.interval", self.output.checkpoint.interval),
                              ("output.tracks.interval", self.output.tracks.interval)):
            if interval is not None and interval < t.dt:
                raise ValueError(f"{key} = {interval:g} s is shorter than time.dt = {t.dt:g} s; allowed: at least one step")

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
        if self.forced_fluid:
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
        if normal_models[self.contact.normal].speed_dependent:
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
