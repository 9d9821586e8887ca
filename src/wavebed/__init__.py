"""wavebed: sand grains moved by water waves, grain by grain (DEM + volume-averaged fluid)."""

import os

import warp as _wp

__version__ = "0.1.0"

# Warp's start-up banner and per-module load lines would drown the command line's own output.
if not os.environ.get("WAVEBED_VERBOSE"):
    _wp.config.log_level = _wp.LOG_WARNING
