"""The transport formulas of the sheet-flow validation, against their published forms written out
here (Ribberink 1998; Nielsen 1992; Meyer-Peter & Müller 1948; Swart 1974; Soulsby & Whitehouse
1997) and a half-cycle mean integrated by quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from wavebed.physics.transport import half_cycle_means, sheet_layer_thickness, transport_formulas, transport_rate

D, S, G, NU = 2.0e-3, 2.65, 9.81, 1.0e-6
U1, T = 1.5, 5.0


def swart(k_s):
    return min(0.3, math.exp(5.213 * (k_s / (U1 * T / (2 * math.pi))) ** 0.194 - 5.977))


def soulsby_whitehouse():
    d_star = D * ((S - 1) * G / NU**2) ** (1 / 3)
    return 0.30 / (1 + 1.2 * d_star) + 0.055 * (1 - math.exp(-0.020 * d_star))


EXPECTED = {
    # Φ at the crest, u = U1, from each paper's own form
    "ribberink1998": 11.0 * (0.5 * swart(D) * U1**2 / ((S - 1) * G * D) - soulsby_whitehouse()) ** 1.65,
    "nielsen1992": 12.0 * (0.5 * swart(2.5 * D) * U1**2 / ((S - 1) * G * D) - 0.05) * math.sqrt(0.5 * swart(2.5 * D) * U1**2 / ((S - 1) * G * D)),
    "meyer_peter_muller": 8.0 * (0.5 * swart(2.5 * D) * U1**2 / ((S - 1) * G * D) - 0.047) ** 1.5,
}


@pytest.mark.parametrize("name", transport_formulas.names())
def test_each_formula_at_the_crest_and_trough_and_below_its_threshold(name):
    scale = math.sqrt((S - 1) * G * D**3)
    rate = transport_rate(name, np.array([U1, -U1, 0.05]), U1, T, D, S, NU, G)
    assert rate[0] / scale == pytest.approx(EXPECTED[name], rel=1e-12)
    assert rate[1] == -rate[0]  # the same against the flow
    assert rate[2] == 0.0  # a weak flow moves nothing


def test_half_cycle_means_of_a_sine_equal_the_quadrature():
    """MPM under U₁ sin ωt: the mean over the positive half cycle is (2/T) ∫_0^{T/2} q dt."""
    times = (np.arange(4096) + 0.5) * T / 4096
    u = U1 * np.sin(2 * math.pi * times / T)
    positive, negative, net = half_cycle_means(times, transport_rate("meyer_peter_muller", u, U1, T, D, S), u)
    exact = quad(lambda t: transport_rate("meyer_peter_muller", np.array([U1 * math.sin(2 * math.pi * t / T)]), U1, T, D, S)[0], 0, T / 2, limit=200)[0] * 2 / T
    assert positive == pytest.approx(exact, rel=1e-4)
    assert negative == pytest.approx(-exact, rel=1e-4) and abs(net) < 1e-9 * exact


def test_sheet_layer_thickness_is_dohmen_janssens_13_theta_d():
    assert sheet_layer_thickness(1.0, D) == pytest.approx(13 * D)
