"""A command run on several MPI ranks (``mpiexec -n 4 wavebed run ...``): one voice, and no rank
left waiting when another stops.

Rank 0 says what the command says; the others keep their lines. When the command fails on every
rank (bad input, an unstable run: the ranks share what they check) it ends there as on one rank.
When it fails on some ranks only (a disk full where rank 0 writes, a bug), those print their lines
(prefixed with the rank) and abort the job, so that the ranks waiting for them in a collective do
not hang: nothing half-written is left, since every file is written to a temporary name and
renamed.
"""

from __future__ import annotations

import sys
import time

ALONE_AFTER = 5.0
"""Seconds a failed rank waits for the others to fail too before it aborts the job."""


class Job:
    def __init__(self):
        from mpi4py import MPI

        self._mpi = MPI
        self.world = MPI.COMM_WORLD
        self.rank, self.size = self.world.rank, self.world.size
        # failures meet on a communicator of their own, not in the middle of the run's collectives
        self._failures = self.world.Dup()
        self._kept: list[str] = []

    def say(self, text: str) -> None:
        if self.rank == 0:
            print(text, file=sys.stderr, flush=True)
        else:
            self._kept.append(text)

    def end(self, code: int) -> int:
        """The exit code of this rank, once every rank has failed too; or abort the job."""
        if code == 0:
            return 0
        meeting = self._failures.Ibarrier()
        deadline = time.monotonic() + ALONE_AFTER
        while not meeting.Test():
            if time.monotonic() > deadline:
                for line in self._kept:
                    print(f"rank {self.rank}: {line}", file=sys.stderr, flush=True)
                self.world.Abort(code)
            time.sleep(0.01)
        return code
