"""A lock on an output folder, held for as long as one process writes it.

Two processes writing one run folder wreck it: a restart beside a live run sets the live run's open
NetCDF files aside and interleaves its records with them. The lock is an OS advisory lock
(``flock``) on ``<folder>/.wavebed.lock``: the kernel drops it when its process ends, however it
ends, so a run killed with SIGKILL leaves no stale lock to clear by hand. The file holds the PID of
the holder, so that the refusal can name it. Within one thread of one process the lock is
re-entrant: ``wavebed run`` takes it before making the bed and the simulation takes it again.
"""

from __future__ import annotations

import fcntl
import os
import threading
import warnings
from pathlib import Path

from wavebed.errors import FolderInUse

LOCK_NAME = ".wavebed.lock"


class LockWarning(UserWarning):
    """A run folder on a file system that takes no locks."""


_held: dict[tuple[Path, int], list] = {}  # (folder, thread) -> [file handle, depth]
_guard = threading.Lock()


class FolderLock:
    """The lock on ``folder`` (which must exist); :meth:`acquire` raises :class:`FolderInUse`,
    naming the holder's PID, when another process (or thread) holds it."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self._key = (self.folder.resolve(), threading.get_ident())
        self.held = False

    def acquire(self) -> "FolderLock":
        with _guard:
            entry = _held.get(self._key)
            if entry is not None:
                entry[1] += 1
                self.held = True
                return self
            handle = open(self.folder / LOCK_NAME, "a+", encoding="ascii")
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.seek(0)
                holder = handle.read().strip() or "unknown"
                handle.close()
                raise FolderInUse(
                    f"output folder {self.folder} is being written by another wavebed process (PID {holder}); "
                    "wait for it to end, stop it, or choose another folder"
                ) from None
            except OSError as error:
                # some cluster file systems are mounted without locks (Lustre's noflock): run, but say so
                warnings.warn(f"output folder {self.folder}: its file system takes no locks ({error.strerror}); "
                              "nothing keeps a second process from writing it", LockWarning, stacklevel=3)
            handle.seek(0)
            handle.truncate()
            handle.write(f"{os.getpid()}\n")
            handle.flush()
            _held[self._key] = [handle, 1]
            self.held = True
            return self

    def probe(self) -> None:
        """Raise :class:`FolderInUse` if another process holds the lock now (takes it for a moment)."""
        self.acquire()
        self.release()

    def release(self) -> None:
        if not self.held:
            return
        with _guard:
            self.held = False
            entry = _held[self._key]
            entry[1] -= 1
            if entry[1] == 0:
                del _held[self._key]
                try:
                    fcntl.flock(entry[0], fcntl.LOCK_UN)
                except OSError:  # a file system that took no lock (LockWarning) has none to drop
                    pass
                entry[0].close()

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()

    def __del__(self) -> None:
        self.release()
