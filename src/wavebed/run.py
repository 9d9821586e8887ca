"""``wavebed run``: a case from its bed to its output folder, without losing what is there.

A fresh run refuses a folder that holds another run unless told to replace it; a restart
continues only checkpoints of the same case, from the newest one that reads, and says what it
did about any file it could not use.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import warnings
from pathlib import Path
from typing import Literal

from wavebed.bed import load_bed, model_from_bed
from wavebed.build import coupled_model
from wavebed.config import Case, buoyant_gravity, changed_since, set_value
from wavebed.devices import rank_device
from wavebed.errors import CaseFileError, CheckpointError, FolderHoldsRun, OutputError, RecoveryWarning
from wavebed.output import output_writers
from wavebed.output.checkpoint import Checkpointer, checkpoints, read_checkpoint, read_header
from wavebed.output.lock import FolderLock
from wavebed.output.tracks import TrackWriter, tracked_grains
from wavebed.parallel.communicator import local_rank, world
from wavebed.parallel.ranks import ranks_of
from wavebed.presets import render_case
from wavebed.resources import check_memory
from wavebed.schedules import AnyOf, TimeInterval, WallTimeInterval
from wavebed.simulation import Simulation
from wavebed.short_run import shortened

RUN_FILES = ("case.toml", "particles.nc", "fluid.nc", "tracks.nc", "particles.pvd", "fluid.pvd", "summary.json")
RUN_FOLDERS = ("checkpoints", "vtk")
"""What a run writes into its folder (and ``--overwrite`` removes)."""

RUN_SECTIONS = ("domain", "grains", "bed", "contact", "fluid", "waves", "coupling", "forcing", "column", "time")
"""The case sections a run's state depends on: a checkpoint continues only a case equal in these,
time.end_time aside (a restart may run further); and [grid] when the case runs the extended grid
(left out otherwise, so that the checkpoints of earlier versions still continue)."""


def run_fingerprint(case: Case) -> tuple[str, dict]:
    """(hash, values) of what a checkpoint must share with the case that continues it."""
    sections = set(RUN_SECTIONS) | ({"grid"} if case.coupling.fluid == "grid" else set())
    data = case.model_dump(mode="json", include=sections)
    data["time"].pop("end_time", None)
    data["bed"].pop("file", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16], data


def prepare_output(output: Path, *, restart: bool, overwrite: bool) -> list[str]:
    """Make the output folder and check it (:func:`make_output_folder`), refusing one that (for a
    fresh run) holds another run, unless ``overwrite``. Nothing is deleted here: returns what an
    overwrite will replace (:func:`remove_run`), once the new run is built and ready to write."""
    make_output_folder(output)
    if restart:
        return []
    found = run_contents(output)
    if found and not overwrite:
        raise FolderHoldsRun(
            f"output folder {output} holds another run ({', '.join(found)}): continue it with --restart, "
            "replace it with --overwrite, or choose another folder"
        )
    return found


def make_output_folder(output: Path) -> None:
    """Make an output folder, refusing one that cannot be written, that another live process
    writes, or whose NetCDF files' names are taken by folders."""
    try:
        output.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"output folder {output}: a file of that name exists") from None
    except NotADirectoryError:
        raise OutputError(f"output folder {output}: lies below a file, not a folder") from None
    except OSError as error:
        raise OutputError(f"output folder {output}: cannot be created ({error.strerror})") from None
    probe = output / ".wavebed-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise OutputError(f"output folder {output}: cannot be written ({error.strerror})") from None
    FolderLock(output).probe()  # a live run here is the first thing to say
    for name in ("particles.nc", "fluid.nc"):
        if (output / name).is_dir():
            raise OutputError(f"{output / name}: is a folder, where the run writes a NetCDF file; move it away")


def run_contents(output: Path) -> list[str]:
    """The files and non-empty folders of a run in ``output`` (folders with a trailing /)."""
    found = [name for name in RUN_FILES if (output / name).exists()]
    return found + [f"{name}/" for name in RUN_FOLDERS if (output / name).is_dir() and any((output / name).iterdir())]


def remove_run(output: Path) -> None:
    """Delete the run in ``output`` (what :data:`RUN_FILES` and :data:`RUN_FOLDERS` name)."""
    for name in RUN_FILES:
        (output / name).unlink(missing_ok=True)
    for name in RUN_FOLDERS:
        shutil.rmtree(output / name, ignore_errors=True)


def restore_latest(simulation: Simulation, source: Path, case: Case) -> Path:
    """Continue ``simulation`` from the newest usable checkpoint of ``source`` (a run folder or a
    checkpoint file) and return it. Checkpoints of another case are refused; a damaged or
    incomplete newer one is skipped with a :class:`RecoveryWarning`."""
    candidates = checkpoints(source)
    if not candidates:
        raise CheckpointError(f"no checkpoint in {source}: nothing to restart from (run without --restart)")
    fingerprint, values = run_fingerprint(case)
    problems = []
    for path in candidates:
        try:
            header, state = read_checkpoint(path)
        except CheckpointError as error:
            problems.append(str(error))
            continue
        if "run_fingerprint" in header and header["run_fingerprint"] != fingerprint:
            recorded = json.loads(header.get("run_case", "{}"))
            changed = changed_since(values, recorded, set(values))
            if changed:
                raise CheckpointError(
                    f"checkpoint {path} belongs to another case (differs in: {', '.join(changed)}); "
                    "restart with the case that wrote it, or start afresh with --overwrite"
                )
        try:
            simulation.restore(header, state, source=path)
        except CheckpointError as error:
            problems.append(str(error))
            continue
        if problems:
            warnings.warn(f"skipped damaged checkpoints ({'; '.join(problems)}); restarting from {path}", RecoveryWarning, stacklevel=2)
        return path
    raise CheckpointError("; ".join(problems) if len(problems) == 1 else "no usable checkpoint: " + "; ".join(problems))


