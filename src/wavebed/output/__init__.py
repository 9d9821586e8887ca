"""Output writers, by name: a new format is one class plus one registration."""

from wavebed.registry import Registry

output_writers: Registry[type] = Registry("output format")

from wavebed.output import netcdf as _netcdf  # noqa: E402,F401  (registers "netcdf")
from wavebed.output import vtk as _vtk  # noqa: E402,F401  (registers "vtk")
