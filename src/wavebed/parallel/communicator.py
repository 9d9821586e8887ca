"""The MPI world a run was launched into, through mpi4py: found from the launcher's environment, so
that a serial run never imports MPI."""

from __future__ import annotations

import os

LAUNCHER_SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS")
"""What MPICH's hydra (and Intel MPI), Open MPI, PMIx launchers (srun --mpi=pmix) and MVAPICH set to the
number of ranks started."""


def launched_ranks() -> int:
    """How many ranks the launcher started (1 outside mpiexec/srun)."""
    for name in LAUNCHER_SIZE_VARIABLES:
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return 1


def world():
    """MPI's COMM_WORLD where the run was launched on several ranks, else None."""
    if launched_ranks() <= 1:
        return None
    try:
        from mpi4py import MPI
    except ImportError as error:
        raise RuntimeError(
            f"launched on {launched_ranks()} ranks, but mpi4py cannot be imported ({error}): "
            'pip install "wavebed[mpi]", or mpi4py built against the site\'s MPI'
        ) from None
    return MPI.COMM_WORLD


def local_rank() -> int:
    """The rank's number among those on its node (to pick its GPU)."""
    for name in ("MPI_LOCALRANKID", "OMPI_COMM_WORLD_LOCAL_RANK", "PMIX_LOCAL_RANK", "SLURM_LOCALID"):
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return 0


def launched_rank() -> int:
    """This process's rank as the launcher numbers it (0 outside mpiexec/srun), read before MPI starts."""
    for name in ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK"):
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return 0


def mpiexec_command(ranks: int, arguments: list[str]) -> list[str]:
    """``mpiexec -n ranks python -m wavebed.cli arguments``, with the mpiexec beside this Python (the
    mpich wheel's) or on the PATH."""
    import shutil
    import sys
    from pathlib import Path

    beside = Path(sys.executable).parent / "mpiexec"
    launcher = str(beside) if beside.exists() else shutil.which("mpiexec")
    if launcher is None:
        raise RuntimeError('no mpiexec to launch the ranks with: pip install "wavebed[mpi]", or load the site\'s MPI')
    return [launcher, "-n", str(ranks), sys.executable, "-m", "wavebed.cli", *arguments]
