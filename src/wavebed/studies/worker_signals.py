"""Signals in the worker processes of a study's local Dask cluster.

Ctrl-C in a terminal reaches every process of its group, and a batch system's SIGTERM every
process of the job. By default either kills a worker with its run in flight, past that run's last
checkpoint. So each local worker leaves SIGINT to the study, which stops the runs through its Dask
event, and turns a SIGTERM into a stop request that its run in flight polls (a second SIGTERM
ends the process at once, so a worker can always be stopped).
"""

from __future__ import annotations

import os
import signal
import threading

from distributed import WorkerPlugin

received: int | None = None
"""The SIGTERM this worker process received, if one came."""


def hold_signals() -> None:
    """In the main thread of a worker process: ignore SIGINT, record SIGTERM in :data:`received`."""

    def hold(number, frame):
        global received
        if received is not None:
            os._exit(128 + number)
        received = number

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, hold)


class LocalWorkerSignals(WorkerPlugin):
    """Registered on a study's local cluster: every worker, a restarted one too, holds its signals."""

    def setup(self, worker) -> None:
        if threading.current_thread() is threading.main_thread():
            hold_signals()
