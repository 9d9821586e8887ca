"""Particle output as NetCDF (CF-1.10 and ACDD-1.3, see :mod:`wavebed.output.cf`): dims time ×
particle, read back with xarray; and, for a coupled run, the fluid fields (time × z × x, cell
centres) in fluid.nc.

Snapshots are appended to an unlimited time dimension and synced to disk after each one, so
everything written survives a crash or Ctrl-C.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import netCDF4
import numpy as np
import xarray as xr

from wavebed.errors import OutputError, RecoveryWarning
from wavebed.output import cf, output_writers
from wavebed.output.fields import PARTICLE_FIELDS, particle_snapshot


@output_writers.register("netcdf")
class NetCDFParticleWriter:
    """Writes ``particles.nc`` (and ``fluid.nc`` when the model has a fluid) in the output folder."""

    filename = "particles.nc"
    fluid_filename = "fluid.nc"

    def __init__(self, directory: Path, schedule, *, attributes: dict[str, str] | None = None):
        self.path = Path(directory) / self.filename
        self.fluid_path = Path(directory) / self.fluid_filename
        self.schedule = schedule
        self.attributes = attributes or {}
        self._dataset: netCDF4.Dataset | None = None
        self._fluid_dataset: netCDF4.Dataset | None = None

    def _new_file(self, path: Path, title: str, summary: str) -> netCDF4.Dataset:
        """A CF file with the run's attributes and an unlimited time axis."""
        ds = netCDF4.Dataset(path, "w", format="NETCDF4")
        ds.setncatts({**cf.global_attributes(title, summary), **self.attributes})
        ds.createDimension("time", None)
        time = ds.createVariable("time", "f8", ("time",))
        time.setncatts(cf.TIME_ATTRIBUTES)
        return ds

    def _create(self, model) -> None:
        ds = self._new_file(
            self.path,
            "wavebed particle output",
            "Position, velocity and angular velocity of every grain of a wavebed run at each snapshot.",
        )
        ds.createDimension("particle", model.count)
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
        image = ds.createVariable("image", "i4", ("time", "particle"), zlib=True, complevel=1, chunksizes=(1, model.count))
        image.setncatts({"units": "1", "coverage_content_type": "modelResult",
                         "long_name": "periodic image: crossings of x = L minus crossings of x = 0 (unwrapped x = x + image L)"})
        for field in PARTICLE_FIELDS:
            for axis, name in zip("xyz", field.components):
                var = ds.createVariable(name, "f8", ("time", "particle"), zlib=True, complevel=1, chunksizes=(1, model.count))
                var.setncatts({"units": field.units, "long_name": f"{field.long_name}, {axis} component", "coverage_content_type": "modelResult"})
                if name == "z":
                    var.positive = "up"
        ds.sync()
        self._dataset = ds

    def _create_fluid(self, model) -> None:
        fluid = model.fluid
        ds = self._new_file(
            self.fluid_path,
            f"wavebed fluid output ({fluid.DESCRIPTION})",
            "Volume-averaged fluid velocity, pressure and porosity on the cell centres of a wavebed run at each snapshot.",
        )
        x, z = fluid.cell_centres()
        ds.createDimension("z", len(z))
        ds.createDimension("x", len(x))
        for name, values, attributes in (
            ("x", x, {"units": "m", "long_name": "cell centre, along the wave", "axis": "X", "standard_name": "projection_x_coordinate"}),
            ("z", z, cf.vertical_attributes("cell centre, height above the bottom")),
        ):
            var = ds.createVariable(name, "f8", (name,))
            var.setncatts(attributes)
            var[:] = values
        for name, (units, long_name) in fluid.FIELDS.items():
            var = ds.createVariable(name, "f8", ("time", "z", "x"), zlib=True, complevel=1)
            var.setncatts({"units": units, "long_name": long_name, "coverage_content_type": "modelResult"})
        for name, (units, long_name) in fluid.FLOOR_FIELDS.items():
            var = ds.createVariable(name, "f8", ("time", "x"))
            var.setncatts({"units": units, "long_name": long_name, "coverage_content_type": "modelResult"})
        ds.sync()
        self._fluid_dataset = ds

    def open(self, model, restart_time: float | None) -> None:
        """Start new files, or on restart keep the records up to ``restart_time`` and append."""
        coupled = hasattr(model, "fluid")
        damaged = restart_time is not None and self.path.exists() and not _readable(self.path)
        kept = _records_until(self.path, restart_time)
        kept_fluid = _records_until(self.fluid_path, restart_time) if coupled else None
        self._create(model)
        if coupled:
            self._create_fluid(model)
        copy_records(self._dataset, kept, PARTICLE_VARIABLES)
        if coupled:
            # a file written before the floor fields existed keeps its records without them
            floor = [name for name in model.fluid.FLOOR_FIELDS if kept_fluid is None or name in kept_fluid]
            copy_records(self._fluid_dataset, kept_fluid, [*model.fluid.FIELDS, *floor])
        interval = getattr(self.schedule, "interval", None)
        if damaged and interval and abs(restart_time / interval - round(restart_time / interval)) < 1e-9:
            # the record due at the checkpoint was written before it, into the file set aside
            self.write(_At(restart_time), model)

    def write(self, clock, model) -> None:
        ds = self._dataset
        index = ds.dimensions["time"].size
        ds["time"][index] = clock.time
        snapshot = particle_snapshot(model)
        for field in PARTICLE_FIELDS:
            values = snapshot[field.name]
            for axis, name in enumerate(field.components):
                ds[name][index, :] = values[:, axis]
        ds["image"][index, :] = model.images()
        ds.sync()
        if self._fluid_dataset is not None:
            fds = self._fluid_dataset
            fds["time"][index] = clock.time
            for name, values in model.fluid.fields().items():
                fds[name][index, :, :] = values
            for name, values in model.fluid.floor_fields().items():
                fds[name][index, :] = values
            fds.sync()

    def close(self) -> None:
        for ds in (self._dataset, self._fluid_dataset):
            if ds is not None and ds.isopen():
                ds.close()
        self._dataset = self._fluid_dataset = None


