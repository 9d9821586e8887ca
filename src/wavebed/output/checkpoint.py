"""Checkpoints: the complete state of a run (model, clock), written atomically, for restarts
that continue bit-for-bit."""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

import wavebed
from wavebed.errors import CheckpointError

PATTERN = "checkpoint_*.npz"


class Checkpointer:
    """Writes ``checkpoints/checkpoint_<iteration>.npz`` on its schedule, keeping the latest ``keep``."""

    def __init__(self, directory: Path, schedule, *, keep: int = 2, metadata: dict | None = None):
        self.folder = Path(directory) / "checkpoints"
        self.schedule = schedule
        self.keep = keep
        self.metadata = metadata or {}
        self.last_written: Path | None = None

    def open(self, model, restart_time: float | None) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)

    def write(self, clock, model) -> Path:
        state = model.state_dict()
        header = {"iteration": clock.iteration, "dt": clock.dt, "time": clock.time, "version": wavebed.__version__, **self.metadata}
        path = self.folder / f"checkpoint_{clock.iteration:012d}.npz"
        tmp = path.with_name(path.name + ".tmp")
        try:
            with open(tmp, "wb") as handle:
                np.savez(handle, header=np.array(json.dumps(header)), **{f"model/{k}": v for k, v in state.items()})
                handle.flush()
                os.fsync(handle.fileno())
        except OSError as error:
            tmp.unlink(missing_ok=True)  # a partial file would hold the space a restart needs
            error.filename = error.filename or str(tmp)
            raise
        tmp.replace(path)
        for old in sorted(self.folder.glob(PATTERN))[: -self.keep]:
            old.unlink()
        self.last_written = path
        return path

    def close(self) -> None:
        pass


def checkpoints(directory: Path) -> list[Path]:
    """The checkpoints of a run folder, newest first (or a checkpoint file itself)."""
    directory = Path(directory)
    if directory.is_file():
        return [directory]
    return sorted((directory / "checkpoints").glob(PATTERN), reverse=True)


def latest_checkpoint(directory: Path) -> Path | None:
    """The newest checkpoint of a run folder (or a checkpoint file itself)."""
    found = checkpoints(directory)
    return found[0] if found else None


HEADER_KEYS = ("iteration", "dt", "time", "version")


def read_header(path: Path) -> dict:
    """The header of a checkpoint alone (its clock and fingerprint), without loading its state;
    a file whose header cannot be read is a :class:`~wavebed.errors.CheckpointError`."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
    except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError) as error:
        raise CheckpointError(f"checkpoint {path}: its header cannot be read ({type(error).__name__})") from None
    if not isinstance(header, dict):
        raise CheckpointError(f"checkpoint {path}: its header is not a table")
    return header


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(header, model state) of a checkpoint file; a file that is not a complete wavebed
    checkpoint is a :class:`~wavebed.errors.CheckpointError` naming it and what is wrong."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            if "header" not in data.files:
                raise CheckpointError(f"checkpoint {path}: not a wavebed checkpoint (no header)")
            header = json.loads(str(data["header"]))
            state = {k.removeprefix("model/"): data[k] for k in data.files if k.startswith("model/")}
    except CheckpointError:
        raise
    except (OSError, EOFError, zipfile.BadZipFile, ValueError, KeyError) as error:
        reason = "truncated or damaged" if isinstance(error, (EOFError, zipfile.BadZipFile)) else f"{type(error).__name__}: {error}"
        raise CheckpointError(f"checkpoint {path}: cannot be read ({reason})") from None
    if not isinstance(header, dict) or any(key not in header for key in HEADER_KEYS):
        raise CheckpointError(f"checkpoint {path}: its header lacks {', '.join(k for k in HEADER_KEYS if k not in header)}")
    if not state:
        raise CheckpointError(f"checkpoint {path}: holds no model state")
    return header, state
