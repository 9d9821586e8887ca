"""Linear wave theory: dispersion, kinematics, phase, shoaling."""

import math

import numpy as np
import pytest
import warp as wp

from wavebed.fluid.in_bed_kernels import Wave, wave_pressure, wave_velocity
from wavebed.fluid.in_bed import LinearWave
from wavebed.physics import waves


@pytest.mark.parametrize("depth, period, expected", [(0.05, 2.0, 1.389), (0.5, 4.0, 8.673)])
def test_dispersion_gives_the_papers_wavelengths(depth, period, expected):
    # MODEL.md §2: the paper's 138.9 cm for case A; 8.673 m for case B
    assert waves.wavelength(depth, period) == pytest.approx(expected, rel=1e-3)


def test_dispersion_is_solved_to_round_off_for_every_kh():
    for depth in np.geomspace(1e-3, 1e3, 25):
        for period in (0.5, 2.0, 8.0):
            k = waves.wavenumber(depth, period)
            omega = 2 * math.pi / period
            assert omega**2 == pytest.approx(9.81 * k * math.tanh(k * depth), rel=1e-12)


def test_deep_and_shallow_water_limits():
    # L0 = g T²/2π in deep water; L = T √(g h) in shallow water (Dean & Dalrymple 1991, ch. 3)
    assert waves.wavelength(100.0, 2.0) == pytest.approx(9.81 * 4 / (2 * math.pi), rel=1e-9)
    assert waves.wavelength(0.01, 20.0) == pytest.approx(20.0 * math.sqrt(9.81 * 0.01), rel=1e-3)


def test_shoaling_coefficient_matches_the_tabulated_value():
    # Coastal Engineering Manual table II-1-2 / Dean & Dalrymple: h/L0 = 0.1 gives K_s = 0.932; deep water 1
    period = 4.0
    l0 = 9.81 * period**2 / (2 * math.pi)
    assert waves.shoaling_coefficient(0.1 * l0, period) == pytest.approx(0.932, abs=0.002)
    assert waves.shoaling_coefficient(5.0 * l0, period) == pytest.approx(1.0, abs=1e-6)


def test_kinematics_satisfy_continuity_and_linear_momentum():
    H, h, T = 0.02, 0.5, 4.0
    x, z, t, e = 0.3, 0.2, 0.7, 1e-6
    def u(x, z, t):
        return waves.orbital_velocity(x, z, t, H, h, T)

    def p(x, z, t):
        return waves.dynamic_pressure(x, z, t, H, h, T)

    divergence = (u(x + e, z, t)[0] - u(x - e, z, t)[0] + u(x, z + e, t)[1] - u(x, z - e, t)[1]) / (2 * e)
    assert abs(divergence) < 1e-7
    dudt = (u(x, z, t + e)[0] - u(x, z, t - e)[0]) / (2 * e)
    dpdx = (p(x + e, z, t) - p(x - e, z, t)) / (2 * e)
    assert dudt == pytest.approx(-dpdx / 1000.0, rel=1e-5)
    # the paper's phase: a crest passes x = 0 at t = 0
    assert waves.surface_elevation(0.0, 0.0, H, h, T) == pytest.approx(H / 2)
    assert u(0.0, h, 0.0)[0] > 0 and p(0.0, 0.0, 0.0) > 0


def test_the_kernels_wave_is_the_modules_wave():
    H, h, T, bed = 0.05, 0.05, 2.0, 0.012
    wave = LinearWave(H, T, h, bed)
    out = wp.zeros(3, dtype=wp.float64)

    @wp.kernel
    def sample(w: Wave, x: wp.float64, z: wp.float64, out: wp.array(dtype=wp.float64)):
        v = wave_velocity(w, x, z)
        out[0] = v[0]
        out[1] = v[2]
        out[2] = wave_pressure(w, x, z)

    for x, z, t in [(0.03, 0.015, 0.2), (0.17, 0.05, 1.3)]:
        shape = wave.struct()
        shape.time = t
        wp.launch(sample, dim=1, inputs=[shape, x, z], outputs=[out])
        u, w = waves.orbital_velocity(x, z - bed, t, H, h, T)
        p = waves.dynamic_pressure(x, z - bed, t, H, h, T)
        assert np.allclose(out.numpy(), [u, w, p], rtol=1e-12)


def test_breaking_is_warned_by_mccowans_limit():
    assert waves.breaking_warning(0.05 * 1.389, 0.05) is not None  # the paper's H/L = 1/20 at h = 5 cm
    assert waves.breaking_warning(1.389 / 100, 0.05) is None
