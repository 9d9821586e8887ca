"""What drives a case's fluid, and the near-bed free stream every study and report reads."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

from wavebed.fluid.in_bed import LinearWave
from wavebed.physics import thresholds, waves
from wavebed.physics.forcing import Forcing, forcing_kinds, stokes_waves

if TYPE_CHECKING:
    from wavebed.config import Case, FluidConfig, WavesConfig


class WaveBreakingWarning(UserWarning):
    """The imposed wave is higher than a real one could be at this depth."""


def linear_wave(waves_section: WavesConfig, fluid: FluidConfig, bed_level: float) -> LinearWave:
    """The [waves] section's wave, its bed (z′ = −h) at ``bed_level``; warns past McCowan's breaking limit."""
    w = waves_section
    height = waves.wave_height(w.steepness, w.depth, w.period, fluid.gravity)
    message = waves.breaking_warning(height, w.depth)
    if message:
        warnings.warn(message, WaveBreakingWarning, stacklevel=2)
    return LinearWave(height, w.period, w.depth, bed_level, fluid.gravity, fluid.density)


def forcing_of(case: Case) -> Forcing:
    """The forcing of a forced discretisation (the water column, the extended grid): the [forcing]
    kind's, a series' file resolved against the case file's folder."""
    section = case.forcing
    if section.file is not None:
        section = section.model_copy(update={"file": str(case.resolve(section.file))})
    return forcing_kinds[section.kind].build(section, case.waves, case.fluid.gravity, case.fluid.density)


def free_stream(case: Case) -> Forcing:
    """The near-bed free stream the case's grains feel: its forcing, or in the paper's mode (the
    in-bed grid, not forced) the bed orbital velocity of the [waves] it imposes, linear theory."""
    if case.forced_fluid:
        return forcing_of(case)
    w, g = case.waves, case.fluid.gravity
    return stokes_waves(waves.wave_height(w.steepness, w.depth, w.period, g), w.period, w.depth, g, second_order=False)


def free_stream_amplitude(case: Case) -> float:
    """The largest |U∞| of the case's near-bed free stream over a period [m/s]: U₁ of a sine,
    U₁ + U₂ of second-order Stokes, the crest of a skewed wave, the largest of a measured series;
    0 for a steady current. What bed shear, Shields numbers and settling ratios are taken at."""
    return free_stream(case).peak_velocity


def free_stream_period(case: Case) -> float:
    """The period of the case's free stream [s] (a series' length; inf for a steady current)."""
    return free_stream(case).period


def settling_and_shear(case: Case, velocity: float | None = None, period: float | None = None) -> tuple[float, float]:
    """(w_s, u*) [m/s] of the case's grains: Soulsby's (1997, eq. 102) settling velocity, and the
    peak shear velocity (½ f_w)^½ U of a free stream of amplitude ``velocity`` and ``period``, by
    default the case's own, with Swart's (1974) f_w at k_s = 2.5 d; u* NaN for a current alone.
    Their ratio is Bagnold's suspension criterion."""
    if velocity is None or period is None:
        stream = free_stream(case)
        velocity, period = stream.peak_velocity, stream.period
    g, f = case.grains, case.fluid
    settling = thresholds.settling_velocity(g.diameter, g.density / f.density, f.kinematic_viscosity, f.gravity)
    if not math.isfinite(period):
        return settling, math.nan
    return settling, thresholds.peak_shear_velocity(velocity, period, g.diameter, f.kinematic_viscosity)


def swart_shields(case: Case, velocity: float | None = None, period: float | None = None) -> float:
    """θ = ½ f_w U²/((s − 1) g d) of the case's grains under a free stream of amplitude
    ``velocity`` [m/s] and ``period`` [s], by default the case's own (:func:`free_stream_amplitude`),
    with Swart's (1974) f_w at k_s = 2.5 d; NaN for a current alone. An estimate for a fixed bed:
    the water column resolves its grains' own roughness."""
    if velocity is None or period is None:
        stream = free_stream(case)
        velocity, period = stream.peak_velocity, stream.period
    if not math.isfinite(period):
        return math.nan
    g, f = case.grains, case.fluid
    return thresholds.shields_number(velocity, period, g.diameter, g.density / f.density, f.kinematic_viscosity,
                                     law="swart", convention="half", gravity=f.gravity)
