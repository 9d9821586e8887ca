"""The validation report's onset lines: an onset only from a scan that moves from some velocity up,
verdicts only in the full validation."""

from __future__ import annotations

from wavebed.studies.validate.onset import monotonic, onset_section


def run(u: float, moves: bool, grains: str = "sand_like") -> dict:
    theta = 0.1 * u  # any increasing θ(U₁)
    return {"grains": grains, "period_s": 2.0, "velocity_amplitude_m_s": u, "shields_swart": theta, "shields_simulated": 2 * theta,
            "surface_grains": 40, "surface_share": 0.5 if moves else 0.0, "moves": moves}


def test_a_scan_that_moves_then_stops_has_no_onset():
    """The quick scan of the issue: motion at 0.25 m/s but none at 0.40 m/s is not an onset."""
    scan = [run(0.15, False), run(0.25, True), run(0.40, False)]
    assert not monotonic(scan, "velocity_amplitude_m_s")
    lines = onset_section(scan, 0.04)
    line = next(line for line in lines if line.startswith("- sand_like"))
    assert "no onset: the scan is not monotonic (moves at 0.250 m/s but not at 0.400 m/s)" in line
    assert "motion starts" not in line


def test_a_monotonic_scan_gives_its_onset_and_the_full_report_a_verdict():
    scan = [run(0.15, False), run(0.25, True), run(0.40, True)]
    assert monotonic(scan, "velocity_amplitude_m_s")
    full = next(line for line in onset_section(scan, 0.04) if line.startswith("- sand_like"))
    assert "motion starts between U₁ = 0.150 and 0.250 m/s" in full and "the experimental scatter." in full
    quick = next(line for line in onset_section(scan, 0.04, verdicts=False) if line.startswith("- sand_like"))
    assert "motion starts between U₁ = 0.150 and 0.250 m/s" in quick and "scatter" not in quick
