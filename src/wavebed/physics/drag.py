"""Fluid–grain drag laws: the interphase momentum-exchange coefficient β [kg m⁻³ s⁻¹].

Each law is a Warp function ``beta(ε, |u_f − u_p|, d, ρ_f, μ) -> β`` registered by name. The
force on one grain of volume V_p is F = β V_p /(1 − ε) (u_f − u_p) (MODEL.md §4); at ε → 1 every
law tends to the single-sphere drag ½ ρ_f C_D (πd²/4)|Δu|Δu. The particle Reynolds number is
Re = ε ρ_f |Δu| d / μ, except in ``richardson_zaki``, whose source takes the interstitial slip.

:func:`evaluate` runs a law on NumPy arrays (for figures such as the paper's Fig. 3 and for tests).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import warp as wp

from wavebed.registry import Registry

f64 = wp.float64

drag_laws: Registry[object] = Registry("drag law")

SMALL = 1.0e-12  # a Reynolds number floor: β stays finite (and correct: β ∝ C_D Re) at zero slip


PACKED_BED_POROSITY = 0.4
"""ε of a random bed of spheres at rest (random loose to close packing: 0.36–0.44)."""


def packed_bed_relaxation_time(diameter: float, grain_density: float, fluid_density: float, kinematic_viscosity: float,
                               added_mass_coefficient: float = 0.0, porosity: float = PACKED_BED_POROSITY) -> float:
    """τ = (m + m_a)/c [s] of a grain at rest in a packed bed under Ergun's viscous drag (Ergun
    1952, in Gidaspow 1994's form β = 150 (1 − ε)² μ/(ε d²)): the grain's drag coefficient is
    c = β V_p/(1 − ε), its inertia (ρ_s + C_A ρ_f) V_p, so τ = (ρ_s + C_A ρ_f) ε d²/(150 (1 − ε) μ).
    Diameter in m, densities in kg/m³, ν in m²/s. A slip adds Ergun's inertial term and shortens τ
    (by about 3× under the tunnel's sheet flow of 2 mm sand, little in fine sand)."""
    mu = fluid_density * kinematic_viscosity
    inertia = grain_density + added_mass_coefficient * fluid_density
    return inertia * porosity * diameter**2 / (150.0 * (1.0 - porosity) * mu)


@wp.func
def schiller_naumann_cd(re: f64, cap: f64) -> f64:
    """C_D = 24(1 + 0.15 Re^0.687)/Re for Re ≤ 1000, ``cap`` above (Schiller & Naumann 1933)."""
    if re > f64(1000.0):
        return cap
    return f64(24.0) / re * (f64(1.0) + f64(0.15) * wp.pow(re, f64(0.687)))


@wp.func
def ergun(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """β = 150 (1−ε)² μ /(ε d²) + 1.75 (1−ε) ρ_f |Δu| / d (Ergun 1952, in the form of Gidaspow 1994),
    which gives Ergun's pressure drop through a fixed bed with equation (10)."""
    solid = f64(1.0) - eps
    return f64(150.0) * solid * solid * mu / (eps * d * d) + f64(1.75) * solid * rho * slip / d


@wp.func
def wen_yu(eps: f64, slip: f64, d: f64, rho: f64, mu: f64, exponent: f64, cap: f64) -> f64:
    """β = (3/4) C_D ρ_f |Δu| (1−ε)/d · ε^(−exponent) (Wen & Yu 1966), C_D of Schiller–Naumann."""
    re = wp.max(eps * rho * slip * d / mu, f64(SMALL))
    return f64(0.75) * schiller_naumann_cd(re, cap) * rho * slip * (f64(1.0) - eps) / d * wp.pow(eps, -exponent)


@wp.func
def oda1995(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """The source paper's law, equations (11)–(13) as MODEL.md §4 fixes them: Ergun for ε ≤ 0.8,
    Wen–Yu with ε^−2.7 and C_D = 0.43 above Re = 1000 for ε > 0.8 (after Tsuji et al. 1993)."""
    if eps <= f64(0.8):
        return ergun(eps, slip, d, rho, mu)
    return wen_yu(eps, slip, d, rho, mu, f64(2.7), f64(0.43))


@wp.func
def oda1995_wen_yu_constants(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """The paper's law with Wen–Yu's own constants, ε^−2.65 and C_D = 0.44 (MODEL.md §4 keeps both)."""
    if eps <= f64(0.8):
        return ergun(eps, slip, d, rho, mu)
    return wen_yu(eps, slip, d, rho, mu, f64(2.65), f64(0.44))


@wp.func
def gidaspow(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """Gidaspow (1994), Multiphase Flow and Fluidization, eqs. 5.49–5.50, as published: Ergun for
    ε ≤ 0.8; above, β = (3/4) C_D ε(1−ε) ρ_f |Δu|/d · ε^−2.65 with C_D = 0.44 above Re = 1000
    (the factor ε is what distinguishes it from the paper's form)."""
    if eps <= f64(0.8):
        return ergun(eps, slip, d, rho, mu)
    return wen_yu(eps, slip, d, rho, mu, f64(1.65), f64(0.44))


@wp.func
def di_felice(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """Di Felice (1994), Int. J. Multiphase Flow 20, 153: the force on a grain is the single-sphere
    drag at the superficial slip times ε^−χ, χ = 3.7 − 0.65 exp(−(1.5 − log₁₀ Re)²/2), with
    C_D = (0.63 + 4.8/√Re)² (Dallavalle 1948); as β: (3/4) C_D ρ_f |Δu| (1−ε)/d · ε^(2−χ), the
    convention in which Gidaspow's Wen–Yu branch is the case χ = 3.65."""
    re = wp.max(eps * rho * slip * d / mu, f64(SMALL))
    cd = f64(0.63) + f64(4.8) / wp.sqrt(re)
    cd = cd * cd
    log_re = wp.log(re) / wp.log(f64(10.0))
    chi = f64(3.7) - f64(0.65) * wp.exp(-(f64(1.5) - log_re) * (f64(1.5) - log_re) / f64(2.0))
    return f64(0.75) * cd * rho * slip * (f64(1.0) - eps) / d * wp.pow(eps, f64(2.0) - chi)


@wp.func
def richardson_zaki(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """The sediment-transport law of Revil-Baudard & Chauchat (2013) and Maurin et al. (2015,
    Comput. Fluids 111, 48, as Yade's HydroForceEngine has it): F = ½ ρ_f (πd²/4) C_D |Δu| Δu ε^−3.1,
    C_D = 0.44 + 24.4/Re with Re = ρ_f |Δu| d/μ of the interstitial slip (not ε times it, unlike
    the other laws), and Richardson & Zaki's (1954) hindrance exponent 3.1; as β:
    (3/4)(0.44 ρ_f |Δu| + 24.4 μ/d)(1−ε) ε^−3.1 / d, finite at zero slip."""
    return f64(0.75) * (f64(0.44) * rho * slip + f64(24.4) * mu / d) * (f64(1.0) - eps) * wp.pow(eps, f64(-3.1)) / d


@wp.func
def beetstra(eps: f64, slip: f64, d: f64, rho: f64, mu: f64) -> f64:
    """Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53, 489, eq. 16 (lattice-Boltzmann fit):
    F = 10φ/ε² + ε²(1 + 1.5√φ) + 0.413 Re/(24ε²) · (1/ε + 3εφ + 8.4 Re^−0.343)/(1 + 10^(3φ) Re^−(1+4φ)/2),
    φ = 1 − ε, normalised by Stokes drag: β = 18 μ ε φ F / d²."""
    phi = f64(1.0) - eps
    re = wp.max(eps * rho * slip * d / mu, f64(SMALL))
    stokes = f64(10.0) * phi / (eps * eps) + eps * eps * (f64(1.0) + f64(1.5) * wp.sqrt(phi))
    inertial = (
        f64(0.413) * re / (f64(24.0) * eps * eps)
        * (f64(1.0) / eps + f64(3.0) * eps * phi + f64(8.4) * wp.pow(re, f64(-0.343)))
        / (f64(1.0) + wp.pow(f64(10.0), f64(3.0) * phi) * wp.pow(re, -(f64(1.0) + f64(4.0) * phi) / f64(2.0)))
    )
    return f64(18.0) * mu * eps * phi * (stokes + inertial) / (d * d)


for _name, _law in [
    ("oda1995", oda1995),
    ("oda1995_wen_yu_constants", oda1995_wen_yu_constants),
    ("gidaspow", gidaspow),
    ("di_felice", di_felice),
    ("richardson_zaki", richardson_zaki),
    ("beetstra", beetstra),
]:
    drag_laws.register(_name)(_law)


@functools.cache
def _evaluator(name: str):
    law = drag_laws[name]

    @wp.kernel(module="unique")
    def evaluate_beta(eps: wp.array(dtype=f64), slip: wp.array(dtype=f64), d: f64, rho: f64, mu: f64, beta: wp.array(dtype=f64)):
        i = wp.tid()
        beta[i] = wp.static(law)(eps[i], slip[i], d, rho, mu)

    return evaluate_beta


def evaluate(name: str, porosity, slip, diameter: float, density: float, viscosity: float) -> np.ndarray:
    """β [kg m⁻³ s⁻¹] of law ``name`` on arrays of porosity and slip speed [m/s] (broadcast)."""
    eps, u = np.broadcast_arrays(np.asarray(porosity, np.float64), np.asarray(slip, np.float64))
    shape = eps.shape
    eps_wp = wp.array(eps.ravel().copy(), dtype=f64, device="cpu")
    u_wp = wp.array(u.ravel().copy(), dtype=f64, device="cpu")
    beta = wp.zeros(eps.size, dtype=f64, device="cpu")
    wp.launch(_evaluator(name), dim=eps.size, inputs=[eps_wp, u_wp, diameter, density, viscosity], outputs=[beta], device="cpu")
    return beta.numpy().reshape(shape)


def equivalent_morison_coefficient(name: str, reynolds, porosity, diameter: float, density: float, viscosity: float) -> np.ndarray:
    """C_D* = F / (½ ρ_f (πd²/4) |Δu|²) of one grain (the paper's Fig. 3), at Re = ε ρ |Δu| d/μ:
    F = β V_p |Δu|/(1 − ε), so C_D* = (4/3) β d /((1 − ε) ρ |Δu|)."""
    reynolds, porosity = np.broadcast_arrays(np.asarray(reynolds, np.float64), np.asarray(porosity, np.float64))
    slip = reynolds * viscosity / (porosity * density * diameter)
    beta = evaluate(name, porosity, slip, diameter, density, viscosity)
    return 4.0 / 3.0 * beta * diameter / ((1.0 - porosity) * density * slip)


def terminal_velocity(diameter: float, grain_density: float, density: float, viscosity: float, gravity: float = 9.81, cap: float = 0.43) -> float:
    """Settling speed w [m/s] of one sphere under Schiller–Naumann drag: (ρ_s − ρ) g V = ½ ρ C_D A w²,
    solved by bisection (μ dynamic viscosity [Pa s])."""
    volume, area = math.pi * diameter**3 / 6.0, math.pi * diameter**2 / 4.0
    weight = (grain_density - density) * gravity * volume

    def excess(w):
        re = density * w * diameter / viscosity
        cd = cap if re > 1000 else 24.0 / re * (1.0 + 0.15 * re**0.687)
        return 0.5 * density * cd * area * w * w - weight

    lo, hi = 1e-9, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)

