"""Particle output as NetCDF (CF-1.10 style): dims time × particle, read back with xarray.

Snapshots are appended to an unlimited time dimension and synced to disk after each one, so
everything written survives a crash or Ctrl-C.
"""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

import wavebed
from wavebed.output import output_writers
from wavebed.output.fields import PARTICLE_FIELDS, particle_snapshot


@output_writers.register("netcdf")
class NetCDFParticleWriter:
    """Writes ``particles.nc`` in the output folder."""

    filename = "particles.nc"

    def __init__(self, directory: Path, schedule, *, attributes: dict[str, str] | None = None):
        self.path = Path(directory) / self.filename
        self.schedule = schedule
        self.attributes = attributes or {}
        self._dataset: netCDF4.Dataset | None = None

    def _create(self, model) -> None:
        ds = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        ds.Conventions = "CF-1.10"
        ds.title = "wavebed particle output"
        ds.source = f"wavebed {wavebed.__version__}"
        for key, value in self.attributes.items():
            ds.setncattr(key, value)
        ds.createDimension("time", None)
        ds.createDimension("particle", model.count)
        time = ds.createVariable("time", "f8", ("time",))
        time.units = "s"
        time.standard_name = "time"
        time.long_name = "simulated time"
        time.axis = "T"
        particle = ds.createVariable("particle", "i4", ("particle",))
        particle.long_name = "particle index"
        particle[:] = np.arange(model.count)
        diameter = ds.createVariable("diameter", "f8", ("particle",))
        diameter.units = "m"
        diameter.long_name = "grain diameter"
        diameter[:] = model.diameter
        fixed = ds.createVariable("fixed", "i1", ("particle",))
        fixed.long_name = "fixed grain (bed roughness) flag"
        fixed.flag_values = np.array([0, 1], dtype="i1")
        fixed.flag_meanings = "mobile fixed"
        fixed[:] = (~model.mobile).astype("i1")
        for field in PARTICLE_FIELDS:
            for axis, name in zip("xyz", field.components):
                var = ds.createVariable(name, "f8", ("time", "particle"), zlib=True, complevel=1, chunksizes=(1, model.count))
                var.units = field.units
                var.long_name = f"{field.long_name}, {axis} component"
        ds.sync()
        self._dataset = ds

    def open(self, model, restart_time: float | None) -> None:
        """Start a new file, or on restart keep the records up to ``restart_time`` and append."""
        if restart_time is None or not self.path.exists():
            self._create(model)
            return
        with xr.open_dataset(self.path) as old:
            kept = old.isel(time=np.flatnonzero(old.time.values <= restart_time + 1e-12)).load()
        self._create(model)
        ds = self._dataset
        n = kept.sizes["time"]
        if n:
            ds["time"][:n] = kept.time.values
            for field in PARTICLE_FIELDS:
                for name in field.components:
                    ds[name][:n, :] = kept[name].values
        ds.sync()

    def write(self, clock, model) -> None:
        ds = self._dataset
        index = ds.dimensions["time"].size
        ds["time"][index] = clock.time
        snapshot = particle_snapshot(model)
        for field in PARTICLE_FIELDS:
            values = snapshot[field.name]
            for axis, name in enumerate(field.components):
                ds[name][index, :] = values[:, axis]
        ds.sync()

    def close(self) -> None:
        if self._dataset is not None and self._dataset.isopen():
            self._dataset.close()
        self._dataset = None


def open_particles(path: str | Path) -> xr.Dataset:
    """Open a run's particle output (the folder or the file) as an xarray Dataset."""
    path = Path(path)
    if path.is_dir():
        path = path / NetCDFParticleWriter.filename
    return xr.open_dataset(path)
