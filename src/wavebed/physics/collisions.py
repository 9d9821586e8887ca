"""Closed forms of one collision: the linear spring–dashpot's restitution and contact time, and
Hertz's elastic impact and the Hertzian dashpot's restitution. The time step is checked against
them, and the verification tests compare the kernels with them."""

from __future__ import annotations

import functools
import math

import numpy as np


# --- analytic answers for one linear spring–dashpot collision ----------------------------------


def effective_mass(mass_a: float, mass_b: float = math.inf) -> float:
    """m_eff = m_a m_b / (m_a + m_b) [kg]; a fixed body or a wall has m_b = ∞, so m_eff = m_a."""
    if math.isinf(mass_b):
        return mass_a
    return mass_a * mass_b / (mass_a + mass_b)


def damping_ratio(stiffness: float, damping: float, mass: float) -> float:
    """ζ = η / (2 √(k m_eff)), dimensionless."""
    return damping / (2.0 * math.sqrt(stiffness * mass))


def restitution_coefficient(stiffness: float, damping: float, mass: float) -> float:
    """Normal restitution of a linear spring–dashpot, e = exp(−πζ/√(1−ζ²)).

    Standard result for an underdamped oscillator whose contact ends when the overlap returns to
    zero (e.g. Schäfer, Dippel & Wolf 1996, J. Phys. I France 6, 5). ``mass`` is m_eff.
    """
    zeta = damping_ratio(stiffness, damping, mass)
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))


def restitution_damping_ratio(restitution: float) -> float:
    """ζ = −ln e / √(π² + ln² e): the damping ratio of a linear spring–dashpot that rebounds with
    restitution e, the inverse of :func:`restitution_coefficient`."""
    log_e = math.log(restitution)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)


def largest_overlap(stiffness: float, mass: float, zeta: float, speed: float) -> float:
    """Largest overlap of a linear spring–dashpot closing at ``speed`` [m]:
    δ_max = (v/ω₀) exp(−ζ/√(1−ζ²) · arctan(√(1−ζ²)/ζ)), ω₀ = √(k/m_eff), the maximum of
    δ(t) = (v/ω_d) e^{−ζω₀t} sin ω_d t (reached where tan ω_d t = √(1−ζ²)/ζ); v/ω₀ undamped."""
    omega = math.sqrt(stiffness / mass)
    if zeta == 0.0:
        return speed / omega
    root = math.sqrt(1.0 - zeta**2)
    return speed / omega * math.exp(-zeta / root * math.atan(root / zeta))


def contact_duration(stiffness: float, damping: float, mass: float) -> float:
    """Contact time t_c = π / √(k/m_eff − (η/2m_eff)²) [s] (same source); ∞ if overdamped."""
    omega_squared = stiffness / mass - (damping / (2.0 * mass)) ** 2
    if omega_squared <= 0.0:
        return math.inf
    return math.pi / math.sqrt(omega_squared)


# --- analytic answers for Hertzian contacts ---------------------------------------------------


def effective_moduli(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """(E*, G*) [Pa] of two bodies of one material: 1/E* = 2(1 − ν²)/E, 1/G* = 2 · 2(2 − ν)(1 + ν)/E
    (Johnson 1985; as LAMMPS ``hertz/material`` and ``mindlin``). A wall is taken as the grains'
    material."""
    return youngs_modulus / (2.0 * (1.0 - poisson_ratio**2)), youngs_modulus / (4.0 * (2.0 - poisson_ratio) * (1.0 + poisson_ratio))


def hertz_contact_duration(effective_mass: float, effective_radius: float, effective_youngs_modulus: float, speed: float) -> float:
    """Duration of an elastic Hertzian impact at closing speed ``speed`` [s]:
    t_c = 2.868 (m*² / (R* E*² v))^{1/5} (Johnson 1985, eq. 11.24)."""
    return 2.868 * (effective_mass**2 / (effective_radius * effective_youngs_modulus**2 * speed)) ** 0.2


def _hertz_restitutions(alphas, steps: int = 8000, span: float = 12.0):
    """Restitution of the dimensionless damped Hertz impact x″ = −x^{3/2} − α x^{1/4} x′, x(0) = 0,
    x′(0) = 1, for each α at once (RK4): e = −x′ when x returns to 0, 0 if it never does."""
    alphas = np.asarray(alphas, float)
    h = span / steps
    x, v = np.zeros_like(alphas), np.ones_like(alphas)
    e = np.zeros_like(alphas)
    open_ = np.ones(alphas.shape, bool)

    def accel(x, v):
        xp = np.maximum(x, 0.0)
        return -(xp**1.5) - alphas * np.sqrt(np.sqrt(xp)) * v

    for _ in range(steps):
        k1x, k1v = v, accel(x, v)
        k2x, k2v = v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = v + h * k3v, accel(x + h * k3x, v + h * k3v)
        x_new = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v_new = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        ended = open_ & (x_new <= 0.0) & (x > 0.0)
        # the crossing, linearly between the two steps
        e[ended] = -(v[ended] + (v_new[ended] - v[ended]) * x[ended] / (x[ended] - x_new[ended]))
        open_ &= ~ended
        x, v = x_new, v_new
        if not open_.any():
            break
    return e


@functools.lru_cache(maxsize=64)
def hertz_damping_for_restitution(restitution: float) -> float:
    """α of :func:`damping_hertz` that gives the normal restitution ``restitution`` (0 < e ≤ 1),
    from the dimensionless impact, which depends on α alone (Tsuji et al. 1992): the restitution
    of a grid of α, then of a finer grid in the bracket, interpolated."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution {restitution} outside (0, 1]")
    if restitution == 1.0:
        return 0.0
    low, high = 0.0, 6.0
    for _ in range(2):
        alphas = np.linspace(low, high, 201)
        e = _hertz_restitutions(alphas)
        k = int(np.clip(np.searchsorted(-e, -restitution), 1, len(alphas) - 1))  # e falls with α
        low, high = alphas[k - 1], alphas[k]
    e_low, e_high = _hertz_restitutions([low, high])
    return float(low + (high - low) * (e_low - restitution) / (e_low - e_high))
