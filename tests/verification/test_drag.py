"""Drag laws against independent transcriptions of their published formulas, and their limits."""

import numpy as np
import pytest

from wavebed.physics.drag import drag_laws, equivalent_morison_coefficient, evaluate, terminal_velocity

D, RHO, MU = 2e-3, 1000.0, 1e-3


def schiller_naumann(re, cap):
    return np.where(re > 1000, cap, 24 / re * (1 + 0.15 * re**0.687))


def reference_beta(name, eps, slip):
    """β written out again from the papers (MODEL.md §4; Gidaspow 1994 eqs. 5.49–5.50; Di Felice
    1994; Maurin et al. 2015; Beetstra et al. 2007 eq. 16), independently of the Warp code."""
    re = eps * RHO * slip * D / MU
    ergun = 150 * (1 - eps) ** 2 * MU / (eps * D**2) + 1.75 * (1 - eps) * RHO * slip / D

    def wen_yu(exponent, cap, factor=1.0):
        return 0.75 * schiller_naumann(re, cap) * factor * (1 - eps) * RHO * slip / D * eps**-exponent

    if name == "oda1995":
        return np.where(eps <= 0.8, ergun, wen_yu(2.7, 0.43))
    if name == "oda1995_wen_yu_constants":
        return np.where(eps <= 0.8, ergun, wen_yu(2.65, 0.44))
    if name == "gidaspow":
        return np.where(eps <= 0.8, ergun, wen_yu(2.65, 0.44, factor=eps))
    if name == "di_felice":
        chi = 3.7 - 0.65 * np.exp(-((1.5 - np.log10(re)) ** 2) / 2)
        cd = (0.63 + 4.8 / np.sqrt(re)) ** 2
        return 0.75 * cd * RHO * slip * (1 - eps) / D * eps ** (2 - chi)
    if name == "richardson_zaki":
        # Maurin et al. (2015) / Yade's HydroForceEngine: F = ½ρ(πd²/4)(0.44 + 24.4/Re_p)|Δu|Δu ε^−3.1,
        # Re_p = ρ|Δu|d/μ; β = F (1−ε)/(V Δu)
        re_p = RHO * slip * D / MU
        force = 0.5 * RHO * np.pi * D**2 / 4 * (0.44 + 24.4 / re_p) * slip**2 * eps**-3.1
        return force * (1 - eps) / (np.pi * D**3 / 6 * slip)
    if name == "beetstra":
        phi = 1 - eps
        f = 10 * phi / eps**2 + eps**2 * (1 + 1.5 * np.sqrt(phi)) + 0.413 * re / (24 * eps**2) * (
            1 / eps + 3 * eps * phi + 8.4 * re**-0.343
        ) / (1 + 10 ** (3 * phi) * re ** (-(1 + 4 * phi) / 2))
        return 18 * MU * eps * phi * f / D**2
    raise KeyError(name)


@pytest.mark.parametrize("name", drag_laws.names())
def test_every_law_matches_its_published_formula(name):
    eps, slip = np.meshgrid([0.3, 0.5, 0.79, 0.81, 0.9, 0.99], [1e-4, 1e-2, 0.1, 0.5, 2.0])
    assert np.allclose(evaluate(name, eps, slip, D, RHO, MU), reference_beta(name, eps, slip), rtol=1e-10)


@pytest.mark.parametrize("name", drag_laws.names())
def test_every_law_tends_to_single_sphere_drag(name):
    # F = β V/(1−ε) Δu → ½ ρ C_D (πd²/4) Δu² at ε → 1 with the law's own single-sphere C_D
    re = np.array([0.5, 5.0, 50.0, 500.0])
    cd = equivalent_morison_coefficient(name, re, 1 - 1e-9, D, RHO, MU)
    single = {
        "di_felice": (0.63 + 4.8 / np.sqrt(re)) ** 2,
        "richardson_zaki": 0.44 + 24.4 / re,
        "beetstra": (24 / re) * (1 + 0.413 / 24 * re * (1 + 8.4 * re**-0.343) / (1 + re**-0.5)),
    }.get(name, schiller_naumann(re, 0.43))
    assert np.allclose(cd, single, rtol=1e-4)  # Beetstra's 1.5√φ term is 5e-5 at φ = 1e-9


def test_fig3_coefficient_rises_with_the_solid_fraction():
    eps = np.array([0.1, 0.3, 0.5, 0.75])
    cd = equivalent_morison_coefficient("oda1995", 10.0, eps, D, RHO, MU)
    assert np.all(np.diff(cd) < 0)  # Fig. 3: the denser the bed, the larger C_D*
    assert cd[-1] > equivalent_morison_coefficient("oda1995", 10.0, 1 - 1e-9, D, RHO, MU)


def test_terminal_velocity_of_2mm_quartz():
    # issue "coupled fluid": 2 mm quartz in water settles at 0.284 m/s (Schiller–Naumann)
    assert terminal_velocity(2e-3, 2650, 1000, 1e-3) == pytest.approx(0.284, rel=2e-3)
