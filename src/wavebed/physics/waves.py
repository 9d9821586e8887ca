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
