"""Threshold criteria against the values MODEL.md §8 derives and the cited formulas."""

import math

import pytest

from wavebed.physics import thresholds, waves

CASE_A = dict(depth=0.05, period=2.0)
D, S = 2e-3, 2.65


def test_equation_1_gives_1_over_42_6_for_initial_motion_in_case_a():
    # MODEL.md §8: H_crit = L0 sinh(kh)/(α (L0/d)^n) gives 1/42.6 in case A (not the paper's ≈ 1/60)
    assert thresholds.critical_steepness("initial", CASE_A["depth"], CASE_A["period"], D) == pytest.approx(1 / 42.6, rel=3e-3)


@pytest.mark.parametrize("stage", thresholds.motion_stages.names())
def test_critical_depth_inverts_critical_height(stage):
    height = thresholds.critical_wave_height(stage, 0.3, 4.0, D)
    assert thresholds.critical_depth(stage, height, 4.0, D) == pytest.approx(0.3, rel=1e-9)


def test_stages_are_ordered_initial_to_complete():
    heights = [thresholds.critical_wave_height(s, 0.5, 4.0, D) for s in ("initial", "general", "surface_layer", "complete")]
    assert heights == sorted(heights)


def test_shields_number_of_case_a_at_1_60_is_the_papers():
    # MODEL.md §8: laminar f_w = 2/√(û_b A/ν) gives Ψ = 0.0175 at H/L = 1/60 — the paper's 0.017
    height = waves.wavelength(**CASE_A) / 60
    u_b = waves.near_bed_velocity_amplitude(height, **CASE_A)
    psi = thresholds.shields_number(u_b, CASE_A["period"], D, S)
    assert psi == pytest.approx(0.0175, abs=2e-4)
    assert thresholds.shields_number(u_b, CASE_A["period"], D, S, convention="half") == pytest.approx(psi / 2)


@pytest.mark.parametrize("law", thresholds.friction_factors.names())
def test_every_friction_factor_falls_as_the_orbit_grows(law):
    f = thresholds.friction_factors[law]
    values = [f(u, 4.0, D, 1e-6) for u in (0.05, 0.2, 0.8)]
    assert all(0 < v < 0.5 for v in values) and values == sorted(values, reverse=True)


def test_friction_factor_transcriptions():
    # values worked by hand from the cited formulas at A = 0.2 m, d = 2 mm (k_s = 5 mm)
    u, T = 0.2 * 2 * math.pi / 4.0, 4.0
    assert thresholds.swart_friction_factor(u, T, D, 1e-6) == pytest.approx(math.exp(5.213 * 0.025**0.194 - 5.977), rel=1e-12)
    assert thresholds.soulsby_friction_factor(u, T, D, 1e-6) == pytest.approx(1.39 * (0.2 / (D / 12)) ** -0.52, rel=1e-12)
    assert thresholds.nielsen_friction_factor(u, T, D, 1e-6) == pytest.approx(math.exp(5.5 * 0.025**0.2 - 6.3), rel=1e-12)


def test_soulsby_whitehouse_gives_the_rough_bed_value_for_2mm_sand():
    # MODEL.md §8 quotes 0.04 for a rough bed; Soulsby–Whitehouse at D* ≈ 50.6 gives 0.040
    assert thresholds.dimensionless_grain_size(D, S) == pytest.approx(50.6, rel=0.01)
    assert thresholds.soulsby_whitehouse_critical_shields(D, S) == pytest.approx(0.040, abs=0.001)


@pytest.mark.parametrize("diameter", [0.2e-3, 2e-3])
def test_komar_miller_threshold_solves_its_implicit_equation(diameter):
    u = thresholds.komar_miller_threshold_velocity(diameter, 4.0, S)
    d0 = u * 4.0 / math.pi
    coefficient, exponent = (0.21, 0.5) if diameter < 0.5e-3 else (0.46 * math.pi, 0.25)
    assert u**2 / ((S - 1) * 9.81 * diameter) == pytest.approx(coefficient * (d0 / diameter) ** exponent, rel=1e-12)
