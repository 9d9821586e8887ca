"""Regression: ``mpiexec -n N wavebed run`` writes the files a serial run writes, continues a
checkpoint of N ranks on M, and stops as a serial run does on bad input and on signals.

Expected values: the serial run of the same case (the files compared to the bit, for the reason in
test_grains_decomposed.py)."""

from __future__ import annotations

import shutil
import signal
import subprocess
import time

import numpy as np
import pytest
import xarray as xr

from launching import launch, mpiexec
from wavebed.output.checkpoint import read_header

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """A 3D bed of the oda1995-a-3d preset, 1 cm × 1 cm, its grains alone."""
    folder = tmp_path_factory.mktemp("case")
    launch(0, "-m", "wavebed.cli", "init", "oda1995-a-3d", str(folder / "case.toml"))
    text = (folder / "case.toml").read_text()
    text = text.replace('mode = "two_way"', 'mode = "none"').replace("end_time = 2.0", "end_time = 0.02")
    text = text.replace("ordered_sums = false", "ordered_sums = true")  # the serial run sums as the ranks do
    text = text.replace("length = 0.02", "length = 0.01").replace("width = 0.02", "width = 0.01")
    (folder / "case.toml").write_text(text)
    launch(0, "-m", "wavebed.cli", "bed", str(folder / "case.toml"), "-q")
    return folder / "case.toml"


def wavebed(ranks: int, *arguments: str, check: bool = True):
    return launch(ranks, "-m", "wavebed.cli", *arguments, check=check)


def same_particles(one, two) -> bool:
    with xr.open_dataset(one, decode_times=False) as a, xr.open_dataset(two, decode_times=False) as b:
        return a.sizes == b.sizes and all(np.array_equal(a[name].values, b[name].values) for name in a.variables)


def test_two_ranks_write_the_serial_files_and_three_continue_them(case, tmp_path):
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    wavebed(0, "run", str(case), "-o", str(serial), "-q")
    done = wavebed(2, "run", str(case), "-o", str(parallel), "-q")
    assert done.stdout.count("done:") == 1 and "on 2 ranks" in done.stdout, done.stdout
    # a bed this small is told, once, that one rank may be as fast
    assert done.stderr.count("grains a rank: below about 5,000 a rank") == 1, done.stderr
    assert same_particles(serial / "particles.nc", parallel / "particles.nc")
    last = sorted((serial / "checkpoints").glob("*.npz"))[-1].name
    with np.load(serial / "checkpoints" / last) as a, np.load(parallel / "checkpoints" / last) as b:
        assert all(np.array_equal(a[k], b[k]) for k in a.files if k != "header")
    for name in sorted(p.name for p in (serial / "vtk").iterdir()):
        assert (serial / "vtk" / name).read_bytes() == (parallel / "vtk" / name).read_bytes(), name
    wavebed(0, "run", str(case), "-o", str(serial), "--restart", "--end-time", "0.04", "-q")
    wavebed(3, "run", str(case), "-o", str(parallel), "--restart", "--end-time", "0.04", "-q")
    assert same_particles(serial / "particles.nc", parallel / "particles.nc")


def test_run_ranks_launches_mpiexec(case, tmp_path):
    done = wavebed(0, "run", str(case), "-o", str(tmp_path / "out"), "--ranks", "2", "-q")
    assert "on 2 ranks" in done.stdout


def test_a_rank_count_that_cannot_tile_the_box_is_one_line(case, tmp_path):
    # 5 ranks: 5 × 1 sub-boxes 2 mm wide, under the cut-off plus skin (half the processes of 10)
    failed = wavebed(5, "run", str(case), "-o", str(tmp_path / "out"), "-q", check=False)
    lines = [line for line in failed.stderr.splitlines() if line.startswith("error")]
    assert failed.returncode == 2 and len(lines) == 1, failed.stderr
    assert "5 ranks cannot tile the box 0.01 m × 0.01 m" in lines[0] and "4 ranks tile it, and at most 9 (3 × 3)" in lines[0], lines[0]


def test_a_command_other_than_run_is_refused_on_several_ranks(case):
    failed = wavebed(2, "check", str(case), check=False)
    assert failed.returncode == 2 and failed.stderr.count("error:") == 1 and "only `wavebed run`" in failed.stderr


