"""The fluid's discretisations, registered by name (``coupling.fluid`` in a case file).

* ``in_bed``: the paper's staggered x–z grid inside the bed, with linear wave theory imposed on
  the grains above it (:mod:`wavebed.fluid.in_bed`).
* ``column``: the water column, horizontally averaged from the floor through the bed to a top
  above the wave boundary layer, driven by a forcing, with a turbulence closure
  (:mod:`wavebed.fluid.column`). It serves plane and 3D grains alike.
* ``grid``: the extended grid, the water column's cells and closure on nx × ny columns periodic in
  x and y, for flows that vary along the bed (:mod:`wavebed.fluid.grid`).

Each entry builds its fluid model from a validated case, the grain model and the bed surface
height; the heavy modules are imported only when a case uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from wavebed.registry import Registry


@dataclass(frozen=True)
class Discretisation:
    build: object  # build(case, granular, bed_surface) -> a fluid model
    description: str
    forced: bool = True  # driven by [forcing] (the paper's mode imposes [waves] instead)


fluid_discretisations: Registry[Discretisation] = Registry("fluid discretisation")


def _in_bed(case, granular, bed_surface: float):
    from wavebed.build import fluid_model

    return fluid_model(case, bed_surface)


def boundary_layer_thickness(case, forcing) -> float:
    """δ_w [m]: the Stokes length √(2ν/ω) for a laminar closure; for a turbulent one the rough
    turbulent wave boundary layer δ = 0.09 k_s (a/k_s)^0.82 (Fredsøe & Deigaard 1992, *Mechanics
    of Coastal Sediment Transport*, ch. 2), a = U₁/ω the orbital excursion, k_s = 2.5 d. A
    steady current has no wave boundary layer (0)."""
    if not math.isfinite(forcing.period):
        return 0.0
    from wavebed.physics.thresholds import orbital_amplitude

    if case.column.closure == "laminar":
        return math.sqrt(case.fluid.kinematic_viscosity * forcing.period / math.pi)
    roughness = 2.5 * case.grains.diameter
    excursion = max(orbital_amplitude(forcing.velocity_amplitude, forcing.period), roughness)
    return 0.09 * roughness * (excursion / roughness) ** 0.82


def column_top(case, forcing, bed_surface: float) -> float:
    """The column's top: ``column.top``, else the bed surface + max(10 δ_w, 20 d), no higher than
    the water depth above the bed for waves."""
    from wavebed.errors import CaseFileError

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
    if case.forcing.kind == "waves":
        above = min(above, case.waves.depth)
    return bed_surface + above


def column_forcing(case):
    from wavebed.physics.forcing import forcing_kinds

    section = case.forcing
    if section.file is not None:
        section = section.model_copy(update={"file": str(case.resolve(section.file))})
    return forcing_kinds[section.kind].build(section, case.waves, case.fluid.gravity, case.fluid.density)


def column_faces(case, forcing, bed_surface: float):
    """The face heights of the water column (and of each column of the extended grid)."""
    from wavebed.fluid.column import stretched_faces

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


def _column(case, granular, bed_surface: float):
    from wavebed.fluid.column import ColumnModel, ColumnSettings

    c = case.column
    forcing = column_forcing(case)
    faces = column_faces(case, forcing, bed_surface)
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
    tilt_gravity(case, granular, forcing)
    return ColumnModel(settings, forcing, gravity=case.fluid.gravity, device=case.device)


def grid_cells(length: float, cell_size: float) -> int:
    """The number of cells of about ``cell_size`` that divide ``length``."""
    return max(1, int(round(length / cell_size)))


def _grid(case, granular, bed_surface: float):
    from wavebed.fluid.grid import GridModel, GridSettings

    s = case.grid
    forcing = column_forcing(case)
    if math.isfinite(forcing.wavelength):
        # the wave fitted to the periodic domain: a whole number of wavelengths, within 1 % of the
        # dispersion relation's (checked when the case is read)
        whole = max(1, round(case.domain.length / forcing.wavelength))
        forcing = replace(forcing, wavelength=case.domain.length / whole)
    cell_x = s.cell_size_x if s.cell_size_x is not None else 4.0 * case.grains.largest()
    if case.domain.width:
        width = case.domain.width
        ny = grid_cells(width, s.cell_size_y if s.cell_size_y is not None else cell_x)
    else:
        width, ny = case.grains.largest(), 1
    settings = GridSettings(
        faces=tuple(column_faces(case, forcing, bed_surface)),
        length_x=case.domain.length,
        length_y=width,
        nx=grid_cells(case.domain.length, cell_x),
        ny=ny,
        **column_settings(case),
        grain_density=case.grains.density,
        pressure_tolerance=s.pressure_tolerance,
        max_pressure_iterations=s.max_pressure_iterations,
    )
    tilt_gravity(case, granular, forcing)
    return GridModel(settings, forcing, gravity=case.fluid.gravity, device=case.device)


fluid_discretisations.register("in_bed")(Discretisation(_in_bed, "the paper's x–z grid in the bed, wave theory above", forced=False))
fluid_discretisations.register("column")(Discretisation(_column, "the water column: floor to above the boundary layer, horizontally averaged"))
fluid_discretisations.register("grid")(Discretisation(_grid, "the extended grid: the water column's cells on x–y columns, periodic, for flows that vary along the bed"))
