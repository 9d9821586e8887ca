"""What drives the water column: an oscillating free stream, waves, a current, or waves with a current.

A forcing is the free-stream velocity U∞(t) far above the bed and a steady body acceleration G.
The fluid of a horizontally uniform column is driven by the pressure gradient that accelerates
the free stream, −(1/ρ) ∂p/∂x = dU∞/dt (an oscillating water tunnel: Sleath 1984, *Sea Bed
Mechanics*, §2.4; Jensen, Sumer & Fredsøe 1989), plus G: a steady pressure gradient, G = −(1/ρ)
dp_s/dx, or gravity along a sloping bed, G = g S. A grain feels the same pressure gradient as
the force V_p ρ_f (dU∞/dt + G_p) along x (Maxey & Riley 1983; G_p the pressure-driven part of G);
a slope acts on it through gravity instead.

Free-stream laws are pure functions of the phase θ = ω t, registered by name:

* ``sine``: U∞ = U₁ sin θ;
* ``stokes2``: U∞ = U₁ sin θ − U₂ cos 2θ, the near-bed velocity of second-order Stokes waves
  (crest U₁ + U₂ at θ = π/2, trough −U₁ + U₂): velocity-skewed;
* ``skewed``: Abreu, Michallet, Silva, Sancho, van der A & Ruessink (2010), Coastal Eng. 57, 656,
  eq. 7: U∞ = U₁ f [sin θ + r sin ψ /(1 + f)] / (1 − r cos(θ + ψ)), f = √(1 − r²); ψ = 0 is
  acceleration-skewed (sawtooth-like, as in the tunnel experiments of van der A et al. 2010),
  ψ = −π/2 velocity-skewed; r = 0 is the sine.

A time series read from a CSV file (``tunnel`` with ``free_stream = "csv"``) is the fourth kind of
free stream. The device reads a forcing from a table of U∞ and dU∞/dt over one period (or over
the series), interpolated linearly at the clock's time, so that recorded launches follow it.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from wavebed.errors import CaseFileError
from wavebed.physics import waves
from wavebed.registry import Registry

@dataclass(frozen=True)
class FreeStreamLaw:
    """A registered free-stream law: ``function(θ, U₁, **parameters)`` [m/s], the [forcing] keys it
    reads, and ``check(section)``: what is wrong with them together, or None."""

    function: Callable[..., np.ndarray]
    keys: tuple[str, ...]
    check: Callable[..., str | None] | None = None

    def __call__(self, theta: np.ndarray, amplitude: float, **parameters: float) -> np.ndarray:
        return self.function(theta, amplitude, **parameters)


free_stream_laws: Registry[FreeStreamLaw] = Registry("free-stream law")

SERIES_KEYS = ("file", "repeat")
"""The [forcing] keys of a measured series (free_stream = "csv")."""

TABLE_POINTS_PER_PERIOD = 4096
"""Linear interpolation of a sine over 4096 points per period is exact to (2π/4096)²/8 ≈ 3e-7."""


def sine(theta: np.ndarray, amplitude: float, **_: float) -> np.ndarray:
    """U∞ = U₁ sin θ [m/s]."""
    return amplitude * np.sin(theta)


def stokes2(theta: np.ndarray, amplitude: float, second_harmonic: float = 0.0, **_: float) -> np.ndarray:
    """U∞ = U₁ sin θ − U₂ cos 2θ [m/s]: second-order Stokes near-bed velocity with its crest at
    θ = π/2 (Dean & Dalrymple 1991, *Water Wave Mechanics*, eq. 11.31 at z = −h)."""
    return amplitude * np.sin(theta) - second_harmonic * np.cos(2.0 * theta)


def _one_crest(section) -> str | None:
    """Above U₂ = U₁/4 the second harmonic makes a second crest each period."""
    if section.second_harmonic > 0.25 * section.velocity_amplitude:
        return (f"forcing.second_harmonic = {section.second_harmonic:g} m/s is above a quarter of forcing.velocity_amplitude = {section.velocity_amplitude:g} m/s: "
                f"U1 sin wt - U2 cos 2wt then has a second crest each period, no longer a Stokes wave; allowed: at most {0.25 * section.velocity_amplitude:.4g} m/s")
    return None


def skewed(theta: np.ndarray, amplitude: float, skewness: float = 0.0, skewness_phase: float = 0.0, **_: float) -> np.ndarray:
    """Abreu et al. (2010), eq. 7: U∞ = U₁ f [sin θ + r sin ψ/(1 + f)]/(1 − r cos(θ + ψ)),
    f = √(1 − r²), 0 ≤ r < 1 [m/s]."""
    r, psi = skewness, skewness_phase
    f = math.sqrt(1.0 - r * r)
    return amplitude * f * (np.sin(theta) + r * math.sin(psi) / (1.0 + f)) / (1.0 - r * np.cos(theta + psi))


free_stream_laws.register("sine")(FreeStreamLaw(sine, ("velocity_amplitude", "period")))
free_stream_laws.register("stokes2")(FreeStreamLaw(stokes2, ("velocity_amplitude", "period", "second_harmonic"), _one_crest))
free_stream_laws.register("skewed")(FreeStreamLaw(skewed, ("velocity_amplitude", "period", "skewness", "skewness_phase")))


def _derivative(function, t: np.ndarray, step: float) -> np.ndarray:
    """dU/dt by the fourth-order central difference (exact to ~(ω step)⁴)."""
    return (8.0 * (function(t + step) - function(t - step)) - (function(t + 2 * step) - function(t - 2 * step))) / (12.0 * step)


@dataclass(frozen=True)
class Forcing:
    """A forcing as the device reads it: U∞ and dU∞/dt tabulated at ``table_step`` from t = 0,
    repeated with the table's length when ``periodic``; the steady acceleration G [m/s²] of a
    current, split into its pressure-driven part and the bed slope S (G = G_p + g S)."""

    period: float  # the oscillation's period (or the series' length) [s]; math.inf for a steady current
    free_stream: np.ndarray  # U∞ at t = k·table_step [m/s]
    acceleration: np.ndarray  # dU∞/dt at the same times [m/s²]
    table_step: float
    periodic: bool = True
    pressure_acceleration: float = 0.0  # G_p = −(1/ρ) dp_s/dx [m/s²]
    bed_slope: float = 0.0  # S = sin(bed angle); gravity along x is g S
    description: str = ""
    velocity_amplitude: float = 0.0  # U₁, for the orbital excursion and Shields numbers
    wavelength: float = math.inf  # L of a progressive wave [m]: the free stream at x is U∞(t − x T/L); inf in a tunnel

    @property
    def peak_velocity(self) -> float:
        """The largest |U∞| of the table [m/s] (over a period, or over a series)."""
        return float(np.max(np.abs(self.free_stream)))

    def steady_acceleration(self, gravity: float) -> float:
        """G = G_p + g S [m/s²]: the body acceleration of the fluid that drives the current."""
        return self.pressure_acceleration + gravity * self.bed_slope

    def _index(self, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        position = np.asarray(time, dtype=np.float64) / self.table_step
        n = self.free_stream.shape[0]
        if self.periodic:
            position = np.mod(position, n - 1)
        else:
            position = np.clip(position, 0.0, n - 1)
        i = np.minimum(np.floor(position).astype(np.int64), n - 2)
        return i, position - i

    def free_stream_at(self, time) -> np.ndarray:
        """U∞(t) [m/s] as the device interpolates it."""
        i, s = self._index(time)
        return (1.0 - s) * self.free_stream[i] + s * self.free_stream[i + 1]

    def acceleration_at(self, time) -> np.ndarray:
        """dU∞/dt [m/s²] as the device interpolates it."""
        i, s = self._index(time)
        return (1.0 - s) * self.acceleration[i] + s * self.acceleration[i + 1]


def oscillation(
    law: str, period: float, amplitude: float, *, description: str = "", **parameters: float
) -> Forcing:
    """Tabulate a registered free-stream law over one period."""
    function = free_stream_laws[law]
    omega = 2.0 * math.pi / period

    def velocity(t):
        return function(omega * t, amplitude, **parameters)

    n = TABLE_POINTS_PER_PERIOD
    step = period / n
    t = np.arange(n + 1) * step
    return Forcing(
        period=period, free_stream=velocity(t), acceleration=_derivative(velocity, t, step * 1e-2),
        table_step=step, description=description, velocity_amplitude=amplitude,
    )


def steady() -> Forcing:
    """No oscillation (a current alone)."""
    return Forcing(math.inf, np.zeros(2), np.zeros(2), 1.0, description="steady current")


def with_current(forcing: Forcing, *, pressure_gradient: float = 0.0, bed_slope: float = 0.0, density: float = 1000.0) -> Forcing:
    """The forcing with a steady current added: a pressure gradient dp_s/dx [Pa/m] (G_p =
    −(dp_s/dx)/ρ) and/or a bed slope S."""
    return replace(forcing, pressure_acceleration=-pressure_gradient / density, bed_slope=bed_slope)


class ForcingFileError(CaseFileError):
    """A free-stream time series that cannot be used; the message names the key, the file and what is allowed."""


SERIES_HEADER = ("time_s", "velocity_m_s")
"""The header of a free-stream CSV: its columns by name, so that a file in other units or order is refused."""

MAX_SERIES_SPEED = 10.0
"""|U∞| a tunnel series may reach [m/s] (the bound of forcing.velocity_amplitude)."""

MAX_TABLE_POINTS = 10_000_000
"""Points of the uniform table a series is resampled to (two float64 arrays: 160 MB at most)."""


def read_series(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """A CSV of two columns named ``time_s`` and ``velocity_m_s`` (the header line), comma
    separated: times from 0, strictly rising; |U∞| <= :data:`MAX_SERIES_SPEED`."""
    path = Path(path)
    where = f"forcing.file = {str(path)!r}"
    allowed = f"a header line '{','.join(SERIES_HEADER)}', then at least 3 rows of two numbers separated by a comma"
    if path.is_dir():
        raise ForcingFileError(f"{where}: is a folder; allowed: a CSV file ({allowed})")
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            # (line in the file, row): blank lines are skipped, but a message names the file's line
            numbered = [(reader.line_num, row) for row in reader if any(cell.strip() for cell in row)]
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
        raise ForcingFileError(f"{where}: cannot read the free-stream series ({reason})") from None
    lines = [line for line, _ in numbered]
    rows = [row for _, row in numbered]
    if not rows:
        raise ForcingFileError(f"{where}: is empty; allowed: {allowed}")
    header = tuple(cell.strip().lower() for cell in rows[0])
    if len(header) == 1 and ";" in rows[0][0]:
        raise ForcingFileError(f"{where}: its columns are separated by ';'; allowed: {allowed}")
    if header != SERIES_HEADER:
        raise ForcingFileError(f"{where}: header {','.join(rows[0])!r}; allowed: {allowed} (seconds and m/s, in that order)")
    if len(rows) < 4:
        raise ForcingFileError(f"{where}: holds {len(rows) - 1} row{'' if len(rows) == 2 else 's'} of data; allowed: {allowed}")
    for number, row in zip(lines[1:], rows[1:]):
        if len(row) != 2:
            raise ForcingFileError(f"{where}: line {number} has {len(row)} columns ({','.join(row)!r}); allowed: {allowed}")
        for cell in row:
            try:
                value = float(cell)
            except ValueError:
                raise ForcingFileError(f"{where}: line {number}: {cell.strip()!r} is not a number; allowed: {allowed}") from None
            if not math.isfinite(value):
                raise ForcingFileError(f"{where}: line {number}: {cell.strip()!r} is not a finite number; allowed: finite times and velocities")
    data = np.array([[float(v) for v in row] for row in rows[1:]], dtype=np.float64)
    time, velocity = data[:, 0], data[:, 1]
    if time[0] != 0.0:
        raise ForcingFileError(f"{where}: its times start at {time[0]:g} s; allowed: times from 0, rising strictly")
    falling = np.flatnonzero(np.diff(time) <= 0.0)
    if falling.size:
        line = lines[int(falling[0]) + 2]
        raise ForcingFileError(f"{where}: line {line}: time {time[falling[0] + 1]:g} s does not rise from {time[falling[0]]:g} s; allowed: times rising strictly")
    fastest = int(np.argmax(np.abs(velocity)))
    if abs(velocity[fastest]) > MAX_SERIES_SPEED:
        raise ForcingFileError(f"{where}: line {lines[fastest + 1]}: velocity {velocity[fastest]:g} m/s; allowed: |U| <= {MAX_SERIES_SPEED:g} m/s, as forcing.velocity_amplitude")
    points = time[-1] / float(np.min(np.diff(time)))
    if points > MAX_TABLE_POINTS:
        raise ForcingFileError(f"{where}: its shortest time step {np.min(np.diff(time)):.3g} s over {time[-1]:g} s makes a table of {points:.3g} points "
                               f"({16 * points / 1e9:.3g} GB); allowed: at most {MAX_TABLE_POINTS:.0e} (resample the series evenly)")
    return time, velocity


def series(path: str | Path, *, repeat: bool) -> Forcing:
    """A measured free stream: resampled to a uniform table (linear), dU/dt by second-order
    differences of the resampled series; repeated with its length when ``repeat``."""
    time, velocity = read_series(path)
    step = float(np.min(np.diff(time)))
    n = int(math.ceil(time[-1] / step))
    step = time[-1] / n
    t = np.arange(n + 1) * step
    u = np.interp(t, time, velocity)
    if repeat:
        # periodic differences, so that the table wraps without a kink at its end
        du = (np.roll(u[:-1], -1) - np.roll(u[:-1], 1)) / (2.0 * step)
        acceleration = np.append(du, du[0])
    else:
        acceleration = np.gradient(u, step)
    amplitude = 0.5 * float(u.max() - u.min())
    return Forcing(
        period=float(time[-1]), free_stream=u, acceleration=acceleration, table_step=step,
        periodic=repeat, description=f"free stream from {Path(path).name}", velocity_amplitude=amplitude,
    )


def stokes_waves(height: float, period: float, depth: float, gravity: float, *, second_order: bool) -> Forcing:
    """The near-bed free stream under waves of height H and period T over depth h, where the crest
    passes at ωt = π/2: U∞ = U₁ sin ωt (− U₂ cos 2ωt for second order), U₁ = πH/(T sinh kh)."""
    k = waves.wavenumber(depth, period, gravity)
    u1 = waves.near_bed_velocity_amplitude(height, depth, period, gravity)
    omega = 2.0 * math.pi / period
    # second-order Stokes at z = −h: (3/16) H² ω k / sinh⁴ kh (Dean & Dalrymple 1991, eq. 11.31)
    u2 = 3.0 / 16.0 * height**2 * omega * k / math.sinh(k * depth) ** 4 if second_order else 0.0
    law = "stokes2" if second_order else "sine"
    return oscillation(
        law, period, u1, second_harmonic=u2,
        description=f"{'second-order Stokes' if second_order else 'linear'} waves H = {height:g} m, T = {period:g} s, h = {depth:g} m",
    )


@dataclass(frozen=True)
class ForcingKind:
    """How one kind of forcing is built from a case's [forcing] keys (and its [waves] for waves).

    ``keys``: the [forcing] keys it reads (setting any other one is an error); ``reads_waves``:
    it is the near-bed flow of the [waves] section (a progressive wave, below a free surface at
    waves.depth); ``check(section)``: what is wrong with its keys together, or None."""

    build: Callable[..., Forcing]  # build(forcing_section, waves_section, gravity, density) -> Forcing
    keys: tuple[str, ...]
    description: str
    reads_waves: bool = False
    check: Callable[..., str | None] | None = None  # check(forcing_section, dt) -> str | None


forcing_kinds: Registry[ForcingKind] = Registry("forcing")

CURRENT_KEYS = ("pressure_gradient", "bed_slope")


def _add_current(forcing: Forcing, section, density: float) -> Forcing:
    return with_current(forcing, pressure_gradient=section.pressure_gradient, bed_slope=section.bed_slope, density=density)


def _tunnel(section, waves_section, gravity: float, density: float) -> Forcing:
    if section.free_stream == "csv":
        forcing = series(section.file, repeat=section.repeat)
    else:
        forcing = oscillation(
            section.free_stream, section.period, section.velocity_amplitude,
            second_harmonic=section.second_harmonic, skewness=section.skewness, skewness_phase=section.skewness_phase,
            description=f"oscillating tunnel, {section.free_stream} free stream U1 = {section.velocity_amplitude:g} m/s, T = {section.period:g} s",
        )
    return _add_current(forcing, section, density)


def _waves(section, waves_section, gravity: float, density: float) -> Forcing:
    w = waves_section
    height = waves.wave_height(w.steepness, w.depth, w.period, gravity)
    forcing = stokes_waves(height, w.period, w.depth, gravity, second_order=w.theory == "stokes2")
    forcing = replace(forcing, wavelength=2.0 * math.pi / waves.wavenumber(w.depth, w.period, gravity))
    return _add_current(forcing, section, density)


def _current(section, waves_section, gravity: float, density: float) -> Forcing:
    return _add_current(steady(), section, density)


def _check_tunnel(section, dt: float) -> str | None:
    """A period the time step resolves, and what the free-stream law asks of its keys."""
    if section.free_stream == "csv":
        return None
    if section.period < 100.0 * dt:
        return f"forcing.period = {section.period:g} s is under 100 time steps of time.dt = {dt:g} s; allowed: at least {100.0 * dt:g} s"
    check = free_stream_laws[section.free_stream].check
    return check(section) if check is not None else None


forcing_kinds.register("tunnel")(ForcingKind(
    _tunnel,
    ("free_stream", "velocity_amplitude", "period", "second_harmonic", "skewness", "skewness_phase", "file", "repeat") + CURRENT_KEYS,
    "an oscillating water tunnel: the free stream of a registered law or a CSV series",
    check=_check_tunnel,
))
forcing_kinds.register("waves")(ForcingKind(
    _waves, CURRENT_KEYS, "the near-bed orbital velocity of the [waves] section (linear or second-order Stokes)", reads_waves=True,
))
forcing_kinds.register("current")(ForcingKind(_current, CURRENT_KEYS, "a steady current alone"))
