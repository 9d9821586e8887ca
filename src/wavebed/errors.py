"""Errors a user can act on. Each message names the cause, and where and when it happened."""

from __future__ import annotations

from pathlib import Path

EXIT_SIGNAL_BASE = 128
"""A run stopped by signal N exits 128 + N, as a shell reports it: 130 for Ctrl-C, 143 for SIGTERM."""


class WavebedError(Exception):
    """Base class of the errors wavebed raises on bad input or a failed run."""


class CaseFileError(WavebedError):
    """A case file that cannot be read or does not validate."""


class InitialStateError(WavebedError):
    """Initial grains that overlap, lie outside the domain, or do not fit the case."""


class TimeStepError(WavebedError):
    """A time step that does not resolve the contact time or another stability limit."""


class InstabilityError(WavebedError):
    """A run that went unstable: NaN, runaway overlap, or grains moving too far per step."""

    def __init__(self, message: str, *, time: float, iteration: int, quantity: str, index: int | None):
        super().__init__(message)
        self.time = time
        self.iteration = iteration
        self.quantity = quantity
        self.index = index
        self.checkpoint: Path | None = None  # the run's last good checkpoint, set by the simulation that stops


class CheckpointError(WavebedError):
    """A checkpoint that cannot be read, is incomplete, or belongs to another case."""


class OutputError(WavebedError):
    """An output folder or file that cannot be written, or that holds another run."""


class FolderHoldsRun(OutputError):
    """An output folder that holds another run, where a fresh one was asked for."""


class FolderInUse(OutputError):
    """An output folder that another live process is writing (it holds the folder's lock)."""


class RunInterrupted(WavebedError):
    """A run stopped by a signal (SIGINT, SIGTERM) at a step boundary, after writing a checkpoint."""

    def __init__(self, message: str, *, signal_number: int, checkpoint=None):
        super().__init__(message)
        self.signal_number = signal_number
        self.checkpoint = checkpoint


class StudyInterrupted(RunInterrupted):
    """A study (sweep, reproduce, validate) stopped by a signal: its runs in flight wrote a
    checkpoint and stopped; the message says which runs are done and which stopped where."""


class RecoveryWarning(UserWarning):
    """A restart that had to set aside a damaged file; the message says what was kept and what redone."""
