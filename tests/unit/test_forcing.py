"""The forcings of the water column: free-stream laws, their tables, CSV series, case keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wavebed.config import case_from_dict
from wavebed.errors import CaseFileError
from wavebed.physics import waves
from wavebed.physics.forcing import ForcingFileError, forcing_kinds, free_stream_laws, oscillation, series, stokes_waves


@pytest.mark.parametrize("law", free_stream_laws.names())
def test_tables_follow_their_law_and_its_derivative(law):
    """The device's table against the law and its analytic-by-difference derivative, over two
    periods (it wraps): U within 1e-6 U₁, dU/dt within 1e-5 U₁ω."""
    period, amplitude = 3.0, 0.7
    omega = 2 * math.pi / period
    parameters = {"second_harmonic": 0.1, "skewness": 0.5, "skewness_phase": 0.0}
    forcing = oscillation(law, period, amplitude, **parameters)
    t = np.linspace(0.0, 2 * period, 997)
    exact = free_stream_laws[law](omega * t, amplitude, **parameters)
    step = 1e-6
    slope = (free_stream_laws[law](omega * (t + step), amplitude, **parameters) - free_stream_laws[law](omega * (t - step), amplitude, **parameters)) / (2 * step)
    assert np.max(np.abs(forcing.free_stream_at(t) - exact)) < 1e-6 * amplitude
    assert np.max(np.abs(forcing.acceleration_at(t) - slope)) < 1e-5 * amplitude * omega


def test_skewed_free_stream_is_a_sine_at_zero_skewness_and_acceleration_skewed_above():
    """Abreu et al. (2010): r = 0 is U₁ sin θ; with φ = 0 the flow accelerates faster than it
    decelerates (largest dU/dt above U₁ω) while crest and trough stay ±U₁ (no velocity skewness)."""
    theta = np.linspace(0, 2 * math.pi, 20001)
    assert np.allclose(free_stream_laws["skewed"](theta, 1.0, skewness=0.0), np.sin(theta))
    u = free_stream_laws["skewed"](theta, 1.0, skewness=0.5, skewness_phase=0.0)
    assert u.max() == pytest.approx(1.0, abs=1e-3) and u.min() == pytest.approx(-1.0, abs=1e-3)
    acceleration = np.gradient(u, theta)
    assert acceleration.max() > 1.5 and acceleration.min() > -1.0


def test_skewed_free_stream_is_abreus_formula():
    """Abreu et al. (2010), eq. 7, written out here: u = U f [sin θ + r sin φ/(1 + f)]/(1 − r cos(θ + φ)),
    f = √(1 − r²); at r = 0.5, φ = −π/2 (velocity-skewed) and φ = 0 (acceleration-skewed)."""
    theta = np.linspace(0, 2 * math.pi, 101)
    for phase in (-math.pi / 2, 0.0):
        r = 0.5
        f = math.sqrt(1 - r * r)
        expected = 0.8 * f * (np.sin(theta) + r * math.sin(phase) / (1 + f)) / (1 - r * np.cos(theta + phase))
        assert np.allclose(free_stream_laws["skewed"](theta, 0.8, skewness=r, skewness_phase=phase), expected, rtol=1e-14)


def test_second_order_stokes_near_bed_velocity():
    """Dean & Dalrymple (1991) eq. 11.31 at z = −h: U₁ = πH/(T sinh kh), U₂ = (3/16) H² ω k/sinh⁴ kh;
    crest velocity U₁ + U₂, trough −U₁ + U₂ (while U₂ < U₁/4, where the theory holds)."""
    height, period, depth = 0.1, 3.0, 1.0
    k = waves.wavenumber(depth, period)
    u1 = math.pi * height / (period * math.sinh(k * depth))
    u2 = 3 / 16 * height**2 * (2 * math.pi / period) * k / math.sinh(k * depth) ** 4
    assert u2 < u1 / 4
    forcing = stokes_waves(height, period, depth, 9.81, second_order=True)
    t = np.linspace(0, period, 4001)
    u = forcing.free_stream_at(t)
    assert u.max() == pytest.approx(u1 + u2, rel=1e-6) and u.min() == pytest.approx(-u1 + u2, rel=1e-6)
    assert forcing.velocity_amplitude == pytest.approx(u1)


def test_csv_series_is_read_resampled_and_repeated(tmp_path):
    path = tmp_path / "u.csv"
    t = np.linspace(0, 2.0, 401)
    path.write_text("time_s,velocity_m_s\n" + "\n".join(f"{a},{0.4 * math.sin(math.pi * a)}" for a in t))
    forcing = series(path, repeat=True)
    assert forcing.period == pytest.approx(2.0)
    assert forcing.free_stream_at(2.5) == pytest.approx(0.4 * math.sin(math.pi * 0.5), abs=1e-4)
    assert forcing.acceleration_at(0.25) == pytest.approx(0.4 * math.pi * math.cos(math.pi * 0.25), rel=1e-3)
    held = series(path, repeat=False)
    assert held.free_stream_at(9.0) == pytest.approx(held.free_stream_at(2.0))


@pytest.mark.parametrize(
    "text, message",
    [
        ("time_s,velocity_m_s\n0,1\n1,x\n2,3\n", "line 3: 'x' is not a number"),
        ("time_s,velocity_m_s\n0,1\n", "at least 3 rows"),
        ("time_s,velocity_m_s\n0,1\n2,1\n1,0\n", "rising strictly"),
        ("time_s,velocity_m_s\n0,1\n1,nan\n2,0\n", "finite"),
    ],
)
def test_a_bad_csv_series_is_refused_naming_the_file(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ForcingFileError, match=message) as error:
        series(path, repeat=True)
    assert "bad.csv" in str(error.value)


def test_forcing_keys_are_checked_against_their_kind():
    case = case_from_dict({"coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel", "period": "2 s", "velocity_amplitude": "50 cm/s"}})
    assert (case.forcing.period, case.forcing.velocity_amplitude) == (2.0, 0.5)
    with pytest.raises(CaseFileError, match=r"forcing.period = 2.0 is not read by forcing kind 'waves'"):
        case_from_dict({"forcing": {"kind": "waves", "period": "2 s"}})
    with pytest.raises(CaseFileError, match="unknown forcing 'wind'; known: current, tunnel, waves"):
        case_from_dict({"forcing": {"kind": "wind"}})
    with pytest.raises(CaseFileError, match="forcing.file is given exactly when"):
        case_from_dict({"forcing": {"kind": "tunnel", "free_stream": "csv"}})
    with pytest.raises(CaseFileError, match="forcing.free_stream = 'square'"):
        case_from_dict({"forcing": {"kind": "tunnel", "free_stream": "square"}})
    with pytest.raises(CaseFileError, match="pressure gradient"):
        case_from_dict({"forcing": {"kind": "current", "pressure_gradient": "3 Pa"}})


@pytest.mark.parametrize("kind", forcing_kinds.names())
def test_every_forcing_kind_builds(kind):
    from wavebed.build.forcing import forcing_of as column_forcing

    keys = {"kind": kind}
    if kind == "current":
        keys["bed_slope"] = 1e-3
    forcing = column_forcing(case_from_dict({"coupling": {"fluid": "column"}, "forcing": keys}))
    assert forcing.free_stream.shape == forcing.acceleration.shape
    if kind == "current":
        assert forcing.steady_acceleration(9.81) == pytest.approx(9.81e-3) and not math.isfinite(forcing.period)


def test_the_column_top_must_be_above_the_bed():
    from wavebed.build.fluid import column_top
    from wavebed.build.forcing import forcing_of as column_forcing

    case = case_from_dict({"coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel"}, "column": {"top": "1 cm"}})
    with pytest.raises(CaseFileError, match=r"column.top = 0.01 m is not above the bed"):
        column_top(case, column_forcing(case), 0.012)
    steady_case = case_from_dict({"coupling": {"fluid": "column"}, "forcing": {"kind": "current", "bed_slope": 1e-3}})
    with pytest.raises(CaseFileError, match="a steady current needs the flow depth"):
        column_top(steady_case, column_forcing(steady_case), 0.012)
    default = case_from_dict({"coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel"}})
    # a turbulent wave boundary layer of 0.09 k_s (a/k_s)^0.82 (Fredsøe & Deigaard 1992), ten times over the bed
    roughness = 2.5 * 2e-3
    excursion = 1.0 / (2 * math.pi / 5.0)
    expected = 0.012 + max(10 * 0.09 * roughness * (excursion / roughness) ** 0.82, 20 * 2e-3)
    assert column_top(default, column_forcing(default), 0.012) == pytest.approx(expected)
