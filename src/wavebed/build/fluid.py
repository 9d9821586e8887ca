"""Each discretisation's fluid from a case (``coupling.fluid``), and the coupled model.

The discretisations are registered by name below the schema (:mod:`wavebed.fluid.discretisations`,
their names and what they are); how each is built from a case lives here, in
:data:`FLUID_BUILDERS`, one per registered name."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TYPE_CHECKING, Callable

from wavebed.build.forcing import forcing_of, linear_wave
from wavebed.errors import CaseFileError
from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.fluid.coupled import CoupledModel
from wavebed.fluid.grid import GridModel, GridSettings
from wavebed.fluid.in_bed import FluidModel, FluidSettings
from wavebed.fluid.interface import FluidDiscretisation
from wavebed.physics.closures import closures
from wavebed.physics.forcing import Forcing, forcing_kinds
from wavebed.physics.thresholds import orbital_amplitude, stokes_layer_thickness

if TYPE_CHECKING:
    from wavebed.config import Case
    from wavebed.dem.model import GranularModel


def in_bed_fluid(case: Case, granular: GranularModel, bed_surface: float) -> FluidModel:
    """The fluid of the in-bed region (MODEL.md §1): by default the whole cells below the initial
    bed surface, so that the surface layer of grains feels the imposed wave, as in the paper."""
    c = case.coupling
    height = c.computed_height
    if height is None:
        height = max(1, math.floor(bed_surface / c.cell_size + 1e-9)) * c.cell_size
    settings = FluidSettings(
        length_x=case.domain.length,
        computed_height=height,
        cell_size=c.cell_size,
        density=case.fluid.density,
        kinematic_viscosity=case.fluid.kinematic_viscosity,
        grain_density=case.grains.density,
        top=c.top,
        bottom=c.bottom,
        inflow_velocity=c.inflow_velocity,
        sides=c.sides,
        porosity=c.porosity,
        smoothing_width=c.smoothing_width if c.smoothing_width is not None else c.cell_size,
        drag=c.drag,
        slab_thickness=case.grains.largest(),
        min_porosity=c.min_porosity,
        pressure_solver=c.pressure_solver,
        pressure_tolerance=c.pressure_tolerance,
        max_pressure_iterations=c.max_pressure_iterations,
        relaxation=c.relaxation,
    )
    wave = linear_wave(case.waves, case.fluid, bed_surface) if c.top == "waves" else None
    return FluidModel(settings, wave, device=case.device)

def boundary_layer_thickness(case: Case, forcing: Forcing) -> float:
    """δ_w [m]: the Stokes length √(2ν/ω) for a laminar closure; for a turbulent one the rough
    turbulent wave boundary layer δ = 0.09 k_s (a/k_s)^0.82 (Fredsøe & Deigaard 1992, *Mechanics
    of Coastal Sediment Transport*, ch. 2), a = U₁/ω the orbital excursion, k_s = 2.5 d. A
    steady current has no wave boundary layer (0)."""
    if not math.isfinite(forcing.period):
        return 0.0
    if not closures[case.column.closure].turbulent:
        return stokes_layer_thickness(forcing.period, case.fluid.kinematic_viscosity)
    roughness = 2.5 * case.grains.diameter
    excursion = max(orbital_amplitude(forcing.velocity_amplitude, forcing.period), roughness)
    return 0.09 * roughness * (excursion / roughness) ** 0.82

def column_top(case, forcing, bed_surface: float) -> float:
    """The column's top: ``column.top``, else the bed surface + max(10 δ_w, 20 d), no higher than
    the water depth above the bed for waves."""
    c = case.column
    if c.top is not None:
        if c.top <= bed_surface + case.grains.diameter:
            raise CaseFileError(
                f"column.top = {c.top:g} m is not above the bed: it must exceed the bed surface ({bed_surface:.4g} m) "
                f"by more than a grain diameter ({case.grains.diameter:g} m); raise column.top or settle a thinner bed"
            )
        return c.top
    if not math.isfinite(forcing.period):
        raise CaseFileError("column.top: a steady current needs the flow depth; give column.top")
    above = max(10.0 * boundary_layer_thickness(case, forcing), 20.0 * case.grains.diameter)
    if forcing_kinds[case.forcing.kind].reads_waves:
        above = min(above, case.waves.depth)
    return bed_surface + above

def column_faces(case, forcing, bed_surface: float):
    """The face heights of the water column (and of each column of the extended grid)."""
    c = case.column
    d = case.grains.diameter
    top = column_top(case, forcing, bed_surface)
    cell = c.cell_size if c.cell_size is not None else d / 10.0
    uniform = c.uniform_height if c.uniform_height is not None else bed_surface + 5.0 * d
    return stretched_faces(top, cell, uniform_height=uniform, stretching=c.stretching)

def column_settings(case) -> dict:
    """The settings of [column] (and the fluid, the coupling) that the column and each column of
    the extended grid share."""
    c = case.column
    return dict(
        density=case.fluid.density,
        kinematic_viscosity=case.fluid.kinematic_viscosity,
        closure=c.closure,
        kappa=c.kappa,
        floor_roughness=c.floor_roughness if c.floor_roughness is not None else case.grains.diameter,
        max_solid_fraction=c.max_solid_fraction,
        drag=case.coupling.drag,
        min_porosity=case.coupling.min_porosity,
        inflow_velocity=case.coupling.inflow_velocity if case.coupling.bottom == "inflow" else 0.0,
        implicitness=c.implicitness,
        smoothing=(c.smoothing if c.smoothing is not None else 1.25) * case.grains.largest(),
        bed_solid_fraction=c.bed_solid_fraction,
    )

def tilt_gravity(case, granular, forcing) -> None:
    """Along a slope gravity pulls the grains down it in full; buoyancy acts normal to the bed."""
    if forcing.bed_slope != 0.0:
        g = case.fluid.gravity
        reduced = g * (1.0 - case.fluid.density / case.grains.density)
        cosine = math.sqrt(1.0 - forcing.bed_slope**2)
        granular.set_body_force((g * forcing.bed_slope, 0.0, -reduced * cosine), 0.0)

def column_fluid(case: Case, granular: GranularModel, bed_surface: float) -> ColumnModel:
    c = case.column
    drive = forcing_of(case)
    faces = column_faces(case, drive, bed_surface)
    # a 3D bed fills its width; plane grains a slab one (largest) grain thick, or the flume's width
    if case.domain.width:
        thickness = case.domain.width
    else:
        thickness = c.channel_width if c.channel_width is not None else case.grains.largest()
    settings = ColumnSettings(
        faces=tuple(faces),
        area=case.domain.length * thickness,
        length_x=case.domain.length,
        **column_settings(case),
        channel_width=c.channel_width or (case.domain.width if case.domain.width and not case.domain.periodic_y else 0.0),
        side_wall_friction=c.side_wall_friction,
        lift_coefficient=c.lift_coefficient,
        added_mass_coefficient=c.added_mass_coefficient,
        velocity_fluctuations=c.velocity_fluctuations,
        seed=case.bed.seed,
    )
    tilt_gravity(case, granular, drive)
    return ColumnModel(settings, drive, gravity=case.fluid.gravity, device=case.device)

def grid_cells(length: float, cell_size: float) -> int:
    """The number of cells of about ``cell_size`` that divide ``length``."""
    return max(1, int(round(length / cell_size)))

def grid_fluid(case: Case, granular: GranularModel, bed_surface: float) -> GridModel:
    s = case.grid
    drive = forcing_of(case)
    if math.isfinite(drive.wavelength):
        # the wave fitted to the periodic domain: a whole number of wavelengths, within 1 % of the
        # dispersion relation's (checked when the case is read)
        whole = max(1, round(case.domain.length / drive.wavelength))
        drive = replace(drive, wavelength=case.domain.length / whole)
    cell_x = s.cell_size_x if s.cell_size_x is not None else 4.0 * case.grains.largest()
    if case.domain.width:
        width = case.domain.width
        ny = grid_cells(width, s.cell_size_y if s.cell_size_y is not None else cell_x)
    else:
        width, ny = case.grains.largest(), 1
    settings = GridSettings(
        faces=tuple(column_faces(case, drive, bed_surface)),
        length_x=case.domain.length,
        length_y=width,
        nx=grid_cells(case.domain.length, cell_x),
        ny=ny,
        **column_settings(case),
        grain_density=case.grains.density,
        pressure_tolerance=s.pressure_tolerance,
        max_pressure_iterations=s.max_pressure_iterations,
    )
    tilt_gravity(case, granular, drive)
    return GridModel(settings, drive, gravity=case.fluid.gravity, device=case.device)


FLUID_BUILDERS: dict[str, Callable[[Case, GranularModel, float], FluidDiscretisation]] = {
    "in_bed": in_bed_fluid,
    "column": column_fluid,
    "grid": grid_fluid,
}
"""How each registered discretisation is built: (case, grain model, bed surface height) -> its fluid."""


def coupled_model(case: Case, granular: GranularModel, bed_surface: float) -> GranularModel | CoupledModel:
    """Grains and fluid together when ``coupling.mode = "two_way"``, else the grains alone; the
    fluid of the case's discretisation (``coupling.fluid``)."""
    if case.coupling.mode == "none":
        return granular
    fluid = FLUID_BUILDERS[case.coupling.fluid](case, granular, bed_surface)
    return CoupledModel(granular, fluid, fluid_every=case.coupling.fluid_every)