def test_sigterm_under_mpiexec_checkpoints_and_the_run_continues(case, tmp_path):
    out = tmp_path / "out"
    command = [mpiexec(), "-n", "2", *launch_words("run", str(case), "-o", str(out), "--end-time", "5", "-q")]
    job = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "checkpoints").glob("*.npz")) and time.monotonic() < deadline:
        time.sleep(0.5)
    time.sleep(2.0)
    job.send_signal(signal.SIGTERM)
    _, stderr = job.communicate(timeout=120)
    assert job.returncode == 143, stderr
    assert stderr.count("SIGTERM: stopped at t =") == 1, stderr
    stopped = sorted((out / "checkpoints").glob("*.npz"))[-1]
    header = read_header(stopped)
    later = header["iteration"] * header["dt"] + 0.01
    wavebed(2, "run", str(case), "-o", str(out), "--restart", "--end-time", f"{later:.6f}", "-q")
    assert sorted((out / "checkpoints").glob("*.npz"))[-1] != stopped


def launch_words(*arguments: str) -> list[str]:
    import sys

    return [sys.executable, "-m", "wavebed.cli", *arguments]


@pytest.fixture(scope="module")
def tunnel(tmp_path_factory):
    """The tunnel-3d preset's sheet flow on a 6-layer bed, with every per-grain part of the water
    column on: velocity fluctuations (a random stream per grain), shear lift and added mass."""
    folder = tmp_path_factory.mktemp("tunnel")
    launch(0, "-m", "wavebed.cli", "init", "tunnel-3d", str(folder / "case.toml"))
    text = (folder / "case.toml").read_text()
    for old, new in (("layers = 40.0", "layers = 6.0"), ("lift_coefficient = 0.0", "lift_coefficient = 0.2"),
                     ("added_mass_coefficient = 0.0", "added_mass_coefficient = 0.5"),
                     ('velocity_fluctuations = "none"', 'velocity_fluctuations = "langevin"'),
                     ("end_time = 10.0", "end_time = 0.1"), ("interval = 0.078125", "interval = 0.05"),
                     ("ordered_sums = false", "ordered_sums = true")):
        assert old in text, old
        text = text.replace(old, new)
    (folder / "case.toml").write_text(text)
    launch(0, "-m", "wavebed.cli", "bed", str(folder / "case.toml"), "-q")
    return folder / "case.toml"


def test_coupled_to_the_column_two_and_three_ranks_give_the_serial_run(tunnel, tmp_path):
    """The column's deposits are summed exactly (fluid/exact_sums.py), so the coupled run is the
    serial one to the bit too, grains crossing sub-boxes with their fluctuations and springs."""
    serial = tmp_path / "serial"
    wavebed(0, "run", str(tunnel), "-o", str(serial), "-q")
    with xr.open_dataset(serial / "particles.nc", decode_times=False) as particles:
        x = particles.x.values
        crossed = int(((x[0] >= 0.01) != (x[-1] >= 0.01)).sum())
    assert crossed > 0, "no grain crossed between the two ranks' sub-boxes"
    for ranks in (2, 3):
        out = tmp_path / f"ranks{ranks}"
        wavebed(ranks, "run", str(tunnel), "-o", str(out), "-q")
        assert same_particles(serial / "particles.nc", out / "particles.nc"), ranks
        assert same_particles(serial / "fluid.nc", out / "fluid.nc"), ranks
    wavebed(0, "run", str(tunnel), "-o", str(serial), "--restart", "--end-time", "0.13", "-q")
    wavebed(3, "run", str(tunnel), "-o", str(tmp_path / "ranks2"), "--restart", "--end-time", "0.13", "-q")
    assert same_particles(serial / "particles.nc", tmp_path / "ranks2" / "particles.nc")
    assert same_particles(serial / "fluid.nc", tmp_path / "ranks2" / "fluid.nc")


def same_runs(serial, ranks) -> bool:
    return all(same_particles(serial / name, ranks / name) for name in ("particles.nc", "fluid.nc"))


@pytest.fixture(scope="module")
def grid_case(tunnel):
    """The tunnel on the extended grid (the column's per-grain parts off), with its serial run."""
    text = tunnel.read_text().replace('fluid = "column"', 'fluid = "grid"')
    for column_only in ("lift_coefficient = 0.2", "added_mass_coefficient = 0.5", 'velocity_fluctuations = "langevin"'):
        text = text.replace(column_only, "")
    case = tunnel.parent / "grid.toml"
    case.write_text(text)
    wavebed(0, "run", str(case), "-o", str(tunnel.parent / "grid-serial"), "-q")
    return case, tunnel.parent / "grid-serial"


