"""The simulation: clock, stop time, callbacks and output writers around a model.

The model owns the physics and ``step(dt, steps)``; the simulation decides how many steps to take
between events (writer and callback schedules, health checks, the stop time) and runs them in one
call, so Python does a little work per chunk of steps and none per grain.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time as _time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from tqdm import tqdm

from wavebed.errors import CheckpointError, InstabilityError, OutputError, RunInterrupted
from wavebed.parallel.ranks import Ranks, SingleRank
from wavebed.schedules import Schedule


@dataclass
class Callback:
    function: Callable[["Simulation"], None]
    schedule: Schedule


@runtime_checkable
class SteppedModel(Protocol):
    """What a simulation drives: the grains alone (:class:`wavebed.dem.model.GranularModel`) or
    grains and a fluid (:class:`wavebed.fluid.coupled.CoupledModel`)."""

    def compute_forces(self, dt: float) -> None: ...

    def step(self, dt: float, steps: int = 1) -> None: ...

    def check_health(self, dt: float, time: float, iteration: int, max_overlap: float) -> None: ...

    def state_dict(self) -> dict[str, np.ndarray]: ...

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None: ...


class OutputWriter(Protocol):
    """What a simulation writes on its schedule: a registered output format, the tracks, a checkpointer."""

    schedule: Schedule

    def open(self, model: SteppedModel, restart_time: float | None) -> None: ...

    def write(self, simulation: "Simulation", model: SteppedModel) -> object: ...

    def close(self) -> None: ...


@dataclass
class Simulation:
    """Advance ``model`` with time step ``dt`` until ``stop_time``.

    ``output_writers`` are objects with ``schedule``, ``open(model, restart_time)``,
    ``write(clock, model)`` and ``close()``. A writer named ``"checkpoint"`` is also written when
    the run ends, is interrupted (Ctrl-C) or goes unstable (its last *good* state: health is
    checked before anything is written).
    """

    model: SteppedModel
    dt: float
    stop_time: float
    check_interval: int = 100
    max_overlap: float = 0.25
    progress: bool = False
    iteration: int = 0
    output_writers: dict[str, OutputWriter] = field(default_factory=dict)
    callbacks: dict[str, Callback] = field(default_factory=dict)
    restarted: bool = False
    wall_time: float = 0.0
    stop_request: Callable[[], int | None] | None = None
    """Polled between chunks of steps: a signal number asks the run to checkpoint and stop as if
    it had received that signal (a study's runs on Dask workers, where no handler can be installed)."""
    folder_lock: object | None = None
    """The lock on the output folder that this simulation writes (held while it exists)."""
    ranks: SingleRank | Ranks = field(default_factory=SingleRank)
    """The ranks of a decomposed run (:mod:`wavebed.parallel`): every rank runs this simulation,
    they agree on which writers are due and on a signal, and rank 0 writes what a model's
    ``snapshot`` gathers."""

    @property
    def time(self) -> float:
        return self.iteration * self.dt

    # --- restart ------------------------------------------------------------------------------

    def restore(self, header: dict, state: dict, *, source=None) -> None:
        """Continue from a checkpoint (see :func:`wavebed.output.checkpoint.read_checkpoint`)."""
        where = f"checkpoint {source}" if source is not None else "checkpoint"
        if header["dt"] != self.dt:
            raise CheckpointError(f"{where} was written with dt = {header['dt']} s, the case has time.dt = {self.dt} s")
        missing = sorted(set(self.model.state_dict()) - set(state))
        if missing:
            raise CheckpointError(f"{where} lacks {len(missing)} parts of the model state ({', '.join(missing[:4])}{', ...' if len(missing) > 4 else ''}): it is incomplete or from another kind of run")
        self.model.load_state_dict(state)
        self.iteration = int(header["iteration"])
        self.restarted = True

    # --- running ------------------------------------------------------------------------------

    def _steps_to_next_event(self) -> int:
        remaining = math.ceil((self.stop_time - self.time) / self.dt - 1e-6)
        candidates = [remaining, self.check_interval - self.iteration % self.check_interval]
        for schedule in [w.schedule for w in self.output_writers.values()] + [c.schedule for c in self.callbacks.values()]:
            steps = schedule.steps_until(self)
            if steps is not None:
                candidates.append(steps)
        return max(1, min(candidates))

    def _actuate(self) -> None:
        writers = self.output_writers
        due = self.ranks.any([bool(writer.schedule(self)) for writer in writers.values()])
        names = [name for name, is_due in zip(writers, due) if is_due]
        if names:
            view = self._output_view(state="checkpoint" in names)
            if self.ranks.writes:
                for name in names:
                    with _naming_the_file(name, writers[name], self):
                        writers[name].write(self, view)
        for callback in self.callbacks.values():
            if callback.schedule(self):
                callback.function(self)

    def _output_view(self, *, state: bool):
        """What the writers read: the model itself, or what a decomposed model gathers from its
        ranks (``snapshot``; every rank takes part, with ``state`` for a checkpoint)."""
        snapshot = getattr(self.model, "snapshot", None)
        return self.model if snapshot is None else snapshot(state=state)

    def _check(self) -> None:
        self.model.check_health(self.dt, self.time, self.iteration, self.max_overlap)

    def run(self) -> None:
        """Run to ``stop_time``.

        SIGINT (Ctrl-C) and SIGTERM (a batch scheduler's warning) are held until the chunk of steps
        under way ends, so the checkpoint then written matches its clock; the run then stops with
        :class:`~wavebed.errors.RunInterrupted`. On instability the last good checkpoint stays and
        InstabilityError propagates, carrying that checkpoint's path (None if there is none).
        """
        restart_time = self.time if self.restarted else None
        bar = None
        start = _time.monotonic()
        with _DeferredSignals() as signals:
            try:
                for name, writer in self.output_writers.items():
                    if self.ranks.writes:
                        with _naming_the_file(name, writer, self):
                            writer.open(self.model, restart_time)
                    writer.schedule.initialize(self)
                for callback in self.callbacks.values():
                    callback.schedule.initialize(self)
                if not self.restarted:
                    self.model.compute_forces(self.dt)
                bar = _ProgressBar(self) if self.progress and self.ranks.writes else None
                self._check()
                self._actuate()
                while self.time < self.stop_time - 1e-9 * self.dt:
                    received = signals.received
                    if received is None and self.stop_request is not None:
                        received = self.stop_request()
                    received = self.ranks.signal(received)
                    if received is not None:
                        self._stop_on_signal(received)
                    steps = self._steps_to_next_event()
                    self.model.step(self.dt, steps)
                    self.iteration += steps
                    self._check()
                    self._actuate()
                    if bar:
                        bar.update()
                self._write_final_checkpoint()
            except KeyboardInterrupt:
                # raised by a callback, or arriving where no handler could be installed (not the main thread)
                self._write_final_checkpoint()
                raise
            except InstabilityError as error:
                checkpoint = self.output_writers.get("checkpoint")
                error.checkpoint = getattr(checkpoint, "last_written", None)
                raise
            finally:
                self.wall_time += _time.monotonic() - start
                if bar:
                    bar.close()
                if self.ranks.writes:
                    for writer in self.output_writers.values():
                        writer.close()

    def _stop_on_signal(self, signal_number: int) -> None:
        path = self._write_final_checkpoint()
        name = signal.Signals(signal_number).name
        where = f"checkpoint written: {path}; continue with --restart" if path else "no checkpoint is written (the run has no checkpoint writer)"
        raise RunInterrupted(f"{name}: stopped at t = {self.time:.6g} s (step {self.iteration}); {where}",
                             signal_number=signal_number, checkpoint=path)

    def _write_final_checkpoint(self):
        checkpoint = self.output_writers.get("checkpoint")
        if checkpoint is None:
            return None
        view = self._output_view(state=True)
        if not self.ranks.writes:
            return None
        with _naming_the_file("checkpoint", checkpoint, self):
            return checkpoint.write(self, view)


@contextmanager
def _naming_the_file(name: str, writer, simulation: Simulation):
    """A writer that cannot write (a full disk, a quota, a folder gone) stops the run with a
    message naming the file and how to continue, not an OSError without a name. The checkpoints
    are written to a temporary name and renamed, so the newest complete one stays usable."""
    try:
        yield
    except OSError as error:
        target = error.filename or getattr(writer, "path", None) or getattr(writer, "folder", None) or name
        checkpoint = simulation.output_writers.get("checkpoint")
        kept = getattr(checkpoint, "last_written", None)
        after = (f"the last complete checkpoint is {kept}: free space and continue with --restart" if kept
                 else "no checkpoint was written yet: free space and run again")
        raise OutputError(f"{name} output: cannot write {target} at t = {simulation.time:.6g} s ({error.strerror or error}); {after}") from None


class _DeferredSignals:
    """Holds SIGINT and SIGTERM while a run steps; the run polls ``received`` between chunks.

    Python runs a signal handler between bytecodes, so without this an interrupt can land inside
    ``model.step``, between two launches, and a checkpoint written then would be ahead of its clock.
    Only the main thread can install handlers; elsewhere (a Dask worker) signals act as before.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __enter__(self) -> "_DeferredSignals":
        self.received: int | None = None
        self.previous = {}
        if threading.current_thread() is threading.main_thread():
            for number in self.SIGNALS:
                self.previous[number] = signal.signal(number, self._hold)
        return self

    def _hold(self, number, frame) -> None:
        self.received = number

    def __exit__(self, *exc) -> None:
        for number, handler in self.previous.items():
            signal.signal(number, handler)


class _ProgressBar:
    """Simulated time, speed and ETA on stderr: a tqdm bar on a terminal; elsewhere (a log file, a
    batch job) one line every :data:`LOG_EVERY` of the run, since a bar's rewrites there make one
    endless line."""

    LOG_EVERY = 0.1

    def __init__(self, simulation: Simulation):
        self.simulation = simulation
        self.start_time = simulation.time
        self.start_wall = _time.monotonic()
        self.start_iteration = simulation.iteration
        self.bar = tqdm(
            total=simulation.stop_time,
            initial=simulation.time,
            unit="s",
            unit_scale=False,
            bar_format="{l_bar}{bar}| t = {n:.4f}/{total:.4f} s [{elapsed}<{remaining}{postfix}]",
            file=sys.stderr,
            dynamic_ncols=True,
            mininterval=0.5,
            disable=None,  # a bar only on a terminal
        )
        span = simulation.stop_time - simulation.time
        self.next_line = simulation.time + self.LOG_EVERY * span if span > 0 else math.inf

    def _speed(self) -> str:
        sim = self.simulation
        elapsed = max(_time.monotonic() - self.start_wall, 1e-9)
        steps = sim.iteration - self.start_iteration
        return f"{steps / elapsed:,.0f} steps/s, {(sim.time - self.start_time) / elapsed:.3g} s sim per s"

    def update(self) -> None:
        sim = self.simulation
        # the last step may end a rounding error past the stop time: the bar stops at its total
        now = min(sim.time, self.bar.total)
        if self.bar.disable:
            if sim.time >= self.next_line - 1e-12:
                share = (sim.time - self.start_time) / max(sim.stop_time - self.start_time, 1e-300)
                elapsed = _time.monotonic() - self.start_wall
                print(f"t = {now:.4g}/{sim.stop_time:.4g} s ({min(share, 1.0):.0%}) after {elapsed:.0f} s, {self._speed()}", file=sys.stderr, flush=True)
                span = sim.stop_time - self.start_time
                while self.next_line <= sim.time + 1e-12:
                    self.next_line += self.LOG_EVERY * span
            return
        self.bar.set_postfix_str(self._speed(), refresh=False)
        self.bar.update(now - self.bar.n)

    def close(self) -> None:
        self.bar.close()


__all__ = ["Callback", "InstabilityError", "Simulation"]
