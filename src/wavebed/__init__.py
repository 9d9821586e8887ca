"""wavebed: sand grains moved by water waves, grain by grain (DEM + volume-averaged fluid)."""

import os

import warp as _wp

__version__ = "0.1.0"


def _init_warp_quietly() -> None:
    """Start Warp with its own messages silenced unless ``WAVEBED_VERBOSE`` is set: its banner and
    module-load lines, and the CUDA-driver warning its C code writes to the stderr descriptor on a
    machine without a GPU (once per process, so once per Dask worker). A user who asks for a CUDA
    device that is not there gets wavebed's own message (:func:`wavebed.devices.check_device`)."""
    if os.environ.get("WAVEBED_VERBOSE"):
        return
    _wp.config.log_level = _wp.LOG_WARNING
    _wp.config.quiet = True
    try:
        saved = os.dup(2)
    except OSError:  # no stderr descriptor to silence
        _wp.init()
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        _wp.init()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


_init_warp_quietly()
