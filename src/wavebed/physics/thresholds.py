"""Threshold criteria for sediment under waves (MODEL.md §8): the paper's equation (1) with its
table 1, the Shields number (2) with named wave friction-factor laws, the Soulsby–Whitehouse
critical Shields number and the Komar–Miller threshold velocity. Pure functions, SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wavebed.physics import waves
from wavebed.registry import Registry


# --- equation (1) and table 1 -------------------------------------------------------------------


@dataclass(frozen=True)
class MotionStage:
    """One row of the paper's table 1: (H0/H) sinh(2π h_i/L) = α (H0/L0)(L0/d)^n."""

    exponent: float  # n
    coefficient: float  # α
    description: str


motion_stages: Registry[MotionStage] = Registry("motion stage")
motion_stages.register("initial")(MotionStage(1 / 4, 5.85, "initial motion: a few surface grains move"))
motion_stages.register("general")(MotionStage(1 / 3, 1.770, "general motion of the surface layer"))
motion_stages.register("surface_layer")(MotionStage(1 / 3, 0.741, "surface-layer motion"))
motion_stages.register("complete")(MotionStage(1 / 3, 0.417, "complete motion: the bed is in motion"))


def deep_water_wavelength(period: float, gravity: float = waves.GRAVITY) -> float:
    """L0 = g T²/2π [m]."""
    return gravity * period**2 / (2.0 * math.pi)


def critical_wave_height(stage: str, depth: float, period: float, diameter: float, gravity: float = waves.GRAVITY) -> float:
    """Wave height H [m] at which motion of ``stage`` starts at depth h, from equation (1):
    H0 cancels, H = L0 sinh(kh) / (α (L0/d)^n)."""
    s = motion_stages[stage]
    l0 = deep_water_wavelength(period, gravity)
    k = waves.wavenumber(depth, period, gravity)
    return l0 * math.sinh(k * depth) / (s.coefficient * (l0 / diameter) ** s.exponent)


def critical_steepness(stage: str, depth: float, period: float, diameter: float, gravity: float = waves.GRAVITY) -> float:
    """H/L at the threshold of ``stage`` (case A, initial motion: 1/42.6; MODEL.md §8)."""
    return critical_wave_height(stage, depth, period, diameter, gravity) / waves.wavelength(depth, period, gravity)


def critical_depth(stage: str, height: float, period: float, diameter: float, gravity: float = waves.GRAVITY) -> float:
    """Depth h_i [m] down to which a wave of height H (at that depth) moves the bed, from equation
    (1): the h solving sinh(k h) = H α (L0/d)^n / L0, by bisection (sinh(kh) grows with h)."""
    s = motion_stages[stage]
    l0 = deep_water_wavelength(period, gravity)
    target = height * s.coefficient * (l0 / diameter) ** s.exponent / l0

    def excess(h):
        return math.sinh(waves.wavenumber(h, period, gravity) * h) - target

    lo, hi = 1e-6, 1.0
    while excess(hi) < 0:
        hi *= 2.0
        if hi > 1e5:
            raise ValueError("no critical depth: the wave moves the bed at any depth")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


# --- equation (2): the Shields number under waves -----------------------------------------------


def orbital_amplitude(velocity_amplitude: float, period: float) -> float:
    """A = û_b T/2π [m], the near-bed orbital excursion."""
    return velocity_amplitude * period / (2.0 * math.pi)


def stokes_layer_thickness(period: float, viscosity: float) -> float:
    """δ = √(2ν/ω) = √(νT/π) [m], the length over which a laminar oscillatory boundary layer's
    velocity defect decays by e (Stokes 1851; Schlichting, Boundary-Layer Theory, §5.3)."""
    return math.sqrt(viscosity * period / math.pi)


friction_factors: Registry[object] = Registry("wave friction-factor law")


@friction_factors.register("laminar")
def laminar_friction_factor(velocity_amplitude, period, diameter, viscosity):
    """f_w = 2/√Re_w, Re_w = û_b A/ν (Jonsson 1966, laminar; the paper's choice)."""
    return 2.0 / math.sqrt(velocity_amplitude * orbital_amplitude(velocity_amplitude, period) / viscosity)


@friction_factors.register("swart")
def swart_friction_factor(velocity_amplitude, period, diameter, viscosity):
    """f_w = exp(5.213 (k_s/A)^0.194 − 5.977), at most 0.3, k_s = 2.5 d (Swart 1974)."""
    relative = 2.5 * diameter / orbital_amplitude(velocity_amplitude, period)
    return min(0.3, math.exp(5.213 * relative**0.194 - 5.977))


@friction_factors.register("soulsby")
def soulsby_friction_factor(velocity_amplitude, period, diameter, viscosity):
    """f_w = 1.39 (A/z0)^−0.52, z0 = k_s/30 = d/12 (Soulsby 1997, Dynamics of Marine Sands, eq. 62a)."""
    return 1.39 * (orbital_amplitude(velocity_amplitude, period) / (diameter / 12.0)) ** -0.52


