"""On a GPU (skipped without one): the same cases on CUDA as on the CPU. Atomic adds sum forces in
another order there, so the results agree to round-off over a short run, not to the bit."""

import numpy as np
import pytest
import warp as wp

from conftest import small_case
from wavebed.bed import make_bed
from wavebed.run import run_case

pytestmark = pytest.mark.skipif(not wp.is_cuda_available(), reason="no CUDA device here")

CASES = {
    "in_bed": {},
    "column": {"coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel", "velocity_amplitude": 0.5, "period": 0.5}},
    "column_3d": {"domain": {"length": 0.02, "width": 0.012, "height": 0.05}, "grains": {"count": None, "layers": 4},
                  "coupling": {"fluid": "column"}, "forcing": {"kind": "tunnel", "velocity_amplitude": 0.5, "period": 0.5}},
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_case_on_cuda_gives_the_cpu_numbers_to_round_off(name, tmp_path):
    case = small_case(tmp_path, bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, time={"end_time": 0.002},
                      output={"formats": ["netcdf"]}, **CASES[name])
    make_bed(case)
    results = {}
    for device in ("cpu", "cuda"):
        run = run_case(case.model_copy(update={"device": device}), tmp_path / device)
        results[device] = run.model.state_dict()
    for key in ("grains/x", "grains/v"):
        assert np.allclose(results["cuda"][key], results["cpu"][key], rtol=0, atol=1e-9), key
