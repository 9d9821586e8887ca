"""Regression: the quick reproduction of the paper runs end to end and keeps its key numbers.

The pinned values were measured on this project's machine (wavebed 0.1, Warp 1.19, CPU); the
tolerances allow for the chaotic grain dynamics on another CPU or library version."""

import csv
import json

import pytest

from wavebed.cli import main

# The quick reproduction takes about 2 minutes of one worker; the default suite runs its pipeline
# end to end through docs/tutorial.md's blocks (tests/regression/test_docs_run.py, runs cut short),
# and this module's pinned numbers run with -m slow.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "oda1995"
    assert main(["reproduce", "oda1995", "-o", str(out), "--quick"]) == 0
    return out


def rows(out, seed=1):
    with open(out / "summary.csv") as handle:
        return {(r["case"], r["steepness"]): r for r in csv.DictReader(handle) if int(r["bed_seed"]) == seed}


def test_report_has_every_figure_table_and_finding(quick):
    report = (quick / "report.md").read_text()
    for figure in ("fig3_drag", "fig4_snapshots", "fig5_steepness", "fig6_trajectories", "fig7_profiles"):
        assert f"figures/{figure}.png" in report
        assert (quick / "figures" / f"{figure}.png").stat().st_size > 5000
    assert "1/42.6" in report and "≈ 1/60" in report
    findings = json.loads((quick / "findings.json").read_text())["findings"]
    assert len(findings) == 6 and all(("reproduced" in f) for f in findings)


def test_shields_numbers_are_the_formulas(quick):
    r = rows(quick)
    assert float(r[("oda1995-a", "1/60")]["shields_laminar"]) == pytest.approx(0.0175, abs=2e-4)
    assert len(r) == 9  # the paper's eight runs and case A at 1/150 for the onset


def test_case_a_is_scanned_on_every_bed_realisation(quick):
    # the quick variant scans two beds (seeds 1 and 2): different packings, the same waves
    second = rows(quick, seed=2)
    assert sorted(second) == sorted(k for k in rows(quick) if k[0] == "oda1995-a")
    import xarray as xr

    with xr.open_dataset(quick / "oda1995-a_bed.nc") as one, xr.open_dataset(quick / "oda1995-a_bed2.nc") as two:
        assert one.position.shape == two.position.shape and not (one.position == two.position).all()
    report = (quick / "report.md").read_text()
    assert "| H/L | bed 1 | bed 2 |" in report and "on bed 2" in report
    onsets = json.loads((quick / "findings.json").read_text())["onset_by_bed"]
    assert sorted(onsets) == ["1", "2"]
    for steepness, row in second.items():
        first = rows(quick)[steepness]
        assert row["shields_laminar"] == first["shields_laminar"]


def test_motion_grows_with_steepness(quick):
    r = rows(quick)
    gentle, steep = r[("oda1995-a", "1/100")], r[("oda1995-a", "3/50")]
    assert gentle["regime"] in ("no motion", "initial motion")  # measured: initial motion
    assert steep["regime"] in ("bedload", "saltation", "sheet flow", "suspension")  # measured: bedload
    assert float(steep["moving_layer_d"]) >= float(gentle["moving_layer_d"]) + 2.0  # measured 3.0 vs 0.0
    assert float(r[("oda1995-b", "5/100")]["moving_layer_d"]) >= 2.5  # measured 3.8
    assert float(r[("oda1995-b", "5/100")]["highest_jump_d"]) > float(r[("oda1995-b", "1/100")]["highest_jump_d"])  # 3.2 vs 0.5
    assert float(gentle["compaction_d"]) < 0.1  # measured 0.01: a still bed barely settles


def test_the_report_says_on_its_first_line_how_often_the_fluid_steps(quick):
    first = (quick / "report.md").read_text().splitlines()[0]
    assert "every 10 grain steps, not every step as in the paper" in first


def test_fig_6_is_drawn_from_grains_tracked_every_millisecond(quick):
    from wavebed.output.netcdf import open_tracks

    with open_tracks(quick / "oda1995-a_HL=1-20") as tracks:
        assert tracks.sizes["track"] == 1
        assert float(tracks.time.values[1] - tracks.time.values[0]) == pytest.approx(1e-3)
        assert tracks.sizes["time"] == 1001  # half a period of 2 s, every millisecond
    report = (quick / "report.md").read_text()
    assert "tracked every 1 ms" in report