PARTICLE_VARIABLES = [name for field in PARTICLE_FIELDS for name in field.components] + ["image"]
"""The per-particle variables of a record, as particles.nc and tracks.nc hold them."""


def copy_records(ds: netCDF4.Dataset, old, names: list[str]) -> None:
    """Write the records kept from an earlier file (``_records_until``) into a new one."""
    if old is None or not old.sizes["time"]:
        return
    n = old.sizes["time"]
    ds["time"][:n] = old.time.values
    for name in names:
        ds[name][:n] = old[name].values
    ds.sync()


class _At:
    """A clock stopped at ``time`` (for a record rewritten at a restart)."""

    def __init__(self, time: float):
        self.time = time


def write_profiles(path: Path, profiles: xr.Dataset, case_name: str) -> None:
    """A run's depth profiles (``analysis.runs.concentration_profiles``) as a CF file."""
    profiles = profiles.copy()
    profiles.attrs = {
        **cf.global_attributes("wavebed grain profiles", f"Time- and phase-averaged concentration, grain velocity and flux profiles of run {case_name!r}."),
        "case_name": case_name,
        **profiles.attrs,
    }
    encoding = {name: {"_FillValue": np.nan} for name, variable in profiles.data_vars.items() if variable.dtype.kind == "f"}
    encoding.update({name: {"_FillValue": None} for name in profiles.coords})  # CF: a coordinate has no missing values
    profiles.to_netcdf(path, encoding=encoding)


def _readable(path: Path) -> bool:
    try:
        with netCDF4.Dataset(path, "r"):
            return True
    except OSError:
        return False


def _records_until(path: Path, restart_time: float | None):
    """The records of an existing output file up to ``restart_time`` (None for a fresh run). A
    file that cannot be read is set aside as ``<name>.damaged`` (numbered if one exists), with a
    warning: the restart writes it anew from the checkpoint on, and the earlier records stay
    only in the damaged file."""
    if restart_time is None or not path.exists():
        return None
    try:
        with xr.open_dataset(path, decode_times=False) as old:
            return old.isel(time=np.flatnonzero(old.time.values <= restart_time + 1e-12)).load()
    except (OSError, ValueError, RuntimeError, KeyError, AttributeError) as error:
        aside = path.with_name(path.name + ".damaged")
        number = 1
        while aside.exists():
            number += 1
            aside = path.with_name(f"{path.name}.damaged-{number}")
        path.replace(aside)
        warnings.warn(
            f"{path} could not be read ({type(error).__name__}: {error}); moved to {aside.name}. "
            f"{path.name} is written anew from the checkpoint at t = {restart_time:.6g} s: its records before then "
            f"are only in {aside.name}",
            RecoveryWarning,
            stacklevel=2,
        )
        return None


def _open(path: str | Path, filename: str, what: str) -> xr.Dataset:
    path = Path(path)
    if path.is_dir() and path.name != filename:
        path = path / filename
    if not path.exists():
        raise OutputError(f"{path}: no {what} here (is this a wavebed run's output folder?)")
    if path.is_dir():
        raise OutputError(f"{path}: is a folder, not the run's {what} file")
    try:
        return xr.open_dataset(path, decode_times=False)
    except (OSError, ValueError, RuntimeError) as error:
        raise OutputError(f"{path}: cannot be read as NetCDF ({type(error).__name__}: {error})") from None


def open_particles(path: str | Path) -> xr.Dataset:
    """Open a run's particle output (the folder or the file) as an xarray Dataset; time is plain
    seconds of simulated time (not decoded to dates)."""
    return _open(path, NetCDFParticleWriter.filename, "particle output")


def open_fluid(path: str | Path) -> xr.Dataset:
    """Open a coupled run's fluid output (the folder or the file) as an xarray Dataset."""
    return _open(path, NetCDFParticleWriter.fluid_filename, "fluid output")


def open_tracks(path: str | Path) -> xr.Dataset:
    """Open a run's tracked grains (``output.tracks``; the folder or tracks.nc) as an xarray Dataset."""
    return _open(path, "tracks.nc", "tracked-grain output")
