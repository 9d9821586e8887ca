"""Clear water (``grains.count = 0``): a column case run from its case file with no grain, as a
user runs it, against Stokes' second problem (Stokes 1851; Schlichting, Boundary-Layer Theory,
§5.3), the closed form computed here:

    u = U₁ [sin ωt − e^{−z/δ} sin(ωt − z/δ)],  δ = √(2ν/ω),  τ₀ = √2 ρνU₁/δ sin(ωt + π/4).
"""

import math

import numpy as np
import pytest

from wavebed.cli import main
from wavebed.config import load_case, set_value
from wavebed.errors import CaseFileError
from wavebed.output.netcdf import open_fluid, open_particles
from wavebed.presets import preset_case

RHO, NU, U1, PERIOD = 1000.0, 1.0e-6, 0.5, 5.0


def _harmonic(time, values, omega):
    basis = np.stack([np.sin(omega * time), np.cos(omega * time), np.ones_like(time)], axis=1)
    (a, b, _), *_ = np.linalg.lstsq(basis, values, rcond=None)
    return np.hypot(a, b), np.arctan2(b, a)


@pytest.fixture(scope="module")
def clear_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("clear")
    case = folder / "clear.toml"
    assert main(["init", "tunnel-clear-water", str(case)]) == 0
    assert main(["run", str(case), "-o", str(folder / "out"), "-q"]) == 0
    return folder


def test_the_laminar_layer_of_clear_water_is_stokes(clear_run, capsys):
    """Ten periods of the tunnel-clear-water preset; the last one's fluid.nc against the closed
    form. Asked: the floor shear's amplitude within 0.5 % and its 45° lead within 0.5°; the
    profiles within 0.5 % of U₁ (RMS over z < 5δ and the period). After ten periods the start
    from rest has died away to 0.2 %."""
    with open_fluid(clear_run / "out") as fluid:
        time, z = fluid.time.values, fluid.z.values
        last = time >= time[-1] - PERIOD + 0.05
        u, tau = fluid.u.values[last, :, 0], fluid.floor_shear_stress.values[last, 0]
        assert fluid.floor_shear_stress.attrs["units"] == "Pa"
    t, omega = time[last], 2.0 * math.pi / PERIOD
    delta = math.sqrt(2.0 * NU / omega)
    exact = U1 * (np.sin(omega * t)[:, None] - np.exp(-z / delta) * np.sin(omega * t[:, None] - z / delta))
    layer = z < 5.0 * delta
    assert np.sqrt(np.mean((u[:, layer] - exact[:, layer]) ** 2)) < 0.005 * U1
    amplitude, phase = _harmonic(t, tau, omega)
    assert amplitude == pytest.approx(math.sqrt(2.0) * RHO * NU * U1 / delta, rel=0.005)
    assert math.degrees(phase) == pytest.approx(45.0, abs=0.5)
    with open_particles(clear_run / "out") as particles:
        assert particles.sizes["particle"] == 0  # a plane floor: no grain at all

    # wavebed analyze says the same, and draws it
    capsys.readouterr()
    assert main(["analyze", str(clear_run / "out")]) == 0
    printed = capsys.readouterr().out
    stokes = math.sqrt(2.0) * RHO * NU * U1 / delta
    assert f"{stokes:.4g} Pa, leading by 45 deg" in printed and "leading the free stream by 45.0 deg" in printed
    assert (clear_run / "out" / "figures" / "boundary_layer.png").stat().st_size > 20_000


def test_clear_water_over_fixed_roughness_runs_turbulent(tmp_path):
    """The tunnel preset's own floor of fixed hemispheres, its grains taken out, under the mixing
    length: one period runs with the same output, and the bed shear at the roughness tops is
    above the laminar one (a turbulent layer over a rough floor)."""
    from wavebed.analysis.flow import clear_water_flow
    from wavebed.analysis.runs import bed_surface
    from wavebed.presets import render_case

    data = preset_case("tunnel").model_dump(mode="json", exclude_none=True)
    data["grains"] = {"count": 0}
    data["time"].update(dt=1e-3, end_time=PERIOD)
    data["coupling"]["fluid_every"] = 1
    data["bed"]["file"] = "rough.bed.nc"
    from wavebed.config import case_from_dict

    (tmp_path / "rough.toml").write_text(render_case(case_from_dict(data, "test"), "clear water over the tunnel's floor"))
    assert main(["run", str(tmp_path / "rough.toml"), "-o", str(tmp_path / "out"), "-q"]) == 0
    with open_particles(tmp_path / "out") as particles, open_fluid(tmp_path / "out") as fluid:
        assert int(particles.fixed.sum()) == particles.sizes["particle"] == 20  # the floor's hemispheres, 0.04 m / 2 mm
        level = bed_surface(particles)
        assert level == pytest.approx(1e-3)  # their tops, d/2 above the floor
        flow = clear_water_flow(fluid.load(), level)
    assert flow.bed_shear_amplitude > 1.5 * flow.stokes_bed_shear_amplitude
    assert 0.0 < flow.bed_shear_lead < 45.0


def test_clear_water_needs_a_fluid_that_runs_alone():
    """No grain and the paper's in-bed grid (which only sits in a bed), or no fluid at all: one
    line naming the keys; layers that give no grain point to count = 0."""
    case = preset_case("tunnel")
    for key, value in (("coupling.fluid", "in_bed"), ("coupling.mode", "none")):
        data = set_value(case, key, value).model_dump(mode="json", exclude_none=True)
        data["grains"] = {"count": 0}
        from wavebed.config import case_from_dict

        with pytest.raises(CaseFileError, match=r"grains.count = 0 \(clear water\) needs a fluid to run") as error:
            case_from_dict(data, "test")
        assert "\n" not in str(error.value)
    with pytest.raises(CaseFileError, match="grains.count = 0 runs clear water"):
        set_value(case, "grains.layers", 1e-6)


def test_clear_water_case_takes_the_fluid_s_time_step(tmp_path):
    """No contact to resolve: a step of 1 ms, 20 times the grains' contact time, is valid."""
    path = tmp_path / "clear.toml"
    assert main(["init", "tunnel-clear-water", str(path)]) == 0
    case = load_case(path)
    assert case.time.dt == 1e-3 and case.grains.count == 0
    with pytest.raises(CaseFileError, match="resolves the shortest contact"):
        set_value(set_value(case, "grains.count", 10), "bed.roughness", "hemispheres")
