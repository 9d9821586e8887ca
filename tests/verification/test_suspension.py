"""Verification of suspension: grains carried by the turbulence of the water column in a steady
open-channel flow (``analysis/suspension.py`` sets it up), their equilibrium concentration against
Rouse's profile (Rouse 1937, Trans. ASCE 102, 463) and tracers against Thomson's (1987, J. Fluid
Mech. 180, 529) well-mixed condition.

The flow: a current down a slope S over a floor, depth h (free slip at the column's top), so that
the shear stress falls linearly from ρ u*² at the floor, u*² = g S h. Grains of 0.15 mm quartz
(the issue's fine sand) fill a periodic 3D box dilutely (solid fraction 2e-4), between a
frictionless elastic plane and lid that reflect them. At equilibrium the settling flux balances
the turbulent one: w_s c + D dc/dz = 0. With D = ν_t (the Langevin model's, a turbulent Schmidt
number of 1, as Rouse assumed), c(z)/c(z₀) = exp(−∫_z₀^z w_s/ν_t dz′). Rouse's ν_t = κ u* z (1 − z/h)
gives c/c_a = [((h − z)/z)(a/(h − a))]^P with P = w_s/(κ u*).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from wavebed.analysis.suspension import OpenChannel, concentration_counts, open_channel_suspension

RHO, NU, G, KAPPA = 1000.0, 1.0e-6, 9.81, 0.41
D, RHO_SAND = 0.15e-3, 2650.0
CHANNEL = OpenChannel(depth=0.05, shear_velocity=0.05, side=0.02)  # P = w_s/(κ u*) about 0.8
DT = 1.0e-4


def settling_velocity(diameter: float, grain_density: float) -> float:
    """w_s [m/s] of a sphere in still water under Schiller & Naumann's (1933) drag,
    C_D = 24(1 + 0.15 Re^0.687)/Re (the dilute limit of Gidaspow's law, which the run uses)."""
    weight = (grain_density - RHO) * G * math.pi * diameter**3 / 6.0

    def excess(w):
        re = w * diameter / NU
        return 0.5 * RHO * 24.0 * (1.0 + 0.15 * re**0.687) / re * math.pi * diameter**2 / 4.0 * w * w - weight

    return brentq(excess, 1e-9, 10.0)


@pytest.mark.slow
def test_equilibrium_suspension_is_rouses_profile():
    """2,000 grains of 0.15 mm quartz over a reflecting plane at a = 0.1 h (in the log layer,
    where the turbulence can lift a grain that lands; a floor where σ → 0 would be a sink), 6 s
    to equilibrium (twice the time to settle through the depth), then 6 s sampled.
    Expected: c(z)/c(z₀) = exp(−∫_z₀^z w_s/(ν + ν_t) dz′), ν_t the column's own eddy viscosity
    and w_s Schiller–Naumann's (computed here), within 15 % in every bin from z₀ = 0.15 h to 0.6 h
    (the bins' sampling error is about 5 %; within σ T_L = κ a of the plane the diffusion limit
    does not hold; the grains' inertia, τ_p/T_L up to 0.1, and the drag's nonlinearity in a
    fluctuating slip each shift w_s by a few per cent). Rouse's exponent, fitted over z₀ to 0.3 h,
    within 20 % of P = w_s/(κ u*): the mixing length's ν_t is κ u* z √(1 − z/h), not Rouse's
    κ u* z (1 − z/h), 18 % apart at 0.3 h."""
    h = CHANNEL.depth
    w_s = settling_velocity(D, RHO_SAND)
    channel = OpenChannel(depth=h, shear_velocity=CHANNEL.shear_velocity, side=CHANNEL.side, floor=0.1 * h)
    model = open_channel_suspension(channel, "langevin_well_mixed", diameter=D, grain_density=RHO_SAND, grains=2000, dt=DT)
    edges = np.linspace(0.15 * h, 0.6 * h, 10)
    counts = concentration_counts(model, dt=DT, settle=6.0, sample=6.0, edges=edges)
    z = 0.5 * (edges[1:] + edges[:-1])
    nu = model.fluid.eddy_viscosity() + NU
    fine = np.linspace(z[0], z[-1], 2000)
    integrand = w_s / np.interp(0.5 * (fine[1:] + fine[:-1]), model.fluid.faces, nu)
    exponent = np.concatenate([[0.0], np.cumsum(np.diff(fine) * integrand)])
    expected = np.exp(-np.interp(z, fine, exponent))
    measured = counts / counts[0]
    assert np.all(np.abs(measured / expected - 1.0) < 0.15), measured / expected
    lower = z < 0.3 * h
    fitted = np.polyfit(np.log((h - z[lower]) / z[lower]), np.log(counts[lower]), 1)[0]
    assert fitted == pytest.approx(w_s / (KAPPA * CHANNEL.shear_velocity), rel=0.20)


@pytest.mark.parametrize("model_name,well_mixed", [("langevin_well_mixed", True), ("langevin", False)])
def test_tracers_stay_well_mixed_only_with_thomsons_drift(model_name, well_mixed):
    """1,000 neutrally buoyant grains spread uniformly over the depth. Thomson (1987): a model is
    well mixed when it keeps them uniform, and in one dimension for Gaussian turbulence the drift
    ½(1 + w′²/σ²) ∂σ²/∂z (∂σ/∂z on w′/σ) is the only one that does. Asked: with it, every tenth of
    the depth holds a tenth of the grains within 20 % over 2 s after 2 s (its sampling error is
    about 7 %); without it, where σ falls to 0 at the surface, grains gather in the top tenth
    (over 1.5× their share)."""
    model = open_channel_suspension(CHANNEL, model_name, diameter=D, grain_density=RHO, grains=1000, dt=DT)
    edges = np.linspace(0.0, CHANNEL.depth, 11)
    share = concentration_counts(model, dt=DT, settle=2.0, sample=2.0, edges=edges) / 1000 * 10
    if well_mixed:
        assert np.all(np.abs(share - 1.0) < 0.2), share
    else:
        assert share[-1] > 1.5, share