@pytest.mark.parametrize("ranks", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_coupled_to_the_extended_grid_two_and_three_ranks_give_the_serial_run(grid_case, tmp_path, ranks):
    """Every rank holds the grid whole and solves the same pressure system; the grains' deposits
    (porosity, and the exchange's drag on the nodes) are summed exactly over the ranks, so the
    run is the serial one to the bit, and a 2-rank checkpoint continues on 3."""
    case, serial = grid_case
    out = tmp_path / f"ranks{ranks}"
    wavebed(ranks, "run", str(case), "-o", str(out), "-q")
    assert same_runs(serial, out), ranks
    if ranks == 2:
        continued = tmp_path / "serial"
        shutil.copytree(serial, continued)
        wavebed(0, "run", str(case), "-o", str(continued), "--restart", "--end-time", "0.13", "-q")
        wavebed(3, "run", str(case), "-o", str(out), "--restart", "--end-time", "0.13", "-q")
        assert same_runs(continued, out)


@pytest.fixture(scope="module")
def in_bed_case(tmp_path_factory):
    """The paper's 2D bed under its waves in the in-bed grid, 0.05 s, with its serial run."""
    folder = tmp_path_factory.mktemp("in_bed")
    case = folder / "case.toml"
    wavebed(0, "init", "oda1995-a", str(case))
    text = case.read_text()
    for old, new in (("end_time = 2.0", "end_time = 0.05"), ("ordered_sums = false", "ordered_sums = true")):
        assert old in text, old
        text = text.replace(old, new)
    case.write_text(text)
    wavebed(0, "bed", str(case), "-q")
    wavebed(0, "run", str(case), "-o", str(folder / "serial"), "-q")
    return case, folder / "serial"


@pytest.mark.parametrize("ranks", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_coupled_to_the_in_bed_grid_two_and_three_ranks_give_the_serial_run(in_bed_case, tmp_path, ranks):
    """The in-bed grid (cut along x only): its cells and faces take the grains' deposits
    exactly, on any number of ranks."""
    case, serial = in_bed_case
    wavebed(ranks, "run", str(case), "-o", str(tmp_path / "out"), "-q")
    assert same_runs(serial, tmp_path / "out"), ranks


def test_clear_water_is_refused_on_several_ranks_in_one_line(tmp_path):
    """No grain to spread: every rank would solve the same water column."""
    from wavebed.cli import main

    case = tmp_path / "clear.toml"
    assert main(["init", "tunnel-clear-water", str(case)]) == 0
    failed = wavebed(2, "run", str(case), "-o", str(tmp_path / "out"), "-q", check=False)
    assert failed.returncode == 2 and failed.stderr.count("error:") == 1, failed.stderr
    assert "grains.count = 0 (clear water) runs on one rank" in failed.stderr


def test_a_rank_that_dies_takes_the_job_down_and_the_checkpoints_stay_restartable(case, tmp_path):
    """SIGKILL to one rank (as the kernel's OOM killer sends): mpiexec ends the job with an error,
    and the run continues from its last checkpoint, on another number of ranks."""
    out = tmp_path / "out"
    command = [mpiexec(), "-n", "2", *launch_words("run", str(case), "-o", str(out), "--end-time", "5", "-q")]
    job = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list((out / "checkpoints").glob("*.npz"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    ranks = subprocess.run(["pgrep", "-f", f"wavebed.cli run {case} -o {out}"], capture_output=True, text=True).stdout.split()
    victim = max(int(pid) for pid in ranks if int(pid) != job.pid)
    subprocess.run(["kill", "-KILL", str(victim)])
    _, stderr = job.communicate(timeout=120)
    assert job.returncode != 0
    assert not list((out / "checkpoints").glob("*.tmp"))
    kept = sorted((out / "checkpoints").glob("*.npz"))[-1]
    header = read_header(kept)
    later = header["iteration"] * header["dt"] + 0.01
    wavebed(3, "run", str(case), "-o", str(out), "--restart", "--end-time", f"{later:.6f}", "-q")
    assert sorted((out / "checkpoints").glob("*.npz"))[-1] != kept


def test_a_sweep_runs_each_case_as_an_mpi_job_with_the_serial_numbers(tunnel, tmp_path):
    """``wavebed sweep --ranks-per-run 2``: each Dask task starts ``mpiexec -n 2 wavebed run`` and
    waits for it; the ranks give the serial run to the bit, so the table is the serial sweep's
    (its stepping time apart)."""
    sweep = ("sweep", str(tunnel), "--set", "time.end_time=0.06", "--workers", "1", "-q")
    wavebed(0, *sweep, "-o", str(tmp_path / "serial"))
    wavebed(0, *sweep, "-o", str(tmp_path / "ranks"), "--ranks-per-run", "2")
    with xr.open_dataset(tmp_path / "serial" / "summary.nc") as serial, xr.open_dataset(tmp_path / "ranks" / "summary.nc") as ranks:
        compared = [name for name in serial.data_vars if name != "wall_time_s"]
        assert len(compared) > 10 and all(serial[name].equals(ranks[name]) for name in compared)
        assert float(serial.net_transport.max()) != 0.0, "nothing moved: a test that cannot fail"
    assert not list((tmp_path / "ranks").glob(".*.case.toml")), "the jobs' case files are left behind"
