"""wavebed: sand grains moved by water waves, grain by grain (DEM + volume-averaged fluid)."""

__version__ = "0.1.0"