def build_simulation(case: Case, output: Path, *, restart: Path | None = None, progress: bool = False, overwrite: bool = False) -> Simulation:
    """The simulation of ``case`` writing into ``output``; from a checkpoint when ``restart``.

    The folder is locked for as long as the simulation exists (:class:`FolderLock`). With
    ``overwrite`` the run already there is deleted only once the new model is built, so that a
    case, bed or device that fails to build leaves it as it was."""
    output = Path(output)
    communicator = world()
    ranks = ranks_of(communicator)
    # on several ranks, rank 0 alone touches the folder, and writes the files
    replaced = ranks.first(lambda: prepare_output(output, restart=restart is not None, overwrite=overwrite))
    lock = ranks.first(lambda: FolderLock(output).acquire())
    try:
        simulation = _assemble(case, output, restart=restart, progress=progress, replaced=replaced, communicator=communicator)
    except BaseException:
        if lock is not None:
            lock.release()
        raise
    simulation.folder_lock = lock
    return simulation


def _assemble(case: Case, output: Path, *, restart: Path | None, progress: bool, replaced: list[str] | None,
              communicator=None) -> Simulation:
    check_memory(case)
    ranks = ranks_of(communicator)
    if ranks.size > 1 and case.clear_water:
        raise CaseFileError(f"grains.count = 0 (clear water) runs on one rank: there is no grain to spread over {ranks.size} ranks, "
                            "and every rank would solve the same water")
    if ranks.size > 1 and case.device == "cuda":
        case = set_value(case, "device", rank_device(case.device, local_rank()), origin="the rank's GPU")
    bed = load_bed(case.bed_path(), case)
    # Buoyancy, the hydrostatic part of −V_p ∇p, enters as a reduced gravity; the fluid adds the rest.
    granular = model_from_bed(case, bed, gravity=buoyant_gravity(case), communicator=communicator)
    model = coupled_model(case, granular, bed.surface_height)
    if replaced:
        ranks.first(lambda: remove_run(output))
    attributes = {"case_name": case.name, "case": render_case(case)}
    writers = {
        name: output_writers[name](output, TimeInterval(case.output.interval), attributes=attributes)
        for name in case.output.formats
    }
    tracks = case.output.tracks
    if tracks.grains or tracks.surface_near:
        p = bed.particles
        indices = tracked_grains(tracks.grains, tracks.surface_near, p.position, p.diameter, ~p.fixed, case.domain.length)
        writers["tracks"] = TrackWriter(output, TimeInterval(tracks.interval), indices, attributes=attributes)
    c = case.output.checkpoint
    schedules = [s for s in (c.interval and TimeInterval(c.interval), c.wall_time_interval and WallTimeInterval(c.wall_time_interval)) if s]
    fingerprint, values = run_fingerprint(case)
    metadata = {"case_name": case.name, "run_fingerprint": fingerprint, "run_case": json.dumps(values)}
    writers["checkpoint"] = Checkpointer(output, AnyOf(*schedules), keep=c.keep, metadata=metadata)
    simulation = Simulation(
        model,
        dt=case.time.dt,
        stop_time=shortened(case.time.end_time, f"the run into {output.name}"),
        check_interval=case.time.check_interval,
        max_overlap=case.time.max_overlap,
        progress=progress,
        output_writers=writers,
        ranks=ranks,
    )
    if restart is not None:
        path = restore_latest(simulation, Path(restart), case)
        if progress and ranks.writes:
            print(f"restarting from {path} at t = {simulation.time:.6g} s", file=sys.stderr)
    return simulation


def run_case(case: Case, output: Path, *, restart: Path | None = None, progress: bool = False, overwrite: bool = False,
             stop_request=None) -> Simulation:
    """Build and run ``case`` into ``output`` (see :func:`build_simulation`); the folder's lock is
    released when the run ends, however it ends. ``stop_request`` is the simulation's."""
    output = Path(output)
    simulation = build_simulation(case, output, restart=restart, progress=progress, overwrite=overwrite)
    try:
        simulation.stop_request = stop_request
        simulation.ranks.first(lambda: (output / "case.toml").write_text(render_case(case, f"case as run by wavebed into {output.name}")))
        simulation.run()
    finally:
        if simulation.folder_lock is not None:
            simulation.folder_lock.release()
    return simulation


RunState = Literal["empty", "finished", "stopped", "unfinished", "other"]


def run_state(case: Case, output: Path) -> RunState:
    """What a study finds in one of its run folders: nothing of a run ("empty"), this case's run
    finished (its summary.json carries the case's fingerprint), "stopped" with a checkpoint of this
    case to continue from, "unfinished" without one (a run killed before its first checkpoint:
    replaced), or the run of "other" case."""
    output = Path(output)
    if not run_contents(output):
        return "empty"
    fingerprint, _ = run_fingerprint(case)
    summary = output / "summary.json"
    if summary.exists():
        try:
            recorded = json.loads(summary.read_text()).get("run_fingerprint")
        except (OSError, ValueError, AttributeError):
            recorded = None
        if recorded == fingerprint:
            return "finished"
    found = checkpoints(output)
    if not found:
        return "unfinished"
    for path in found:
        try:
            header = read_header(path)
        except CheckpointError:
            continue
        return "stopped" if header.get("run_fingerprint") == fingerprint else "other"
    return "unfinished"
