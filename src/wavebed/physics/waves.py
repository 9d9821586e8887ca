"""Linear (small-amplitude) wave theory: dispersion and the quantities derived from it.

Pure functions of SI quantities. The dispersion relation ω² = g k tanh(k h) (Airy 1845; e.g. Dean &
Dalrymple 1991, eq. 4.28) is solved for k by Newton's method from Guo's (2002) explicit
approximation, which is within 0.75 % everywhere, so a few iterations reach round-off for any kh.
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY = 9.81


def wavenumber(depth: float, period: float, gravity: float = GRAVITY) -> float:
    """k [1/m] solving ω² = g k tanh(k h), ω = 2π/T, for depth h [m] and period T [s]."""
    if depth <= 0 or period <= 0:
        raise ValueError(f"depth and period must be positive, got h = {depth} m, T = {period} s")
    omega = 2.0 * math.pi / period
    x = omega * omega * depth / gravity  # deep-water k0 h
    # Guo (2002), Coastal Engineering 47, 217–221
    kh = x * (1.0 - math.exp(-(x**1.25))) ** (-0.4)
    for _ in range(50):
        t = math.tanh(kh)
        residual = kh * t - x
        slope = t + kh * (1.0 - t * t)
        step = residual / slope
        kh -= step
        if abs(step) < 1e-15 * kh:
            break
    return kh / depth


def wavelength(depth: float, period: float, gravity: float = GRAVITY) -> float:
    """L = 2π/k [m] from linear dispersion."""
    return 2.0 * math.pi / wavenumber(depth, period, gravity)


def wave_height(steepness: float, depth: float, period: float, gravity: float = GRAVITY) -> float:
    """H = (H/L) · L [m]."""
    return steepness * wavelength(depth, period, gravity)


def near_bed_velocity_amplitude(height: float, depth: float, period: float, gravity: float = GRAVITY) -> float:
    """û_b = π H / (T sinh k h) [m/s], the orbital velocity amplitude just above the bed."""
    k = wavenumber(depth, period, gravity)
    return math.pi * height / (period * math.sinh(k * depth))


MCCOWAN_BREAKING_RATIO = 0.78


def breaking_warning(height: float, depth: float) -> str | None:
    """A warning when H/h exceeds McCowan's (1894) solitary-wave limit 0.78, else None."""
    ratio = height / depth
    if ratio > MCCOWAN_BREAKING_RATIO:
        return (
            f"H/h = {ratio:.2f} exceeds McCowan's breaking limit {MCCOWAN_BREAKING_RATIO}: real waves "
            "of this height break; linear theory is applied anyway (as in the source paper)"
        )
    return None


def surface_elevation(x, t, height: float, depth: float, period: float, gravity: float = GRAVITY):
    """η = (H/2) cos(kx − ωt) [m]: a crest passes x = 0 at t = 0 (the paper's phase)."""
    k = wavenumber(depth, period, gravity)
    return 0.5 * height * np.cos(k * np.asarray(x) - 2.0 * math.pi * np.asarray(t) / period)


def orbital_velocity(x, z_above_bed, t, height: float, depth: float, period: float, gravity: float = GRAVITY):
    """(u, w) [m/s] of linear theory at height z_above_bed = z′ + h above the bed (MODEL.md §2):
    u = (πH/T) cosh(k(z′+h))/sinh(kh) cos(kx − ωt), w = (πH/T) sinh(k(z′+h))/sinh(kh) sin(kx − ωt)."""
    k = wavenumber(depth, period, gravity)
    amplitude = math.pi * height / (period * math.sinh(k * depth))
    phase = k * np.asarray(x) - 2.0 * math.pi * np.asarray(t) / period
    s = k * np.asarray(z_above_bed)
    return amplitude * np.cosh(s) * np.cos(phase), amplitude * np.sinh(s) * np.sin(phase)


def dynamic_pressure(x, z_above_bed, t, height: float, depth: float, period: float, gravity: float = GRAVITY, density: float = 1000.0):
    """p_d = ρ g (H/2) cosh(k(z′+h))/cosh(kh) cos(kx − ωt) [Pa], on top of the hydrostatic part."""
    k = wavenumber(depth, period, gravity)
    phase = k * np.asarray(x) - 2.0 * math.pi * np.asarray(t) / period
    return density * gravity * 0.5 * height * np.cosh(k * np.asarray(z_above_bed)) / math.cosh(k * depth) * np.cos(phase)


def group_velocity(depth: float, period: float, gravity: float = GRAVITY) -> float:
    """c_g = (c/2)(1 + 2kh/sinh 2kh) [m/s]."""
    k = wavenumber(depth, period, gravity)
    c = 2.0 * math.pi / (period * k)
    kh = k * depth
    return 0.5 * c * (1.0 + (2.0 * kh / math.sinh(2.0 * kh) if kh < 350 else 0.0))


def shoaling_coefficient(depth: float, period: float, gravity: float = GRAVITY) -> float:
    """K_s = H/H₀ = √(c_g0/c_g) from energy-flux conservation, c_g0 = gT/4π (deep water)."""
    return math.sqrt(gravity * period / (4.0 * math.pi) / group_velocity(depth, period, gravity))
