"""Signals and restarts that keep data: a run stopped by Ctrl-C or SIGTERM at any moment, then
continued, equals the unbroken run to the bit; a kill -9 duplicates nothing; a folder holding a run
is not overwritten unasked; a damaged output file does not block a restart."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import small_case
from wavebed.bed import make_bed
from wavebed.cli import main
from wavebed.errors import InstabilityError
from wavebed.output.checkpoint import latest_checkpoint, read_checkpoint
from wavebed.output.netcdf import open_fluid, open_particles
from wavebed.output.vtk import read_pvd
from wavebed.presets import render_case
from wavebed.run import run_case

# long enough (several seconds of stepping) for a signal to land inside the stepping
END_TIME = 1.0


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("signals")
    case = small_case(tmp, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, time={"end_time": END_TIME},
                      output={"interval": 0.01, "formats": ["netcdf", "vtk"], "checkpoint": {"interval": 0.2}})
    make_bed(case)
    path = tmp / "case.toml"
    path.write_text(render_case(case))
    run_case(case, tmp / "unbroken")
    return path


def wavebed(*argv):
    return subprocess.Popen([sys.executable, "-m", "wavebed.cli", *map(str, argv)], stderr=subprocess.PIPE, text=True)


def wait_for_stepping(output, process, started, timeout=120.0):
    """Until the run has opened its output (inside the stepping loop's signal handling), or ended."""
    path = output / "particles.nc"
    deadline = time.monotonic() + timeout
    while process.poll() is None and not (path.exists() and path.stat().st_mtime >= started):
        assert time.monotonic() < deadline, "the run did not start"
        time.sleep(0.02)


def stop(case_file, output, number, delay, *restart):
    started = time.time() - 0.01
    process = wavebed("run", case_file, "-o", output, "-q", *restart)
    wait_for_stepping(output, process, started)
    time.sleep(delay)
    process.send_signal(number)
    _, err = process.communicate(timeout=120)
    return process.returncode, err


def assert_same_output(a, b):
    with open_particles(a) as x, open_particles(b) as y:
        assert np.array_equal(x.time.values, y.time.values)
        for name in ("x", "z", "u", "w", "omega_y", "image"):
            assert np.array_equal(x[name].values, y[name].values), name
    with open_fluid(a) as x, open_fluid(b) as y:
        assert np.array_equal(x.p.values, y.p.values) and np.array_equal(x.u.values, y.u.values)
    assert [t for t, _ in read_pvd(a / "particles.pvd")] == [t for t, _ in read_pvd(b / "particles.pvd")]


def test_sigint_and_sigterm_at_random_moments_then_restart_give_the_unbroken_run(case_file, tmp_path):
    rng = np.random.default_rng()
    output = tmp_path / "broken"
    code, err = stop(case_file, output, signal.SIGINT, rng.uniform(0.0, 1.0))
    if code == 0:
        pytest.skip("the run ended before the signal (a very fast machine)")
    assert code == 130 and "SIGINT: stopped at t =" in err and "checkpoint written" in err and "Traceback" not in err, err
    header, state = read_checkpoint(latest_checkpoint(output))
    # the checkpoint's clock is its state's: the interrupt waited for the chunk of steps to end
    assert header["iteration"] == int(state["coupling/iteration"])
    code, err = stop(case_file, output, signal.SIGTERM, rng.uniform(0.0, 1.0), "--restart")
    assert code in (143, 0), err
    if code == 143:
        assert "SIGTERM: stopped at t =" in err and "Traceback" not in err
    process = wavebed("run", case_file, "-o", output, "-q", "--restart")
    _, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    assert_same_output(case_file.parent / "unbroken", output)


def test_a_kill_minus_9_before_the_first_periodic_checkpoint_duplicates_no_record(case_file, tmp_path):
    output = tmp_path / "killed"
    started = time.time() - 0.01
    process = wavebed("run", case_file, "-o", output, "-q")
    wait_for_stepping(output, process, started)
    time.sleep(0.3)
    process.kill()
    process.communicate(timeout=60)
    header, _ = read_checkpoint(latest_checkpoint(output))
    assert header["iteration"] == 0  # only the t = 0 checkpoint
    process = wavebed("run", case_file, "-o", output, "-q", "--restart")
    _, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    assert_same_output(case_file.parent / "unbroken", output)


def test_a_fresh_run_does_not_overwrite_another_run_unasked(case_file, tmp_path, capsys):
    import shutil

    output = tmp_path / "held"
    shutil.copytree(case_file.parent / "unbroken", output)
    before = (output / "particles.nc").read_bytes()
    assert main(["run", str(case_file), "-o", str(output), "-q", "--end-time", "0.02 s"]) == 2
    err = capsys.readouterr().err
    assert "holds another run" in err and "--overwrite" in err and "--restart" in err
    assert (output / "particles.nc").read_bytes() == before
    assert main(["run", str(case_file), "-o", str(output), "-q", "--end-time", "0.02 s", "--overwrite"]) == 0
    with open_particles(output) as ds:
        assert ds.time.values[-1] == pytest.approx(0.02)
    # the older run's later checkpoints are gone, so --restart cannot resume them
    header, _ = read_checkpoint(latest_checkpoint(output))
    assert header["time"] == pytest.approx(0.02)


def test_a_damaged_particle_file_is_set_aside_and_rewritten_on_restart(case_file, tmp_path, capsys):
    output = tmp_path / "damaged"
    assert main(["run", str(case_file), "-o", str(output), "-q", "--end-time", "0.3 s"]) == 0
    path = output / "particles.nc"
    path.write_bytes(path.read_bytes()[:2000])
    assert main(["run", str(case_file), "-o", str(output), "-q", "--restart"]) == 0
    err = capsys.readouterr().err
    assert "particles.nc could not be read" in err and "moved to particles.nc.damaged" in err
    assert (output / "particles.nc.damaged").exists()
    with open_particles(output) as ds, open_particles(case_file.parent / "unbroken") as whole:
        later = whole.time.values >= 0.3 - 1e-9
        assert ds.time.values[0] == pytest.approx(0.3)  # from the last good checkpoint on
        assert np.array_equal(ds.x.values, whole.x.values[later])


def test_the_last_good_checkpoint_is_mentioned_only_when_there_is_one(case_file, monkeypatch, capsys):
    import wavebed.bed

    def unstable(*args, **kwargs):
        raise InstabilityError("t = 0.1 s (step 10000): grain 3 has a non-finite state", time=0.1, iteration=10000, quantity="NaN", index=3)

    monkeypatch.setattr(wavebed.bed, "settle", unstable)
    assert main(["bed", str(case_file), "-q", "-o", str(case_file.parent / "other_bed.nc")]) == 3
    err = capsys.readouterr().err
    assert "grain 3 has a non-finite state" in err and "checkpoint" not in err
