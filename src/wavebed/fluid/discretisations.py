"""The fluid's discretisations, registered by name (``coupling.fluid`` in a case file).

* ``in_bed``: the paper's staggered x–z grid inside the bed, with linear wave theory imposed on
  the grains above it (:mod:`wavebed.fluid.in_bed`).
* ``column``: the water column, horizontally averaged from the floor through the bed to a top
  above the wave boundary layer, driven by a forcing, with a turbulence closure
  (:mod:`wavebed.fluid.column`). It serves plane and 3D grains alike.
* ``grid``: the extended grid, the water column's cells and closure on nx × ny columns periodic in
  x and y, for flows that vary along the bed (:mod:`wavebed.fluid.grid`).

This registry sits below the schema, which reads its names; it imports no fluid. Each entry's
builder from a case is in :mod:`wavebed.build.fluid`.
"""

from __future__ import annotations

from dataclasses import dataclass

from wavebed.registry import Registry


@dataclass(frozen=True)
class Discretisation:
    """What a discretisation is: ``forced``: driven by [forcing] (the paper's mode imposes [waves]
    instead), with the water column's cells and closure ([column]); ``spatial``: it serves a 3D
    bed (``domain.width``) as well as the x–z slice."""

    description: str
    forced: bool = True
    spatial: bool = True


fluid_discretisations: Registry[Discretisation] = Registry("fluid discretisation")

fluid_discretisations.register("in_bed")(Discretisation("the paper's x–z grid in the bed, wave theory above", forced=False, spatial=False))
fluid_discretisations.register("column")(Discretisation("the water column: floor to above the boundary layer, horizontally averaged"))
fluid_discretisations.register("grid")(Discretisation("the extended grid: the water column's cells on x–y columns, periodic, for flows that vary along the bed"))
