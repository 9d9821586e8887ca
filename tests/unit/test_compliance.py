"""Every NetCDF file wavebed writes passes the IOOS compliance-checker's CF 1.10 suite (no high- or
medium-priority failure) and carries the ACDD global attributes a data archive asks for."""

import pytest
import xarray as xr

from conftest import cf_failures, small_case
from wavebed.bed import make_bed
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.run import run_case

ACDD = ("title", "summary", "source", "references", "date_created", "history", "product_version", "keywords")
TUNNEL = {"forcing": {"kind": "tunnel", "velocity_amplitude": 0.3, "period": 0.5}}
FLUIDS = {"in_bed": {}, "column": {"coupling": {"fluid": "column"}, **TUNNEL}, "grid": {"coupling": {"fluid": "grid"}, "grid": {"cell_size_x": 0.01}, **TUNNEL}}


@pytest.fixture(scope="module", params=fluid_discretisations.names())
def run(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compliance")
    case = small_case(tmp, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, time={"end_time": 0.01},
                      output={"tracks": {"surface_near": [0.02]}}, **FLUIDS[request.param])
    make_bed(case)
    run_case(case, tmp / "out")
    return case, tmp / "out"


@pytest.mark.parametrize("name", ["particles.nc", "fluid.nc", "tracks.nc"])
def test_run_output_passes_the_cf_checker(run, name):
    assert cf_failures(run[1] / name) == []


def test_bed_file_passes_the_cf_checker(run):
    assert cf_failures(run[0].bed_path()) == []


@pytest.mark.parametrize("name", ["particles.nc", "fluid.nc", "tracks.nc"])
def test_files_carry_acdd_attributes_and_the_version(run, name):
    import wavebed

    with xr.open_dataset(run[1] / name, decode_times=False) as ds:
        assert all(ds.attrs.get(key) for key in ACDD), [key for key in ACDD if not ds.attrs.get(key)]
        assert "ACDD-1.3" in ds.attrs["Conventions"] and ds.attrs["product_version"] == wavebed.__version__
        assert ds.z.attrs["positive"] == "up"


def test_the_profiles_analyze_writes_pass_the_cf_checker(run):
    from wavebed.analysis.runs import concentration_profiles
    from wavebed.output.netcdf import open_particles, write_profiles

    with open_particles(run[1]) as ds:
        profiles = concentration_profiles(ds.load())
    write_profiles(run[1] / "profiles.nc", profiles, "small")
    assert cf_failures(run[1] / "profiles.nc") == []
    with xr.open_dataset(run[1] / "profiles.nc") as written:
        assert all(written.attrs.get(key) for key in ACDD)
        assert "phase" in written.dims  # every forcing here is periodic: the in-bed grid's waves, the tunnel's
