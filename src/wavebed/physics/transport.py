"""Practical transport formulas of oscillatory sheet flow and bedload, registered by name, each
giving the net transport of one period of a free stream; and the sheet-layer thickness of the
tunnel experiments.

Every formula answers :meth:`PracticalFormula.net_transport` for a :class:`WaveCycle` (one period
of the free stream u(t), sampled) and a :class:`Sand`, with the crest and trough half cycles'
contributions to the period's mean rate (:class:`NetTransport`).

The **quasi-steady** formulas give the dimensionless rate Φ(t) = q_s(t)/√((s − 1) g d³) from the
instantaneous Shields number θ(t) = ½ f_w u(t)|u(t)|/((s − 1) g d), with the wave friction factor
f_w of Swart (1974), f_w = exp(5.213 (k_s/A)^0.194 − 5.977), A = U₁T/2π, and average it over the
period:

* ``ribberink1998``: Φ = m (|θ′| − θ_c)^n sign(u), m = 11, n = 1.65 (Ribberink 1998, Coastal Eng.
  34, 59, eq. 14; fitted to tunnel sheet-flow data, d = 0.13–0.97 mm), θ′ with the grain
  roughness k_s = d, θ_c of Soulsby & Whitehouse;
* ``nielsen1992``: Φ = 12 (|θ′| − 0.05) √|θ′| sign(u) (Nielsen 1992, *Coastal Bottom Boundary
  Layers and Sediment Transport*, eq. 2.3.7), θ′ with k_s = 2.5 d;
* ``meyer_peter_muller``: Φ = 8 (|θ| − 0.047)^{3/2} sign(u), the steady-flow law of Meyer-Peter &
  Müller (1948) applied quasi-steadily, θ with k_s = 2.5 d.

Below its threshold a formula gives 0.

The **half-cycle** formula ``santoss2013`` (van der A, Ribberink, van der Werf, O'Donoghue,
Buijsrogge & Kranenburg 2013, Coastal Eng. 76, 26; fitted to 226 tunnel and flume conditions) takes
one Shields number for each half cycle, from its own friction factor, which grows with the
half cycle's acceleration (eqs. 10–21), and carries over the sand still aloft at the flow reversal
to the next half cycle (phase lag, eqs. 23–28), over ripples or a flat bed (Appendix B). See
:func:`santoss_net_transport`.

Units: q_s [m²/s] (volume of grains per unit width), θ and Φ dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from wavebed.physics import waves
from wavebed.physics.thresholds import orbital_amplitude, settling_velocity, soulsby_whitehouse_critical_shields
from wavebed.registry import Registry


def swart_friction_factor(amplitude: float, roughness: float) -> float:
    """f_w = exp(5.213 (k_s/A)^0.194 − 5.977), at most 0.3 (Swart 1974); A the orbital excursion [m]."""
    return min(0.3, math.exp(5.213 * (roughness / amplitude) ** 0.194 - 5.977))


def instantaneous_shields(velocity: np.ndarray, velocity_amplitude: float, period: float, diameter: float, relative_density: float,
                          roughness: float, gravity: float = waves.GRAVITY) -> np.ndarray:
    """θ(t) = ½ f_w u|u| / ((s − 1) g d), f_w of Swart at k_s = ``roughness`` (signed)."""
    f_w = swart_friction_factor(orbital_amplitude(velocity_amplitude, period), roughness)
    velocity = np.asarray(velocity, dtype=np.float64)
    return 0.5 * f_w * velocity * np.abs(velocity) / ((relative_density - 1.0) * gravity * diameter)


@dataclass(frozen=True)
class Sand:
    """The sand of a formula: d50 and d90 [m], s = ρ_s/ρ, ν [m²/s], g [m/s²]."""

    diameter: float
    relative_density: float
    viscosity: float = 1.0e-6
    gravity: float = waves.GRAVITY
    d90: float | None = None

    @property
    def coarse_diameter(self) -> float:
        """d90 [m]; where not given, that of a well-sorted sand, 1.25 d50 (van der A et al. 2013 took 1.2–1.4 d50 from their sands' curves)."""
        return self.d90 if self.d90 is not None else 1.25 * self.diameter

    @property
    def scale(self) -> float:
        """√((s − 1) g d³) [m²/s], the rate Φ is made dimensionless by."""
        return math.sqrt((self.relative_density - 1.0) * self.gravity * self.diameter**3)

    def shields(self, velocity_squared, friction_factor):
        """θ = ½ f u²/((s − 1) g d)."""
        return 0.5 * friction_factor * velocity_squared / ((self.relative_density - 1.0) * self.gravity * self.diameter)


@dataclass(frozen=True)
class WaveCycle:
    """One period T [s] of a free stream u(t) [m/s], sampled at ``times`` (uniformly, from the
    period's start), that crosses zero upwards once and downwards once; and the speed c_w [m/s] of
    the surface wave that carries it (∞ in a tunnel)."""

    times: np.ndarray
    velocity: np.ndarray
    period: float
    wave_speed: float = math.inf

    @classmethod
    def of(cls, free_stream, period: float, samples: int = 4096, wave_speed: float = math.inf) -> "WaveCycle":
        """The cycle of a free stream given as a function of time, sampled ``samples`` times."""
        times = np.arange(samples) * period / samples
        return cls(times, np.asarray(free_stream(times), dtype=np.float64), period, wave_speed)

    @property
    def step(self) -> float:
        return self.period / len(self.times)

    def _crossings(self) -> tuple[float, float]:
        """Times of the upward and the downward zero crossing [s], interpolated between samples."""
        u = self.velocity
        following = np.roll(u, -1)
        found = {}
        for name, where in (("up", (u <= 0.0) & (following > 0.0)), ("down", (u > 0.0) & (following <= 0.0))):
            index = np.flatnonzero(where)
            if len(index) != 1:
                raise ValueError(f"the free stream crosses zero {'upwards' if name == 'up' else 'downwards'} {len(index)} times a period; "
                                 "a half-cycle formula needs one crest and one trough")
            i = int(index[0])
            found[name] = self.times[i] + self.step * u[i] / (u[i] - following[i])
        return found["up"], found["down"]

    def timings(self) -> dict[str, float]:
        """T_c, T_t (the crest's and the trough's half cycle), T_cu (from the up-crossing to the
        crest) and T_tu (from the down-crossing to the trough) [s], as van der A et al. (2013, Fig. 1)."""
        up, down = self._crossings()
        period = self.period
        crest_time, _ = self._extremum(self.velocity)
        trough_time, _ = self._extremum(-self.velocity)
        crest = (down - up) % period
        return {"crest": crest, "trough": period - crest,
                "crest_acceleration": (crest_time - up) % period, "trough_acceleration": (trough_time - down) % period}

    def _extremum(self, values: np.ndarray) -> tuple[float, float]:
        """(time [s], value) of the largest of the periodic ``values``, the parabola through the
        largest sample and its neighbours."""
        i = int(np.argmax(values))
        before, at, after = values[i - 1], values[i], values[(i + 1) % len(values)]
        curvature = before - 2.0 * at + after
        shift = 0.5 * (before - after) / curvature if curvature < 0.0 else 0.0
        return self.times[i] + shift * self.step, float(at - 0.25 * (before - after) * shift)

    @property
    def crest_velocity(self) -> float:
        """û_c = max u [m/s]."""
        return self._extremum(self.velocity)[1]

    @property
    def trough_velocity(self) -> float:
        """û_t = −min u [m/s] (positive)."""
        return self._extremum(-self.velocity)[1]

    @property
    def amplitude(self) -> float:
        """û = √(2 ⟨u²⟩) [m/s] (van der A et al. 2013, eq. 8)."""
        return float(math.sqrt(2.0 * np.mean(self.velocity**2)))


@dataclass(frozen=True)
class NetTransport:
    """The period's mean transport q_s [m²/s] and the crest and trough half cycles' parts of it
    (``crest + trough = net``); ``crest_mean`` = crest × T/T_c, the mean rate over the crest half
    cycle. ``details``: the formula's intermediate values, by name."""

    crest: float
    trough: float
    crest_duration: float
    period: float
    details: dict = field(default_factory=dict)

    @property
    def net(self) -> float:
        return self.crest + self.trough

    @property
    def crest_mean(self) -> float:
        return self.crest * self.period / self.crest_duration


class PracticalFormula(Protocol):
    description: str

    def net_transport(self, cycle: WaveCycle, sand: Sand) -> NetTransport: ...


transport_formulas: Registry[PracticalFormula] = Registry("transport formula")


def _excess(theta: np.ndarray, critical: float) -> np.ndarray:
    return np.maximum(np.abs(theta) - critical, 0.0)


def ribberink1998(theta, diameter, relative_density, viscosity, gravity):
    critical = soulsby_whitehouse_critical_shields(diameter, relative_density, viscosity, gravity)
    return 11.0 * _excess(theta, critical) ** 1.65 * np.sign(theta)


def nielsen1992(theta, diameter, relative_density, viscosity, gravity):
    return 12.0 * _excess(theta, 0.05) * np.sqrt(np.abs(theta)) * np.sign(theta)


def meyer_peter_muller(theta, diameter, relative_density, viscosity, gravity):
    return 8.0 * _excess(theta, 0.047) ** 1.5 * np.sign(theta)


@dataclass(frozen=True)
class QuasiSteady:
    """A formula of the instantaneous Shields number: ``rate(theta, diameter, s, ν, g)`` gives Φ;
    θ with k_s = ``roughness_d`` d and Swart's f_w at the cycle's U₁ = (û_c + û_t)/2."""

    rate: Callable
    roughness_d: float
    description: str

    def rates(self, velocity: np.ndarray, velocity_amplitude: float, period: float, sand: Sand) -> np.ndarray:
        """q_s(t) [m²/s] under the free stream ``velocity`` (samples of u(t)), Swart's f_w at U₁ = ``velocity_amplitude``."""
        theta = instantaneous_shields(velocity, velocity_amplitude, period, sand.diameter, sand.relative_density,
                                      self.roughness_d * sand.diameter, sand.gravity)
        return self.rate(theta, sand.diameter, sand.relative_density, sand.viscosity, sand.gravity) * sand.scale

    def net_transport(self, cycle: WaveCycle, sand: Sand) -> NetTransport:
        rate = self.rates(cycle.velocity, 0.5 * (cycle.crest_velocity + cycle.trough_velocity), cycle.period, sand)
        crest = cycle.velocity > 0.0
        samples = len(cycle.times)
        return NetTransport(float(rate[crest].sum() / samples), float(rate[~crest].sum() / samples),
                            cycle.period * float(crest.mean()), cycle.period)


transport_formulas.register("ribberink1998")(QuasiSteady(ribberink1998, 1.0, "Ribberink (1998), m = 11, n = 1.65, k_s = d"))
transport_formulas.register("nielsen1992")(QuasiSteady(nielsen1992, 2.5, "Nielsen (1992), 12 (θ − 0.05) √θ, k_s = 2.5 d"))
transport_formulas.register("meyer_peter_muller")(QuasiSteady(meyer_peter_muller, 2.5, "Meyer-Peter & Müller (1948), 8 (θ − 0.047)^1.5, k_s = 2.5 d"))


@dataclass(frozen=True)
class Santoss:
    """The SANTOSS practical formula (van der A et al. 2013) and its fitted constants: m, n of the
    sand load Ω = m (|θ| − θ_cr)^n (eq. 2; 11, 1.2), α and ξ of the phase lag (eqs. 27–28; 8.2, 1.7),
    c₁ of the half cycles' friction factors (eq. 21; 2.6), and the factor on û in the ripples'
    mobility number (Appendix B, after O'Donoghue et al. 2006; 1.27)."""

    description: str
    m: float = 11.0
    n: float = 1.2
    alpha: float = 8.2
    xi: float = 1.7
    c1: float = 2.6
    mobility_factor: float = 1.27

    def net_transport(self, cycle: WaveCycle, sand: Sand) -> NetTransport:
        return santoss_net_transport(cycle, sand, self)


def wave_friction_factor(excursion: float, roughness: float) -> float:
    """f_w = 0.00251 exp(5.21 (â/k_s)^−0.19) for â/k_s > 1.587, else 0.3 (Swart 1974 as van der A
    et al. 2013 write it, eqs. 20 and A.4)."""
    ratio = excursion / roughness
    return 0.00251 * math.exp(5.21 * ratio**-0.19) if ratio > 1.587 else 0.3


def fine_to_medium(diameter: float) -> float:
    """Where d50 lies between fine sand (0.15 mm: 0) and medium (0.20 mm: 1), clipped: the one
    interpolation van der A et al. (2013) use for μ (eq. A.2) and the sheet layer (eq. C.1)."""
    return min(max((diameter - 0.15e-3) / 0.05e-3, 0.0), 1.0)


def fine_sand_factor(diameter: float) -> float:
    """μ of the mobile-bed roughness: 6 for d50 ≤ 0.15 mm, 1 for d50 ≥ 0.20 mm, linear between
    (van der Werf's fit; van der A et al. 2013, eq. A.2)."""
    return 6.0 - 5.0 * fine_to_medium(diameter)


def ripple_dimensions(cycle: WaveCycle, sand: Sand, mobility_factor: float = 1.27) -> tuple[float, float]:
    """(η, λ) [m] of wave ripples (O'Donoghue, Doucette, van der Werf & Ribberink 2006, Coastal Eng.
    53, 997, as van der A et al. 2013, Appendix B): η = â m_η n_η (0.275 − 0.022 ψ̂^0.42),
    λ = â m_λ n_λ (1.97 − 0.44 ψ̂^0.21), ψ̂ = (1.27 û_max)²/((s − 1) g d50), with m_η = 0.55 and
    m_λ = 0.73 for d50 ≤ 0.22 mm rising linearly to 1 at 0.30 mm, and n = 1 for ψ̂ ≤ 190 falling
    as ½(1 + cos π(ψ̂ − 190)/50) to 0 at ψ̂ = 240: a flat bed in sheet flow."""
    d = sand.diameter
    excursion = cycle.amplitude * cycle.period / (2.0 * math.pi)
    mobility = (mobility_factor * max(cycle.crest_velocity, cycle.trough_velocity)) ** 2 / ((sand.relative_density - 1.0) * sand.gravity * d)
    coarse = min(max((d - 0.22e-3) / 0.08e-3, 0.0), 1.0)
    m_eta, m_lambda = 0.55 + 0.45 * coarse, 0.73 + 0.27 * coarse
    if mobility <= 190.0:
        shape = 1.0
    elif mobility < 240.0:
        shape = 0.5 * (1.0 + math.cos(math.pi * (mobility - 190.0) / 50.0))
    else:
        return 0.0, 0.0
    return (excursion * m_eta * shape * (0.275 - 0.022 * mobility**0.42),
            excursion * m_lambda * shape * (1.97 - 0.44 * mobility**0.21))


def santoss_net_transport(cycle: WaveCycle, sand: Sand, constants: Santoss) -> NetTransport:
    """The net transport of one period by van der A et al. (2013), no current:

    q_s/√((s−1)gd³) = [√|θ_c| T_c (Ω_cc + T_c/(2T_cu) Ω_tc) θ_cx/|θ_c| + √|θ_t| T_t (Ω_tt + T_t/(2T_tu) Ω_ct) θ_tx/|θ_t|]/T  (eq. 1)

    * Ω_i = m (|θ_i| − θ_cr)^n (eq. 2), θ_cr of Soulsby & Whitehouse (eq. 3);
    * θ_i = ½ f_wi ũ_i,r²/((s−1)gd), ũ_i,r = û_i/√2 (eqs. 10–17), f_wi the friction factor at
      ((2T_iu/T_i)^c₁ â)/k_s,w (eq. 21), k_s,w = max(d50, d50 [μ + 6(⟨|θ|⟩ − 1)]) + 0.4 η²/λ
      with ⟨|θ|⟩ = ¼ f_w û²/((s−1)gd) (eqs. A.3–A.5), solved together;
    * the phase lag P_c = α (1 − ξ û_c/c_w) h_c/(2(T_c − T_cu) w_s), P_t = α (1 + ξ û_t/c_w)
      h_t/(2(T_t − T_tu) w_s), with h the ripple height η over ripples and the sheet layer
      δ_s,i = d50 {25, linear, 13} θ̂_i (fine sand to 0.2 mm and above; eq. C.1, θ̂_i at û_i) on a
      flat bed (eqs. 27–28); where P > 1 the share 1 − 1/P of the half cycle's load goes with the
      next (eqs. 23–26);
    * the progressive wave's streaming, τ_wRe = ρ f_w (4/3π) û³/(2c_w), adds to θ_cx and θ_tx
      (eqs. 15 and 22); none in a tunnel (c_w = ∞).

    Left out: a current, and the surface wave's vertical orbital velocity in the settling velocity
    (van der A et al.'s w_s is the still-water one here, Soulsby 1997)."""
    timings = cycle.timings()
    t_c, t_t, t_cu, t_tu = timings["crest"], timings["trough"], timings["crest_acceleration"], timings["trough_acceleration"]
    d, s, g = sand.diameter, sand.relative_density, sand.gravity
    critical = soulsby_whitehouse_critical_shields(d, s, sand.viscosity, g)
    u_hat, u_c, u_t = cycle.amplitude, cycle.crest_velocity, cycle.trough_velocity
    excursion = u_hat * cycle.period / (2.0 * math.pi)
    eta, wavelength = ripple_dimensions(cycle, sand, constants.mobility_factor)
    ripple_roughness = 0.4 * eta**2 / wavelength if eta > 0.0 else 0.0
    mu = fine_sand_factor(d)

    def roughness_residual(k_s: float) -> float:
        mean_shields = sand.shields(0.5 * u_hat**2, wave_friction_factor(excursion, k_s))
        return max(d, d * (mu + 6.0 * (mean_shields - 1.0))) + ripple_roughness - k_s

    # k_s,w grows with ⟨|θ|⟩, and ⟨|θ|⟩ with the friction k_s,w gives: the residual is ≥ 0 at the
    # least roughness and ≤ 0 at the roughness of f_w's cap, 0.3, and bisection finds the root between
    low, high = d + ripple_roughness, max(d, d * (mu + 6.0 * (sand.shields(0.5 * u_hat**2, 0.3) - 1.0))) + ripple_roughness
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if roughness_residual(middle) > 0.0 else (low, middle)
    roughness = 0.5 * (low + high)
    friction = wave_friction_factor(excursion, roughness)
    f_c = wave_friction_factor((2.0 * t_cu / t_c) ** constants.c1 * excursion, roughness)
    f_t = wave_friction_factor((2.0 * t_tu / t_t) ** constants.c1 * excursion, roughness)
    theta_c, theta_t = sand.shields(0.5 * u_c**2, f_c), sand.shields(0.5 * u_t**2, f_t)
    streaming = 0.0
    if math.isfinite(cycle.wave_speed):
        streaming = sand.shields(2.0 * (4.0 / (3.0 * math.pi)) * u_hat**3 / cycle.wave_speed, friction) / 2.0
    theta_cx, theta_tx = theta_c + streaming, -theta_t + streaming

    def load(theta: float) -> float:
        return constants.m * (theta - critical) ** constants.n if theta > critical else 0.0

    layer = (25.0 - 12.0 * fine_to_medium(d)) * d
    sheet_c, sheet_t = layer * sand.shields(u_c**2, f_c), layer * sand.shields(u_t**2, f_t)
    settling = settling_velocity(d, s, sand.viscosity, g)
    height_c, height_t = (eta, eta) if eta > 0.0 else (sheet_c, sheet_t)
    lag_c = constants.alpha * (1.0 - constants.xi * u_c / cycle.wave_speed) * height_c / (2.0 * (t_c - t_cu) * settling)
    lag_t = constants.alpha * (1.0 + constants.xi * u_t / cycle.wave_speed) * height_t / (2.0 * (t_t - t_tu) * settling)
    load_c, load_t = load(theta_c), load(theta_t)
    kept_c, carried_c = (load_c / lag_c, (1.0 - 1.0 / lag_c) * load_c) if lag_c > 1.0 else (load_c, 0.0)
    kept_t, carried_t = (load_t / lag_t, (1.0 - 1.0 / lag_t) * load_t) if lag_t > 1.0 else (load_t, 0.0)
    crest = math.sqrt(theta_c) * t_c * (kept_c + t_c / (2.0 * t_cu) * carried_t) * (theta_cx / theta_c if theta_c > 0.0 else 0.0)
    trough = math.sqrt(theta_t) * t_t * (kept_t + t_t / (2.0 * t_tu) * carried_c) * (theta_tx / theta_t if theta_t > 0.0 else 0.0)
    details = {"theta_critical": critical, "roughness": roughness, "friction_factor": friction, "friction_crest": f_c, "friction_trough": f_t,
               "theta_crest": theta_c, "theta_trough": theta_t, "ripple_height": eta, "ripple_length": wavelength,
               "sheet_layer_crest": sheet_c, "sheet_layer_trough": sheet_t, "settling_velocity": settling,
               "phase_lag_crest": lag_c, "phase_lag_trough": lag_t, "load_crest": load_c, "load_trough": load_t, **timings}
    return NetTransport(crest / cycle.period * sand.scale, trough / cycle.period * sand.scale, t_c, cycle.period, details)


transport_formulas.register("santoss2013")(Santoss("SANTOSS, van der A et al. (2013): half cycles with phase lag, ripples or a flat bed"))


def transport_rate(name: str, velocity: np.ndarray, velocity_amplitude: float, period: float, diameter: float, relative_density: float,
                   viscosity: float = 1.0e-6, gravity: float = waves.GRAVITY) -> np.ndarray:
    """q_s(t) [m²/s] of a registered quasi-steady formula under the free stream ``velocity`` (samples of u(t))."""
    formula = transport_formulas[name]
    if not isinstance(formula, QuasiSteady):
        raise ValueError(f"transport formula {name!r} has no instantaneous rate: it takes whole half cycles (net_transport)")
    return formula.rates(velocity, velocity_amplitude, period, Sand(diameter, relative_density, viscosity, gravity))


def half_cycle_means(times: np.ndarray, rate: np.ndarray, free_stream: np.ndarray) -> tuple[float, float, float]:
    """(mean rate over the half cycles of positive free stream, over those of negative, over the
    whole record) [m²/s] of a rate sampled at ``times`` (uniform samples over whole periods)."""
    rate = np.asarray(rate, dtype=np.float64)
    positive = np.asarray(free_stream) > 0.0
    return float(rate[positive].mean()), float(rate[~positive].mean()), float(rate.mean())


def sheet_layer_thickness(theta_max: float, diameter: float) -> float:
    """δ_s ≈ 13 θ_max d [m]: the sheet-flow layer at the flow maximum, from the erosion depth to
    the 8 % concentration level (Dohmen-Janssen, Hassan & Ribberink 2001, J. Geophys. Res. 106,
    27103; their fit for d ≥ 0.2 mm)."""
    return 13.0 * theta_max * diameter
