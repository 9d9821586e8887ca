"""The flow of a run without grains (clear water, ``grains.count = 0``): its boundary layer over
the last whole period against Stokes' laminar solution, from the water column's output
(``wavebed.output.netcdf.open_fluid``).

Every value is SI; a lead is in degrees, positive when it comes first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from wavebed.analysis.runs import bed_shear_stress, run_case
from wavebed.build.forcing import free_stream_period
from wavebed.errors import WavebedError
from wavebed.physics.thresholds import laminar_friction_factor, orbital_amplitude, stokes_layer_thickness


def stokes_layer(z: np.ndarray, time: np.ndarray, amplitude: float, phase: float, omega: float, viscosity: float) -> np.ndarray:
    """Stokes' second problem (Stokes 1851; Schlichting, Boundary-Layer Theory, §5.3): laminar flow
    [m/s] at heights ``z`` [m] (columns) and ``time`` [s] (rows) over a smooth wall under the free
    stream U₁ sin(ωt + φ):

        u = U₁ [sin(ωt + φ) − e^{−z/δ} sin(ωt + φ − z/δ)],  δ = √(2ν/ω).

    ``amplitude`` U₁ [m/s], ``phase`` φ [rad], ``omega`` ω [rad/s], ``viscosity`` ν [m²/s]."""
    delta = stokes_layer_thickness(2.0 * math.pi / omega, viscosity)
    eta = np.asarray(z)[None, :] / delta
    wt = omega * np.asarray(time)[:, None] + phase
    return amplitude * (np.sin(wt) - np.exp(-eta) * np.sin(wt - eta))


def stokes_wall_shear_amplitude(amplitude: float, omega: float, density: float, viscosity: float) -> float:
    """The amplitude of Stokes' wall shear stress [Pa], τ̂ = √2 ρ ν U₁/δ (it leads the free stream
    by 45°); the friction factor 2τ̂/(ρU₁²) is then 2/√Re with Re = U₁a/ν, a = U₁/ω
    (``thresholds.laminar_friction_factor``)."""
    return math.sqrt(2.0) * density * viscosity * amplitude / stokes_layer_thickness(2.0 * math.pi / omega, viscosity)


def first_harmonic(time: np.ndarray, values: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude and phase [rad] of a sin ωt + b cos ωt = A sin(ωt + φ) fitted by least squares
    along the first axis of ``values``."""
    basis = np.stack([np.sin(omega * time), np.cos(omega * time), np.ones_like(time)], axis=1)
    (a, b, _), *_ = np.linalg.lstsq(basis, values, rcond=None)
    return np.hypot(a, b), np.arctan2(b, a)


@dataclass
class ClearWaterFlow:
    """A clear-water run's boundary layer over its last whole period."""

    period: float  # [s]
    bed_level: float  # where the bed shear is taken, the height Stokes' layer starts from [m]
    free_stream_amplitude: float  # U₁, the first harmonic at the column's top [m/s]
    free_stream_phase: float  # φ of U₁ sin(ωt + φ) [rad]
    reynolds_number: float  # U₁ a/ν, a = U₁/ω [1]
    bed_shear_amplitude: float  # first harmonic of τ at the bed level [Pa]
    bed_shear_lead: float  # its lead over the free stream [degree]
    friction_factor: float  # 2 τ̂/(ρ U₁²) [1]
    stokes_bed_shear_amplitude: float  # √2 ρ ν U₁/δ [Pa]
    stokes_friction_factor: float  # 2/√Re [1]
    stokes_profile_error: float  # RMS of u − u_Stokes over the layer and the period, over U₁ [1]
    closure: str
    density: float  # ρ [kg/m³]
    viscosity: float  # ν [m²/s]
    last_period: np.ndarray  # indices of the output's snapshots in the last period
    bed_shear: np.ndarray  # τ at those snapshots [Pa]

    @property
    def stokes_thickness(self) -> float:
        """δ = √(2ν/ω) [m]."""
        return stokes_layer_thickness(self.period, self.viscosity)


