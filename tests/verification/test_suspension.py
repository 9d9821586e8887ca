"""Verification of suspension: grains carried by the turbulence of the water column in a steady
open-channel flow, their equilibrium concentration against Rouse's profile (Rouse 1937, Trans.
ASCE 102, 463) and tracers against Thomson's (1987, J. Fluid Mech. 180, 529) well-mixed condition.

The flow: a current down a slope S over a floor, depth h (free slip at the column's top), so that
the shear stress falls linearly from ρ u*² at the floor, u*² = g S h. Grains of 0.15 mm quartz
(the issue's fine sand) fill a periodic 3D box dilutely (solid fraction 2e-4), between a
frictionless elastic floor and lid that reflect them. At equilibrium the settling flux balances
the turbulent one: w_s c + D dc/dz = 0. With D = ν_t (the Langevin model's, a turbulent Schmidt
number of 1, as Rouse assumed), c(z)/c(a) = exp(−∫_a^z w_s/ν_t dz′). Rouse's ν_t = κ u* z (1 − z/h)
gives c/c_a = [((h − z)/z)(a/(h − a))]^P with P = w_s/(κ u*).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial import cKDTree

from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.fluid.coupled import CoupledModel
from wavebed.physics.contact import ContactLaw
from wavebed.physics.forcing import steady, with_current

RHO, NU, G, KAPPA = 1000.0, 1.0e-6, 9.81, 0.41
D, RHO_SAND = 0.15e-3, 2650.0
DEPTH, SIDE, GRAINS = 0.05, 0.02, 1000
SHEAR_VELOCITY = 0.05  # P = w_s/(κ u*) about 0.8: the concentration falls tenfold over the depth
REFERENCE = 0.1 * DEPTH
DT, FLUID_EVERY = 1.0e-4, 10
# the floor and lid reflect: elastic (no damping), frictionless; contact time π √(m/k) = 1.9 ms = 19 dt
REFLECTING = ContactLaw(0.0125, 0.003, 0.0, 0.0, 0.0)


def settling_velocity(diameter: float, grain_density: float) -> float:
    """w_s [m/s] of a sphere in still water under Schiller & Naumann's (1933) drag,
    C_D = 24(1 + 0.15 Re^0.687)/Re (the dilute limit of Gidaspow's law, which the run uses)."""
    weight = (grain_density - RHO) * G * math.pi * diameter**3 / 6.0

    def excess(w):
        re = w * diameter / NU
        return 0.5 * RHO * 24.0 * (1.0 + 0.15 * re**0.687) / re * math.pi * diameter**2 / 4.0 * w * w - weight

    return brentq(excess, 1e-9, 10.0)


def suspension(model_name: str, grain_density: float, *, grains: int = GRAINS, floor: float = 0.0, seed: int = 3) -> CoupledModel:
    """``grains`` grains spread uniformly between the grains' floor (at height ``floor``: a
    reflecting plane inside the water column) and the surface, in a SIDE × SIDE periodic box,
    under the current."""
    rng = np.random.default_rng(seed)

    def draw(count):
        return np.column_stack([rng.uniform(0, SIDE, count), rng.uniform(0, SIDE, count), rng.uniform(floor + D, DEPTH - D, count)])

    position = draw(grains)
    while len(close := cKDTree(position, boxsize=[SIDE, SIDE, 2 * DEPTH]).query_pairs(1.5 * D, output_type="ndarray")):
        position[close[:, 1]] = draw(len(close))
    particles = ParticleSet(position=position, diameter=np.full(grains, D), density=grain_density, fixed=np.zeros(grains, bool))
    walls = [Wall((0, 0, floor), (0, 0, 1)), Wall((0, 0, DEPTH), (0, 0, -1))]
    buoyant = G * (1.0 - RHO / grain_density)
    grains = GranularModel(particles, REFLECTING, Box(SIDE, True, walls, length_y=SIDE), gravity=(0, 0, -buoyant), skin=10 * D, motion="space")
    settings = ColumnSettings(
        faces=tuple(stretched_faces(DEPTH, DEPTH / 100)), area=SIDE * SIDE, length_x=SIDE, smoothing=1.25 * D,
        closure="mixing_length", floor_roughness=0.0, drag="gidaspow", velocity_fluctuations=model_name,
    )
    forcing = with_current(steady(), bed_slope=SHEAR_VELOCITY**2 / (G * DEPTH))
    return CoupledModel(grains, ColumnModel(settings, forcing), fluid_every=FLUID_EVERY)


def concentration(model: CoupledModel, settle: float, sample: float, edges: np.ndarray) -> np.ndarray:
    """Grains per bin of ``edges``, averaged over ``sample`` seconds after ``settle``, sampled every 0.05 s;
    the current is spun up alone first."""
    fluid = model.fluid
    for n in range(1, 3001):
        fluid.step(0.02, n * 0.02)
    model.fluid.set_time(0.0)
    model.compute_forces(DT)
    model.step(DT, round(settle / DT))
    counts = np.zeros(len(edges) - 1)
    every = round(0.05 / DT)
    for _ in range(round(sample / 0.05)):
        model.step(DT, every)
        counts += np.histogram(model.positions()[:, 2], bins=edges)[0]
    return counts / round(sample / 0.05)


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
    w_s = settling_velocity(D, RHO_SAND)
    model = suspension("langevin_well_mixed", RHO_SAND, grains=2000, floor=REFERENCE)
    edges = np.linspace(0.15 * DEPTH, 0.6 * DEPTH, 10)
    counts = concentration(model, settle=6.0, sample=6.0, edges=edges)
    z = 0.5 * (edges[1:] + edges[:-1])
    nu = model.fluid.eddy_viscosity() + NU
    fine = np.linspace(z[0], z[-1], 2000)
    integrand = w_s / np.interp(0.5 * (fine[1:] + fine[:-1]), model.fluid.faces, nu)
    exponent = np.concatenate([[0.0], np.cumsum(np.diff(fine) * integrand)])
    expected = np.exp(-np.interp(z, fine, exponent))
    measured = counts / counts[0]
    assert np.all(np.abs(measured / expected - 1.0) < 0.15), measured / expected
    lower = z < 0.3 * DEPTH
    fitted = np.polyfit(np.log((DEPTH - z[lower]) / z[lower]), np.log(counts[lower]), 1)[0]
    assert fitted == pytest.approx(w_s / (KAPPA * SHEAR_VELOCITY), rel=0.20)


@pytest.mark.parametrize("model_name,well_mixed", [("langevin_well_mixed", True), ("langevin", False)])
def test_tracers_stay_well_mixed_only_with_thomsons_drift(model_name, well_mixed):
    """Neutrally buoyant grains spread uniformly over the depth. Thomson (1987): a model is well
    mixed when it keeps them uniform, and in one dimension for Gaussian turbulence the drift
    ½(1 + w′²/σ²) ∂σ²/∂z (∂σ/∂z on w′/σ) is the only one that does. Asked: with it, every tenth of
    the depth holds a tenth of the grains within 20 % (its sampling error is about 7 %); without
    it, where σ falls to 0 at the surface, grains gather in the top tenth (over 1.5× their share)."""
    model = suspension(model_name, RHO)
    edges = np.linspace(0.0, DEPTH, 11)
    share = concentration(model, settle=2.0, sample=2.0, edges=edges) / GRAINS * 10
    if well_mixed:
        assert np.all(np.abs(share - 1.0) < 0.2), share
    else:
        assert share[-1] > 1.5, share
