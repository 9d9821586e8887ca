"""Runs: output files, restarts that continue bit-for-bit, Ctrl-C, and failures that lose nothing."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import xarray as xr

from conftest import small_case
from wavebed.bed import make_bed
from wavebed.errors import InstabilityError
from wavebed.fluid.discretisations import fluid_discretisations
from wavebed.output.checkpoint import latest_checkpoint, read_checkpoint
from wavebed.output.netcdf import open_fluid, open_particles
from wavebed.run import build_simulation, run_case
from wavebed.schedules import IterationInterval
from wavebed.simulation import Callback


FLUIDS = {
    "in_bed": {},
    # the water column under a tunnel's free stream strong enough to move the surface grains, with
    # every option on (fluctuations, lift, added mass), so that they restart to the bit too
    "column": {"coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel", "velocity_amplitude": 0.5, "period": 0.5},
               "column": {"closure": "mixing_length", "velocity_fluctuations": "random_walk", "lift_coefficient": 0.2,
                          "added_mass_coefficient": 0.5}},
    # the extended grid, four columns along the bed, under the same free stream
    "grid": {"coupling": {"fluid": "grid"}, "forcing": {"kind": "tunnel", "velocity_amplitude": 0.5, "period": 0.5},
             "column": {"closure": "mixing_length"}, "grid": {"cell_size_x": 0.01}},
}


@pytest.fixture(scope="module", params=fluid_discretisations.names())
def case(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    # a loose bed still falling, so that grains collide, rebuild lists and carry springs
    sections = {key: dict(value) for key, value in FLUIDS[request.param].items()}
    sections.setdefault("coupling", {})
    case = small_case(tmp, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, time={"end_time": 0.03}, **sections)
    make_bed(case)
    return case


def test_output_is_cf_netcdf_readable_with_xarray(case, tmp_path):
    run_case(case, tmp_path)
    ds = open_particles(tmp_path)
    assert ds.attrs["Conventions"].startswith("CF-1.10")
    assert ds.sizes["particle"] == 80
    assert np.allclose(ds.time.values, np.arange(0.0, 0.0301, 0.005))
    assert ds.time.attrs["units"].startswith("seconds since") and ds.time.attrs["standard_name"] == "time"
    for name, unit in [("x", "m"), ("z", "m"), ("u", "m s-1"), ("w", "m s-1"), ("omega_y", "rad s-1"), ("diameter", "m")]:
        assert ds[name].attrs["units"] == unit and ds[name].attrs["long_name"]
    assert "[grains]" in ds.attrs["case"]
    assert (ds.fixed == 1).sum() == 20
    assert np.all(ds.y.values == 0.0)  # centres stay in the x–z plane


def test_fluid_output_is_cf_netcdf_on_cell_centres(case, tmp_path):
    run_case(case, tmp_path)
    ds = open_fluid(tmp_path)
    assert ds.attrs["Conventions"].startswith("CF-1.10")
    assert ds.p.dims == ("time", "z", "x") and ds.sizes["time"] == 7
    for name, unit in [("u", "m s-1"), ("w", "m s-1"), ("p", "Pa"), ("porosity", "1"), ("x", "m"), ("z", "m")]:
        assert ds[name].attrs["units"] == unit and ds[name].attrs["long_name"]
    porosity = ds.porosity.values
    assert 0.05 <= porosity.min() and porosity.max() <= 1.0 and porosity.min() < 0.5  # a bed is there
    assert np.isfinite(ds.p.values).all()


def test_vtk_output_lists_every_snapshot(case, tmp_path):
    run_case(case, tmp_path)
    fluid = list(ET.parse(tmp_path / "fluid.pvd").getroot().iter("DataSet"))
    grid = ET.parse(tmp_path / fluid[-1].get("file")).getroot().find("RectilinearGrid/Piece")
    assert {a.get("Name") for a in grid.iter("DataArray")} >= {"velocity", "p", "porosity", "x", "z"}
    entries = list(ET.parse(tmp_path / "particles.pvd").getroot().iter("DataSet"))
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(list(np.arange(0.0, 0.0301, 0.005)))
    piece = ET.parse(tmp_path / entries[-1].get("file")).getroot().find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == "80"
    names = {a.get("Name") for a in piece.iter("DataArray")}
    assert {"diameter", "velocity", "angular_velocity", "Points"} <= names


def final_state(simulation):
    return {k: v for k, v in simulation.model.state_dict().items()}


def test_a_split_run_equals_an_unsplit_one_bit_for_bit(case, tmp_path):
    whole = run_case(case, tmp_path / "whole")
    first = case.model_copy(deep=True)
    first.time.end_time = 0.012  # not on a checkpoint or output time
    run_case(first, tmp_path / "split")
    rest = build_simulation(case, tmp_path / "split", restart=tmp_path / "split")
    assert rest.iteration == 1200
    rest.run()
    a, b = final_state(whole), final_state(rest)
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert whole.model.granular.rebuilds > 2
    assert any(key.startswith("fluid/") for key in a)  # the fluid restarts bit-for-bit too
    with open_particles(tmp_path / "whole") as x, open_particles(tmp_path / "split") as y:
        assert np.array_equal(x.time.values, y.time.values)
        assert np.array_equal(x.x.values, y.x.values) and np.array_equal(x.omega_y.values, y.omega_y.values)
    with open_fluid(tmp_path / "whole") as x, open_fluid(tmp_path / "split") as y:
        assert np.array_equal(x.p.values, y.p.values) and np.array_equal(x.porosity.values, y.porosity.values)


def test_ctrl_c_writes_a_checkpoint_to_continue_from(case, tmp_path):
    simulation = build_simulation(case, tmp_path)

    def interrupt(sim):
        if sim.iteration == 700:
            raise KeyboardInterrupt

    simulation.callbacks["interrupt"] = Callback(interrupt, IterationInterval(700))
    with pytest.raises(KeyboardInterrupt):
        simulation.run()
    header, _ = read_checkpoint(latest_checkpoint(tmp_path))
    assert header["iteration"] == 700
    with open_particles(tmp_path) as ds:
        assert ds.sizes["time"] == 2  # t = 0 and 0.005 s, all flushed


def test_an_unstable_run_stops_naming_the_grain_and_keeps_the_last_good_checkpoint(case, tmp_path):
    simulation = build_simulation(case, tmp_path)

    def poison(sim):
        if sim.iteration == 1500:
            grains = sim.model.granular
            v = grains.velocities()
            v[42, 2] = np.nan
            grains.v.assign(v)

    simulation.callbacks["poison"] = Callback(poison, IterationInterval(1500))
    # the column is shared by all grains, so there the bad grain has spoilt the others by the check;
    # the grids are local
    expected = r"grain \d+ has a non-finite state .*other grains too" if case.coupling.fluid == "column" else "grain 42 has a non-finite state"
    with pytest.raises(InstabilityError, match=expected) as error:
        simulation.run()
    assert error.value.time == pytest.approx(0.016)
    header, state = read_checkpoint(latest_checkpoint(tmp_path))
    assert header["time"] == pytest.approx(0.01) and error.value.checkpoint == latest_checkpoint(tmp_path)
    assert np.isfinite(state["grains/v"]).all()
    assert all(np.isfinite(v).all() for k, v in state.items() if k.startswith("fluid/"))  # every fluid array, either discretisation
    with xr.open_dataset(tmp_path / "particles.nc") as ds:
        assert np.isfinite(ds.w.values).all() and ds.sizes["time"] == 4


def test_a_track_written_every_step_equals_the_snapshots_at_their_times(case, tmp_path):
    from wavebed.config import set_value
    from wavebed.output.netcdf import open_tracks

    tracked = set_value(set_value(case, "output.tracks.grains", [20, 55]), "output.tracks.surface_near", [0.02])
    tracked = set_value(tracked, "output.tracks.interval", case.time.dt)
    run_case(tracked, tmp_path)
    with open_tracks(tmp_path) as tracks, open_particles(tmp_path) as ds:
        assert tracks.sizes["time"] == round(case.time.end_time / case.time.dt) + 1
        particles = tracks.particle.values
        assert list(particles[:2]) == [20, 55] and ds.fixed.values[particles[2]] == 0
        surface = particles[2]
        near = np.flatnonzero((ds.fixed.values == 0) & (np.abs(ds.x.values[0] - 0.02) <= 2e-3))
        assert ds.z.values[0, surface] == ds.z.values[0, near].max()  # the highest grain there
        at = np.searchsorted(tracks.time.values, ds.time.values - 1e-12)
        assert np.allclose(tracks.time.values[at], ds.time.values, rtol=0, atol=1e-12)
        for name in ("x", "z", "u", "w", "omega_y", "image"):
            assert np.array_equal(tracks[name].values[at], ds[name].values[:, particles]), name


def test_tracks_of_a_bad_grain_are_refused_naming_the_key(case, tmp_path):
    from wavebed.config import set_value
    from wavebed.errors import CaseFileError

    with pytest.raises(CaseFileError, match=r"output.tracks.grains = \[500\]: grains \[500\] do not exist; allowed: 0 to 79"):
        build_simulation(set_value(case, "output.tracks.grains", [500]), tmp_path)


def test_a_run_in_a_log_file_reports_its_progress_every_tenth(tmp_path, capsys):
    """Off a terminal (a log file, a batch job) a run prints a line every 10 % of its simulated
    time, up to 100 % and no further; no bar escapes into the log."""
    case = small_case(tmp_path)
    make_bed(case)
    run_case(case, tmp_path / "out", progress=True)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("t = ")]
    shares = [int(line.split("(")[1].split("%")[0]) for line in lines]
    assert shares == sorted(shares) and shares[-1] == 100 and 5 <= len(shares) <= 10, lines
    assert all(" steps/s" in line for line in lines)
