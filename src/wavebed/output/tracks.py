"""Tracked grains: a few grains written every ``output.tracks.interval`` (1 ms by default, a
hundred times more often than the snapshots) to ``tracks.nc``, so that a trajectory is the grain's
path and not a polyline through 16 snapshots a period.

Same variables, units and CF attributes as particles.nc, on dimensions time × track; the variable
``particle`` says which grain each track is. On restart the records after the checkpoint are
dropped and written again, as for particles.nc.
"""

from __future__ import annotations

from pathlib import Path

import netCDF4
import numpy as np

from wavebed.errors import CaseFileError
from wavebed.output import cf
from wavebed.output.fields import PARTICLE_FIELDS, particle_snapshot
from wavebed.output.netcdf import PARTICLE_VARIABLES, _records_until, copy_records


def tracked_grains(grains: list[int], surface_near: list[float], position: np.ndarray, diameter: np.ndarray,
                   mobile: np.ndarray, length: float) -> list[int]:
    """The grain indices to track: those given, then for each x in ``surface_near`` the highest
    mobile grain whose centre lies within one diameter of x (periodic in x) at the start."""
    count = len(position)
    bad = [i for i in grains if i >= count]
    if bad:
        raise CaseFileError(f"output.tracks.grains = {grains}: grains {bad} do not exist; allowed: 0 to {count - 1}")
    chosen = list(grains)
    d = float(np.median(diameter[mobile]))
    for x in surface_near:
        if not 0.0 <= x <= length:
            raise CaseFileError(f"output.tracks.surface_near = {surface_near}: {x:g} m lies outside the domain, 0 to {length:g} m")
        gap = np.abs((position[:, 0] - x + 0.5 * length) % length - 0.5 * length)
        near = np.flatnonzero(mobile & (gap <= d))
        if len(near) == 0:
            raise CaseFileError(f"output.tracks.surface_near: no mobile grain within one diameter of x = {x:g} m")
        chosen.append(int(near[np.argmax(position[near, 2])]))
    return list(dict.fromkeys(chosen))


class TrackWriter:
    """Writes the chosen grains to ``tracks.nc`` on its schedule."""

    filename = "tracks.nc"

    def __init__(self, directory: Path, schedule, indices: list[int], *, attributes: dict[str, str] | None = None):
        self.path = Path(directory) / self.filename
        self.schedule = schedule
        self.indices = np.asarray(indices, dtype=np.int64)
        self.attributes = attributes or {}
        self._dataset: netCDF4.Dataset | None = None

    def _create(self) -> netCDF4.Dataset:
        ds = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        ds.setncatts({**cf.global_attributes("wavebed tracked grains", "Chosen grains of a wavebed run, written far more often than the snapshots."), **self.attributes})
        ds.createDimension("time", None)
        ds.createVariable("time", "f8", ("time",)).setncatts(cf.TIME_ATTRIBUTES)
        ds.createDimension("track", len(self.indices))
        track = ds.createVariable("track", "i4", ("track",))
        track.setncatts({"long_name": "track index", "units": "1"})
        track[:] = np.arange(len(self.indices))
        particle = ds.createVariable("particle", "i4", ("track",))
        particle.setncatts({"long_name": "index of the tracked grain in particles.nc and the bed file", "units": "1"})
        particle[:] = self.indices
        image = ds.createVariable("image", "i4", ("time", "track"))
        image.setncatts({"units": "1", "long_name": "periodic image: crossings of x = L minus crossings of x = 0 (unwrapped x = x + image L)"})
        for field in PARTICLE_FIELDS:
            for axis, name in zip("xyz", field.components):
                var = ds.createVariable(name, "f8", ("time", "track"))
                var.setncatts({"units": field.units, "long_name": f"{field.long_name}, {axis} component", "coverage_content_type": "modelResult"})
                if name == "z":
                    var.positive = "up"
        return ds

    def open(self, model, restart_time: float | None) -> None:
        kept = _records_until(self.path, restart_time)
        self._dataset = self._create()
        copy_records(self._dataset, kept, PARTICLE_VARIABLES)
        self._dataset.sync()

    def write(self, clock, model) -> None:
        ds = self._dataset
        index = ds.dimensions["time"].size
        ds["time"][index] = clock.time
        snapshot = particle_snapshot(model)
        for field in PARTICLE_FIELDS:
            values = snapshot[field.name][self.indices]
            for axis, name in enumerate(field.components):
                ds[name][index, :] = values[:, axis]
        ds["image"][index, :] = model.images()[self.indices]
        ds.sync()

    def close(self) -> None:
        if self._dataset is not None and self._dataset.isopen():
            self._dataset.close()
        self._dataset = None
