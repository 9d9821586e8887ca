"""The one near-bed free stream every study and report reads (build.forcing.free_stream_amplitude):
the largest |U∞| over a period, worked out here from each law's closed form."""

from __future__ import annotations

import math

import pytest

from wavebed.build.forcing import free_stream_amplitude, free_stream_period
from wavebed.config import case_from_dict
from wavebed.physics import waves

COLUMN = {"coupling": {"fluid": "column"}}


def test_a_sine_tunnel_peaks_at_its_amplitude():
    case = case_from_dict({**COLUMN, "forcing": {"kind": "tunnel", "velocity_amplitude": "0.4 m/s", "period": "4 s"}})
    assert free_stream_amplitude(case) == pytest.approx(0.4, rel=1e-12)
    assert free_stream_period(case) == 4.0


def test_second_order_stokes_peaks_at_its_crest_u1_plus_u2():
    """U∞ = U₁ sin θ − U₂ cos 2θ has its crest U₁ + U₂ at θ = π/2 (U₂ ≤ U₁/4: one crest)."""
    case = case_from_dict({**COLUMN, "forcing": {"kind": "tunnel", "free_stream": "stokes2", "velocity_amplitude": "0.8 m/s", "second_harmonic": "0.15 m/s"}})
    assert free_stream_amplitude(case) == pytest.approx(0.95, rel=1e-9)


def test_an_acceleration_skewed_wave_peaks_at_its_amplitude():
    """Abreu et al. (2010) eq. 7 at ψ = 0 (acceleration skewed): U₁ f (sin θ)/(1 − r cos θ) has
    its extremes ±U₁ at cos θ = r (d/dθ: cos θ (1 − r cos θ) − r sin²θ = 0)."""
    case = case_from_dict({**COLUMN, "forcing": {"kind": "tunnel", "free_stream": "skewed", "velocity_amplitude": "1 m/s", "skewness": 0.5}})
    assert free_stream_amplitude(case) == pytest.approx(1.0, rel=1e-5)  # the table's 4096 points per period


def test_a_measured_series_peaks_at_its_largest_value(tmp_path):
    series = tmp_path / "u.csv"
    series.write_text("time_s,velocity_m_s\n0,0\n1,0.3\n2,-0.7\n3,0.1\n4,0\n")
    case = case_from_dict({**COLUMN, "forcing": {"kind": "tunnel", "free_stream": "csv", "file": str(series)}})
    assert free_stream_amplitude(case) == pytest.approx(0.7, rel=1e-12)
    assert free_stream_period(case) == 4.0


def test_the_papers_mode_feels_linear_theorys_bed_velocity():
    """The in-bed mode imposes linear waves: U₁ = πH/(T sinh kh) (Dean & Dalrymple 1991), H = L/20
    of the dispersion relation's L, even with waves.theory = "stokes2" (which only the forced
    water column reads)."""
    case = case_from_dict({"waves": {"depth": "5 cm", "period": "2 s", "steepness": "1/20", "theory": "stokes2"}})
    g = case.fluid.gravity
    k = waves.wavenumber(0.05, 2.0, g)
    height = 2.0 * math.pi / k / 20.0
    assert free_stream_amplitude(case) == pytest.approx(math.pi * height / (2.0 * math.sinh(k * 0.05)), rel=1e-9)


def test_forced_second_order_waves_add_their_second_harmonic():
    """Under waves.theory = "stokes2" the column's free stream has U₂ = (3/16) H² ω k / sinh⁴ kh
    (Dean & Dalrymple 1991, eq. 11.31 at z = −h)."""
    w = {"depth": "1 m", "period": "3 s", "steepness": "1/40", "theory": "stokes2"}
    case = case_from_dict({**COLUMN, "forcing": {"kind": "waves"}, "waves": w})
    g = case.fluid.gravity
    k = waves.wavenumber(1.0, 3.0, g)
    height = 2.0 * math.pi / k / 40.0
    u1 = math.pi * height / (3.0 * math.sinh(k * 1.0))
    u2 = 3.0 / 16.0 * height**2 * (2.0 * math.pi / 3.0) * k / math.sinh(k * 1.0) ** 4
    assert u2 < 0.25 * u1
    assert free_stream_amplitude(case) == pytest.approx(u1 + u2, rel=1e-9)


def test_a_current_alone_has_no_oscillation():
    case = case_from_dict({**COLUMN, "forcing": {"kind": "current", "pressure_gradient": "-1 Pa/m"}, "column": {"top": "0.1 m"}})
    assert free_stream_amplitude(case) == 0.0
    assert math.isinf(free_stream_period(case))