@friction_factors.register("nielsen")
def nielsen_friction_factor(velocity_amplitude, period, diameter, viscosity):
    """f_w = exp(5.5 (k_s/A)^0.2 − 6.3), k_s = 2.5 d (Nielsen 1992, Coastal Bottom Boundary Layers)."""
    relative = 2.5 * diameter / orbital_amplitude(velocity_amplitude, period)
    return math.exp(5.5 * relative**0.2 - 6.3)


SHIELDS_CONVENTIONS = {
    "paper": 1.0,  # equation (2) as the paper writes it: τ/ρ = f_w û_b²
    "half": 0.5,  # Jonsson's definition of f_w: τ/ρ = ½ f_w û_b²
}


def shields_number(
    velocity_amplitude: float,
    period: float,
    diameter: float,
    relative_density: float,
    viscosity: float = 1.0e-6,
    law: str = "laminar",
    convention: str = "paper",
    gravity: float = waves.GRAVITY,
) -> float:
    """Ψ_m = c f_w û_b² / ((s − 1) g d) (equation (2)), c = 1 in the paper's convention, ½ in
    Jonsson's. Case A at H/L = 1/60 with the laminar f_w gives 0.0175 (the paper's 0.017)."""
    if convention not in SHIELDS_CONVENTIONS:
        raise KeyError(f"unknown Shields convention {convention!r}; known: {', '.join(SHIELDS_CONVENTIONS)}")
    f_w = friction_factors[law](velocity_amplitude, period, diameter, viscosity)
    return SHIELDS_CONVENTIONS[convention] * f_w * velocity_amplitude**2 / ((relative_density - 1.0) * gravity * diameter)


def dimensionless_grain_size(diameter: float, relative_density: float, viscosity: float = 1.0e-6, gravity: float = waves.GRAVITY) -> float:
    """D* = d ((s − 1) g / ν²)^(1/3)."""
    return diameter * ((relative_density - 1.0) * gravity / viscosity**2) ** (1.0 / 3.0)


def soulsby_whitehouse_critical_shields(diameter: float, relative_density: float, viscosity: float = 1.0e-6, gravity: float = waves.GRAVITY) -> float:
    """θ_cr = 0.30/(1 + 1.2 D*) + 0.055 (1 − exp(−0.020 D*)) (Soulsby & Whitehouse 1997; Soulsby
    1997, eq. 77), in Jonsson's convention (τ = ½ ρ f_w û²)."""
    d_star = dimensionless_grain_size(diameter, relative_density, viscosity, gravity)
    return 0.30 / (1.0 + 1.2 * d_star) + 0.055 * (1.0 - math.exp(-0.020 * d_star))


def komar_miller_threshold_velocity(diameter: float, period: float, relative_density: float, gravity: float = waves.GRAVITY) -> float:
    """Near-bed orbital velocity amplitude û_t [m/s] at the threshold of motion (Komar & Miller
    1973, J. Sed. Petrol. 43, 1101): ρ û_t²/((ρ_s − ρ) g d) = 0.21 (d0/d)^½ for d < 0.5 mm and
    0.46 π (d0/d)^¼ above, d0 = û_t T/π the orbital diameter; solved in closed form."""
    coefficient, exponent = (0.21, 0.5) if diameter < 0.5e-3 else (0.46 * math.pi, 0.25)
    scale = (relative_density - 1.0) * gravity * diameter
    # û² = C scale (û T/(π d))^n  →  û^(2−n) = C scale (T/(π d))^n
    return (coefficient * scale * (period / (math.pi * diameter)) ** exponent) ** (1.0 / (2.0 - exponent))


def settling_velocity(diameter: float, relative_density: float, viscosity: float = 1.0e-6, gravity: float = waves.GRAVITY) -> float:
    """Settling velocity of a natural sand grain in still water, w_s = (ν/d)[(10.36² + 1.049 D*³)^½ − 10.36]
    [m/s] (Soulsby 1997, Dynamics of Marine Sands, eq. 102)."""
    d_star = dimensionless_grain_size(diameter, relative_density, viscosity, gravity)
    return viscosity / diameter * (math.sqrt(10.36**2 + 1.049 * d_star**3) - 10.36)


BAGNOLD_SUSPENSION_RATIO = 1.0
"""Grains go into suspension where w_s/u* falls below this (Bagnold 1966, USGS Prof. Paper 422-I:
turbulence then supports the grain's weight; van Rijn 1984's 'critical' criterion is similar for
coarse sand)."""


def peak_shear_velocity(velocity_amplitude: float, period: float, diameter: float, viscosity: float = 1.0e-6) -> float:
    """Peak bed shear velocity u* = (½ f_w)^½ û [m/s] under an oscillatory flow of amplitude û,
    with Swart's (1974) rough-bed friction factor (k_s = 2.5 d)."""
    return math.sqrt(0.5 * swart_friction_factor(velocity_amplitude, period, diameter, viscosity)) * velocity_amplitude
