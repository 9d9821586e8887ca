"""Checkpoints: the complete state of a run (model, clock), written atomically, for restarts
that continue bit-for-bit."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

import wavebed

PATTERN = "checkpoint_*.npz"


class Checkpointer:
    """Writes ``checkpoints/checkpoint_<iteration>.npz`` on its schedule, keeping the latest ``keep``."""

    def __init__(self, directory: Path, schedule, *, keep: int = 2, metadata: dict | None = None):
        self.folder = Path(directory) / "checkpoints"
        self.schedule = schedule
        self.keep = keep
        self.metadata = metadata or {}

    def open(self, model, restart_time: float | None) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)

    def write(self, clock, model) -> Path:
        state = model.state_dict()
        header = {"iteration": clock.iteration, "dt": clock.dt, "time": clock.time, "version": wavebed.__version__, **self.metadata}
        path = self.folder / f"checkpoint_{clock.iteration:012d}.npz"
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as handle:
            np.savez(handle, header=np.array(json.dumps(header)), **{f"model/{k}": v for k, v in state.items()})
            handle.flush()
            os.fsync(handle.fileno())
        tmp.replace(path)
        for old in sorted(self.folder.glob(PATTERN))[: -self.keep]:
            old.unlink()
        return path

    def close(self) -> None:
        pass


def latest_checkpoint(directory: Path) -> Path | None:
    """The newest checkpoint of a run folder (or a checkpoint file itself)."""
    directory = Path(directory)
    if directory.is_file():
        return directory
    found = sorted((directory / "checkpoints").glob(PATTERN))
    return found[-1] if found else None


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(header, model state) of a checkpoint file."""
    with np.load(path) as data:
        header = json.loads(str(data["header"]))
        state = {k.removeprefix("model/"): data[k] for k in data.files if k.startswith("model/")}
    return header, state
