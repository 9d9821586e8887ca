"""The benchmark scripts stay runnable (short mode); their figures are not checked here."""

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).parents[2] / "benchmarks").glob("*.py"))
SLOW = {
    "reproduce_wall_time": "it times two whole quick reproductions (about 2½ min); the docs test runs that pipeline (docs/tutorial.md)",
    "ranks_coupled": "it times two coupled presets on 1 and 2 MPI ranks (30 s); tests/parallel runs them coupled on 2 and 3 ranks",
}
"""Benchmarks whose short mode is still too long for the default suite, and why."""


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.stem in SLOW else p for p in BENCHMARKS],
                         ids=[p.stem for p in BENCHMARKS])
def test_benchmark_runs_short(path):
    options = ["--repeats", "1"] if ("lammps" in path.stem or "wave_period" in path.stem or "3d" in path.stem) else []
    options += ["--bed", "settled"] if path.stem == "dem_3d" else []  # the settled bed takes the falling one's path, and settles it first
    options += ["--repeats", "2"] if path.stem == "column_vs_yade" else []  # its repeats take another path
    result = subprocess.run([sys.executable, str(path), "--short", *options], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "ratio" in result.stdout


def test_the_gpu_script_runs_on_the_cpu_at_small_n():
    script = Path(__file__).parents[2] / "benchmarks" / "gpu.sh"
    result = subprocess.run(["bash", str(script), "--device", "cpu", "--grains", "2000"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "p-steps/s" in result.stdout and "devices:" in result.stdout
