"""What a simulation must agree on across the ranks of a decomposed run: which writers are due, a
signal one rank received, and which rank writes the files. A serial run has one rank, and nothing
to agree."""

from __future__ import annotations

import numpy as np

from wavebed.errors import WavebedError


class SingleRank:
    """A run on one rank: it writes, and its decisions are everyone's."""

    size = 1
    writes = True

    def any(self, flags: list[bool]) -> list[bool]:
        return list(flags)

    def signal(self, received: int | None) -> int | None:
        return received

    def first(self, function):
        """``function()``, which touches the files (the output folder, its lock)."""
        return function()


class Ranks:
    """The ranks of an MPI communicator: rank 0 writes the files; a writer is due, or a signal
    received, if it is on any rank (a wall-clock schedule or a signal reaches ranks at different
    steps), so that every rank enters the same gathers."""

    def __init__(self, communicator):
        from mpi4py import MPI

        self._max = MPI.MAX
        self.communicator = communicator
        self.size = communicator.size
        self.writes = communicator.rank == 0

    def any(self, flags: list[bool]) -> list[bool]:
        local = np.array(flags, dtype=np.int32)
        agreed = np.zeros_like(local)
        self.communicator.Allreduce(local, agreed, op=self._max)
        return [bool(flag) for flag in agreed]

    def signal(self, received: int | None) -> int | None:
        agreed = self.communicator.allreduce(received or 0, op=self._max)
        return agreed or None

    def first(self, function):
        """``function()`` on rank 0 alone (what touches the files: the output folder, its lock),
        its result there; an error it raises is raised on every rank, so none is left waiting."""
        value, failure = None, None
        if self.writes:
            try:
                value = function()
            except Exception as error:
                failure = error
        told = self.communicator.bcast(None if failure is None else (type(failure), str(failure)), root=0)
        if failure is not None:
            raise failure
        if told is not None:
            raise _remade(*told)
        return value


def _remade(kind: type, message: str) -> Exception:
    """The error rank 0 raised, for the other ranks (as a WavebedError where its class needs more)."""
    try:
        return kind(message)
    except TypeError:
        return WavebedError(message)


def ranks_of(communicator) -> SingleRank | Ranks:
    return SingleRank() if communicator is None or communicator.size == 1 else Ranks(communicator)