def clear_water_flow(fluid: xr.Dataset, bed_level: float = 0.0) -> ClearWaterFlow:
    """The boundary layer of a clear-water run's last whole period, beside Stokes' laminar one
    starting at ``bed_level`` [m]. The bed shear is the floor's (``floor_shear_stress``) over a
    plane floor, ``bed_level`` 0; over fixed grains the stress the flow hands down at
    ``bed_level``, their tops (:func:`wavebed.analysis.runs.bed_surface`), the rest carried by
    their drag."""
    case = run_case(fluid)
    period = free_stream_period(case)
    if not math.isfinite(period):
        raise WavebedError("a steady current has no period: the clear-water summary is of an oscillatory flow")
    time = fluid.time.values
    last = np.flatnonzero(time >= time[-1] - period + 0.5 * (time[1] - time[0])) if len(time) > 1 else np.arange(len(time))
    if len(time) < 2 or time[-1] - time[0] < period or len(last) < 8:
        raise WavebedError(f"the run holds {time[-1] - time[0]:.3g} s of output at {len(last)} snapshots in its last period; "
                           f"a clear-water summary needs a whole period ({period:g} s) of at least 8 snapshots")
    t, omega = time[last], 2.0 * math.pi / period
    rho, nu = case.fluid.density, case.fluid.kinematic_viscosity
    u = fluid.u.values[last, :, 0]
    height = fluid.z.values - bed_level
    amplitude, phase = first_harmonic(t, u[:, -1], omega)
    if bed_level > 0.0:
        tau = bed_shear_stress(fluid.isel(time=last), bed_level, rho, nu)
    else:
        tau = fluid.floor_shear_stress.values[last, 0]
    tau_amplitude, tau_phase = first_harmonic(t, tau, omega)
    lead = math.degrees((tau_phase - phase + math.pi) % (2.0 * math.pi) - math.pi)
    stokes = stokes_layer(height, t, amplitude, phase, omega, nu)
    layer = (height > 0.0) & (height < 5.0 * stokes_layer_thickness(period, nu))
    error = float(np.sqrt(np.mean((u[:, layer] - stokes[:, layer]) ** 2)) / amplitude)
    return ClearWaterFlow(
        period, bed_level, float(amplitude), float(phase), amplitude * orbital_amplitude(amplitude, period) / nu, float(tau_amplitude), lead,
        2.0 * tau_amplitude / (rho * amplitude**2), stokes_wall_shear_amplitude(amplitude, omega, rho, nu),
        laminar_friction_factor(amplitude, period, 0.0, nu), error, case.column.closure, rho, nu, last, np.asarray(tau),
    )


def describe_clear_water(flow: ClearWaterFlow) -> list[str]:
    """The summary's lines, each value with its unit and meaning."""
    return [
        f"clear water (no grains), {flow.closure!r} closure, the last period of T = {flow.period:g} s:",
        f"  free stream U1 = {flow.free_stream_amplitude:.4g} m/s (first harmonic at the column's top), Re = U1 a / nu = {flow.reynolds_number:.3g}",
        f"  bed shear stress amplitude {flow.bed_shear_amplitude:.4g} Pa, leading the free stream by {flow.bed_shear_lead:.1f} deg; "
        f"friction factor f_w = 2 tau / (rho U1^2) = {flow.friction_factor:.4g}",
        f"  Stokes' laminar layer (Stokes 1851): {flow.stokes_bed_shear_amplitude:.4g} Pa, leading by 45 deg, f_w = 2 / sqrt(Re) = "
        f"{flow.stokes_friction_factor:.4g}; the profiles differ from it by {flow.stokes_profile_error:.2%} of U1 (RMS below 5 delta)",
        "  (a laminar closure over a smooth floor should match Stokes; a turbulent one gives a thicker layer and a larger f_w)",
    ]
