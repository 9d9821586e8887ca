"""Output for ParaView: one ``.vtp`` (VTK XML PolyData) of the grains per snapshot, and for a
coupled run one ``.vtr`` (RectilinearGrid) of the fluid cells, each listed with its time in a
``.pvd`` collection. Binary data, base64-encoded inline."""

from __future__ import annotations

import base64
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from wavebed.errors import RecoveryWarning
from wavebed.output import output_writers
from wavebed.output.fields import particle_snapshot

_VTK_TYPES = {np.dtype("float64"): "Float64", np.dtype("int32"): "Int32", np.dtype("int64"): "Int64", np.dtype("uint8"): "UInt8"}


def _data_array(name: str, values: np.ndarray, components: int = 1) -> str:
    values = np.ascontiguousarray(values)
    raw = values.tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    return (
        f'<DataArray type="{_VTK_TYPES[values.dtype]}" Name="{name}" '
        f'NumberOfComponents="{components}" format="binary">{payload}</DataArray>'
    )


def write_vtp(path: Path, points: np.ndarray, point_data: dict[str, np.ndarray]) -> None:
    """Write points with per-point data as a VTK XML PolyData file (vertices only)."""
    n = len(points)
    arrays = []
    for name, values in point_data.items():
        components = 1 if values.ndim == 1 else values.shape[1]
        arrays.append(_data_array(name, values, components))
    connectivity = _data_array("connectivity", np.arange(n, dtype=np.int64))
    offsets = _data_array("offsets", np.arange(1, n + 1, dtype=np.int64))
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f'<PolyData><Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f'<PointData Scalars="diameter" Vectors="velocity">{"".join(arrays)}</PointData>\n'
        f"<Points>{_data_array('Points', points.astype(np.float64), 3)}</Points>\n"
        f"<Verts>{connectivity}{offsets}</Verts>\n"
        "</Piece></PolyData>\n</VTKFile>\n"
    )
    path.write_text(text)


def write_vtr(path: Path, x_edges: np.ndarray, z_edges: np.ndarray, cell_data: dict[str, np.ndarray]) -> None:
    """A VTK XML RectilinearGrid (the x–z plane at y = 0) with cell data of shape (nz, nx) or,
    for vectors, (nz, nx, 3)."""
    nx, nz = len(x_edges) - 1, len(z_edges) - 1
    arrays = ""
    for name, values in cell_data.items():
        values = np.asarray(values, dtype=np.float64)
        components = 3 if values.ndim == 3 else 1
        arrays += _data_array(name, np.ascontiguousarray(values.reshape(nz * nx, components) if components == 3 else values.ravel()), components)
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="RectilinearGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f'<RectilinearGrid WholeExtent="0 {nx} 0 0 0 {nz}"><Piece Extent="0 {nx} 0 0 0 {nz}">\n'
        f"<CellData>{arrays}</CellData>\n"
        f"<Coordinates>{_data_array('x', x_edges.astype(np.float64))}{_data_array('y', np.zeros(1))}{_data_array('z', z_edges.astype(np.float64))}</Coordinates>\n"
        "</Piece></RectilinearGrid>\n</VTKFile>\n"
    )
    path.write_text(text)


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    """A ParaView collection: each (time, file) is one time step."""
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="1.0">', "<Collection>"]
    lines += [f'<DataSet timestep="{t!r}" part="0" file="{name}"/>' for t, name in entries]
    lines += ["</Collection>", "</VTKFile>", ""]
    tmp = path.with_suffix(".pvd.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(path)


def read_pvd(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    return [(float(e.get("timestep")), e.get("file")) for e in root.iter("DataSet")]


def _entries_until(pvd: Path, restart_time: float | None) -> list[tuple[float, str]] | None:
    """The collection's entries up to ``restart_time``; None (with a warning, the file set aside)
    when it cannot be read."""
    if restart_time is None or not pvd.exists():
        return []
    try:
        return [(t, f) for t, f in read_pvd(pvd) if t <= restart_time + 1e-12]
    except (ET.ParseError, OSError, TypeError, ValueError) as error:
        aside = pvd.with_name(pvd.name + ".damaged")
        pvd.replace(aside)
        warnings.warn(f"{pvd} could not be read ({error}); moved to {aside.name}, and written anew from t = {restart_time:.6g} s",
                      RecoveryWarning, stacklevel=2)
        return None


@output_writers.register("vtk")
class VTKParticleWriter:
    """Writes ``vtk/particles_NNNNNN.vtp`` and ``particles.pvd`` in the output folder."""

    def __init__(self, directory: Path, schedule, *, attributes: dict[str, str] | None = None):
        self.directory = Path(directory)
        self.folder = self.directory / "vtk"
        self.pvd = self.directory / "particles.pvd"
        self.fluid_pvd = self.directory / "fluid.pvd"
        self.schedule = schedule
        self.entries: list[tuple[float, str]] = []
        self.fluid_entries: list[tuple[float, str]] = []

    def open(self, model, restart_time: float | None) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        self._diameter = model.diameter.copy()
        self._fixed = (~model.mobile).astype(np.uint8)
        self.entries = _entries_until(self.pvd, restart_time)
        self.fluid_entries = _entries_until(self.fluid_pvd, restart_time)
        # after a damaged collection, number new files past the old ones rather than over them
        self._first = {"particles": 0, "fluid": 0}
        for kind, entries in (("particles", self.entries), ("fluid", self.fluid_entries)):
            if entries is None:
                self._first[kind] = len(list(self.folder.glob(f"{kind}_*")))
        self.entries = self.entries or []
        self.fluid_entries = self.fluid_entries or []

    def write(self, clock, model) -> None:
        snapshot = particle_snapshot(model)
        name = f"vtk/particles_{self._first['particles'] + len(self.entries):06d}.vtp"
        write_vtp(
            self.directory / name,
            snapshot["position"],
            {
                "diameter": self._diameter,
                "velocity": snapshot["velocity"],
                "angular_velocity": snapshot["angular_velocity"],
                "fixed": self._fixed,
            },
        )
        self.entries.append((clock.time, name))
        write_pvd(self.pvd, self.entries)
        if hasattr(model, "fluid"):
            fluid = model.fluid
            name = f"vtk/fluid_{self._first['fluid'] + len(self.fluid_entries):06d}.vtr"
            x_edges, z_edges = fluid.cell_edges()
            fields = fluid.fields()
            velocity = np.stack([fields["u"], np.zeros_like(fields["u"]), fields["w"]], axis=-1)
            scalars = {key: value for key, value in fields.items() if key not in ("u", "w")}
            write_vtr(self.directory / name, x_edges, z_edges, {"velocity": velocity, **scalars})
            self.fluid_entries.append((clock.time, name))
            write_pvd(self.fluid_pvd, self.fluid_entries)

    def close(self) -> None:
        pass
