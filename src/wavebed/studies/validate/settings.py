"""What ``wavebed validate`` runs: the scans, their lengths and the grain models."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Settings:
    """What ``validate`` runs; ``quick()`` is a smaller variant for a first look and the tests."""

    length: float = 0.08
    periods: tuple[float, ...] = (2.0, 5.0)
    velocities: dict = field(default_factory=lambda: {2.0: (0.15, 0.2, 0.225, 0.25, 0.275, 0.3, 0.4), 5.0: (0.2, 0.25, 0.3, 0.35, 0.4, 0.5)})
    """U₁ [m/s] scanned at each period T [s]."""
    steepness: tuple[str, ...] = ("1/150", "1/100", "1/60", "1/40", "1/20")
    case_a_length: float = 0.1
    fluid_every: int = 10
    snapshots_per_period: int = 32
    flume_time: float = 80.0
    """Simulated seconds of the flume; its profiles are averaged over the second half. The settled
    bed takes about 30 s to reach its bedload: the rate rises from 0.6 to 2–3× the measured one
    over the first 30 s and then fluctuates about its mean (docs/model.md, "Frey's three
    experiments"), so a run of 20 s averaged that rise."""
    flume_length: float = 0.6
    flume_experiments: tuple[int, ...] = (6, 14, 20)
    """Frey's (2014) experiments the flume runs (``wavebed.presets.FREY_EXPERIMENTS``)."""
    sheet_shields: tuple[float, ...] = (0.5, 1.0, 2.0)
    """θ_max (Swart, k_s = 2.5 d) of the sheet-flow runs in the tunnel."""
    sheet_period: float = 5.0
    sheet_layers: float = 40.0
    sheet_length: float = 0.02
    sheet_width: float | None = 0.01
    """A 3D bed 10 d × 5 d, periodic, over a random floor; None: plane grains (which slide as crystal layers)."""
    grains: tuple[str, ...] = ("spheres", "sand_like")
    """The grain models (``GRAIN_MODELS``) of the tunnel's quartz, onset and sheet flow, each over its own beds."""
    machinery_check: bool = False
    """A check of the machinery (small beds, short runs): its report says so and draws no verdict."""

    @classmethod
    def quick(cls) -> "Settings":
        return cls(
            length=0.04, periods=(2.0,), velocities={2.0: (0.15, 0.25, 0.4)}, steepness=("1/100", "1/40"), case_a_length=0.04,
            flume_time=2.0, flume_length=0.18, flume_experiments=(6,), sheet_shields=(1.0,), sheet_period=1.0, sheet_layers=16.0, sheet_width=None,
            machinery_check=True,
        )
