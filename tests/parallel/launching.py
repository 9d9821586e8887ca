"""Helpers of the decomposed-run tests: launch a script on several ranks with the MPI that the
test extra installs (the mpich wheel's mpiexec beside this Python), oversubscribed on a small machine."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent


def mpiexec() -> str:
    beside = Path(sys.executable).parent / "mpiexec"
    found = str(beside) if beside.exists() else shutil.which("mpiexec")
    if found is None:
        pytest.fail('no mpiexec: the test extra brings one (pip install ".[test]")')
    return found


def launch(ranks: int, *arguments: str, timeout: float = 600, check: bool = True) -> subprocess.CompletedProcess:
    """Run ``python *arguments`` serially (``ranks`` = 0: no MPI at all) or under mpiexec."""
    command = [sys.executable, *arguments]
    if ranks:
        command = [mpiexec(), "-n", str(ranks), *command]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PMI_", "OMPI_", "PMIX_"))}
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env)
    if check and result.returncode != 0:
        raise AssertionError(f"{' '.join(command)} failed ({result.returncode}):\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result
