"""The validation's cases, built from the presets: the tunnel's onset scans, the paper's case A, Frey's
flume, the sheet-flow runs; the bed each family of runs shares; the Shields number they are set by."""

from __future__ import annotations

from pathlib import Path

from wavebed.bed import make_bed
from wavebed.build.forcing import swart_shields
from wavebed.config import Case, set_value
from wavebed.presets import frey_preset_name, preset_case
from wavebed.studies.validate.settings import Settings


GRAIN_MODELS = {
    "spheres": {},
    "sand_like": {"contact.rolling_friction": 0.4, "contact.rolling": "epsd"},
}
"""The grain models of the tunnel's quartz, as case keys over the tunnel preset's: smooth spheres,
and spheres that resist rolling as natural sand does. With μ_r = 0.4 (Ai et al.'s elastic–plastic spring) a
thick flowing layer of the preset's grains stops at 29.7–30.6° (``examples/angle_of_repose.py
--case``), against 18.4–19.4° without: natural sand's dynamic angle of repose is about 30°, between
the ~25° of rounded grains and the ~40° of angular ones (Kleinhans et al. 2011, J. Geophys. Res.
116, E11004). Spheres of this friction cannot go much higher: the constant-torque model saturates
at 26–28° (μ_r = 0.4–1), the spring reaches 30.6–31.6° at μ_r = 0.6."""


def tunnel_preset(grains: str) -> Case:
    """The tunnel preset with the case keys of one of ``GRAIN_MODELS``."""
    case = preset_case("tunnel")
    for key, value in GRAIN_MODELS[grains].items():
        case = set_value(case, key, value)
    return case


def tunnel_cases(settings: Settings, grains: str) -> dict[float, Case]:
    """One base case per period for one of ``GRAIN_MODELS``: the tunnel preset, two periods,
    NetCDF output only."""
    result = {}
    for period in settings.periods:
        case = set_value(tunnel_preset(grains), "domain.length", settings.length)
        case = set_value(case, "forcing.period", period)
        case = set_value(case, "coupling.fluid_every", settings.fluid_every)
        case = set_value(case, "time.end_time", 2 * period)
        case = set_value(case, "output.interval", period / settings.snapshots_per_period)
        case = set_value(case, "output.formats", ["netcdf"])
        case = set_value(case, "output.checkpoint.interval", 2 * period)
        result[period] = case
    return result


def case_a(settings: Settings) -> Case:
    case = preset_case("oda1995-a")
    case = set_value(case, "domain.length", settings.case_a_length)
    case = set_value(case, "coupling.fluid_every", settings.fluid_every)
    period = case.waves.period
    case = set_value(case, "time.end_time", 2 * period)
    case = set_value(case, "output.interval", period / settings.snapshots_per_period)
    case = set_value(case, "output.formats", ["netcdf"])
    return set_value(case, "output.checkpoint.interval", 2 * period)


def flume_cases(settings: Settings) -> dict[int, Case]:
    """Frey's flume for each of ``settings.flume_experiments``: the experiment's preset, the settings'
    length and time, NetCDF output only."""
    return {experiment: flume_case(settings, experiment) for experiment in settings.flume_experiments}


def flume_case(settings: Settings, experiment: int = 6) -> Case:
    case = preset_case(frey_preset_name(experiment))
    case = set_value(case, "domain.length", settings.flume_length)
    case = set_value(case, "time.end_time", settings.flume_time)
    case = set_value(case, "output.formats", ["netcdf"])
    return set_value(case, "output.checkpoint.interval", settings.flume_time)


def free_stream_for_shields(theta: float, period: float, case: Case) -> float:
    """U₁ [m/s] whose Shields number (Swart's f_w, ½ f_w U₁²) is ``theta``, by bisection (θ rises
    with U₁)."""
    low, high = 1.0e-3, 10.0
    for _ in range(80):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if swart_shields(case, middle, period) < theta else (low, middle)
    return round(0.5 * (low + high), 4)


def sheet_flow_cases(settings: Settings) -> dict[str, tuple[Case, dict[float, Case]]]:
    """Per grain model of ``settings.grains``: the sheet-flow bed's case and one run per
    θ_max, the tunnel preset over a bed ``sheet_layers`` deep, two periods, 64 snapshots a period."""
    return {grains: _sheet_flow_cases(settings, grains) for grains in settings.grains}


def _sheet_flow_cases(settings: Settings, grains: str) -> tuple[Case, dict[float, Case]]:
    base = tunnel_preset(grains)
    period = settings.sheet_period
    base = set_value(base, "domain.length", settings.sheet_length)
    if settings.sheet_width is not None:
        base = set_value(set_value(base, "domain.width", settings.sheet_width), "bed.roughness", "random")
    base = set_value(base, "grains.layers", settings.sheet_layers)
    # room to place the grains loosely before they settle (a 3D box holds fewer a level)
    base = set_value(base, "domain.height", max(0.1, (0.5 if settings.sheet_width is not None else 0.3) * settings.sheet_layers / 40.0))
    base = set_value(base, "forcing.period", period)
    base = set_value(base, "coupling.fluid_every", settings.fluid_every)
    base = set_value(base, "time.end_time", 2 * period)
    base = set_value(base, "output.interval", period / 64)
    base = set_value(base, "output.formats", ["netcdf"])
    base = set_value(base, "output.checkpoint.interval", 2 * period)
    runs = {theta: set_value(base, "forcing.velocity_amplitude", free_stream_for_shields(theta, period, base)) for theta in settings.sheet_shields}
    return base, runs


def shared_bed(case: Case, path: Path) -> Path:
    """The bed file at ``path`` that every variant of ``case`` starts from (made once)."""
    case.bed.file = str(path)
    if not path.exists():
        make_bed(case, path)
    return path
