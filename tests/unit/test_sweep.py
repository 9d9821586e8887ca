"""Sweeps: one bed, every combination, a combined table; keys that would change the bed refused."""

import pytest
import xarray as xr

from conftest import cf_failures, small_case
from wavebed.errors import CaseFileError
from wavebed.studies.sweep import parse_sets, run_sweep, variants


def test_sets_are_parsed_and_combined():
    sets = parse_sets(["waves.steepness=1/100,1/60", "coupling.fluid_every=1,10"])
    assert sets == {"waves.steepness": ["1/100", "1/60"], "coupling.fluid_every": ["1", "10"]}
    from wavebed.config import Case

    runs = variants(Case(), sets)
    assert len(runs) == 4 and runs[0].name == "steepness=1-100_fluid_every=1"
    assert runs[3].case.waves.steepness == pytest.approx(1 / 60) and runs[3].case.coupling.fluid_every == 10


def test_a_key_that_changes_the_bed_is_refused():
    with pytest.raises(CaseFileError, match=r"\[grains\] shapes the bed"):
        parse_sets(["grains.count=10,20"])


def test_a_sweep_runs_on_a_local_dask_cluster_and_writes_its_table(tmp_path):
    case = small_case(tmp_path, time={"end_time": 0.01}, output={"formats": ["netcdf"]})
    rows = run_sweep(case, parse_sets(["waves.steepness=1/100,1/20"]), tmp_path / "sweep", workers=2)
    assert [r["run"] for r in rows] == ["steepness=1-100", "steepness=1-20"]
    assert (tmp_path / "sweep" / "steepness=1-20" / "particles.nc").exists()
    table = xr.open_dataset(tmp_path / "sweep" / "summary.nc")
    assert list(table.run_name.values) == ["steepness=1-100", "steepness=1-20"] and "regime" in table
    assert table.waves_steepness.attrs["column"] == "waves.steepness" and list(table.waves_steepness.values) == [0.01, 0.05]
    assert all("units" in table[name].attrs for name in table.data_vars if table[name].dtype.kind not in "OUS")
    assert cf_failures(tmp_path / "sweep" / "summary.nc") == []
    assert (tmp_path / "sweep" / "summary.csv").read_text().startswith("run,waves.steepness,")
    # each run's Shields number (Swart's f_w at k_s = 2.5 d), rising with the steepness, and the figure
    assert 0.0 < table.shields_swart.values[0] < table.shields_swart.values[1]
    assert (tmp_path / "sweep" / "figures" / "sweep.png").stat().st_size > 10_000


def test_a_sweep_into_a_folder_of_runs_is_refused_unless_overwrite(tmp_path):
    from wavebed.errors import OutputError

    case = small_case(tmp_path, time={"end_time": 0.005}, output={"formats": ["netcdf"]})
    run_sweep(case, parse_sets(["waves.steepness=1/100"]), tmp_path / "sweep", workers=1)
    before = (tmp_path / "sweep" / "steepness=1-100" / "particles.nc").read_bytes()
    with pytest.raises(OutputError, match="already hold runs: continue the study with --resume"):
        run_sweep(case, parse_sets(["waves.steepness=1/100"]), tmp_path / "sweep", workers=1)
    assert (tmp_path / "sweep" / "steepness=1-100" / "particles.nc").read_bytes() == before
    run_sweep(case, parse_sets(["waves.steepness=1/100"]), tmp_path / "sweep", workers=1, overwrite=True)
