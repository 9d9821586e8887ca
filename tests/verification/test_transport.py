"""The transport formulas of the sheet-flow validation, against their published forms written out
here (Ribberink 1998; Nielsen 1992; Meyer-Peter & Müller 1948; Swart 1974; Soulsby & Whitehouse
1997) and a half-cycle mean integrated by quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from wavebed.physics.transport import QuasiSteady, half_cycle_means, sheet_layer_thickness, transport_formulas, transport_rate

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


QUASI_STEADY = [name for name in transport_formulas.names() if isinstance(transport_formulas[name], QuasiSteady)]


@pytest.mark.parametrize("name", QUASI_STEADY)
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


# --- every formula over a whole period, and SANTOSS (van der A et al. 2013) --------------------

from scipy.optimize import brentq, minimize_scalar  # noqa: E402

from wavebed.physics.transport import Sand, WaveCycle  # noqa: E402


def stokes2(u1, u2, period):
    """Second-order Stokes free stream u = U₁ sin ωt − U₂ cos 2ωt, velocity-skewed; U₂ < U₁/4 keeps
    one trough (at U₂ = U₁/4 the trough is flat to fourth order, beyond it splits in two)."""
    omega = 2 * math.pi / period
    return lambda t: u1 * np.sin(omega * t) - u2 * np.cos(2 * omega * t)


@pytest.mark.parametrize("name", transport_formulas.names())
def test_every_formula_carries_nothing_net_under_a_sine_and_onshore_under_skewed_coarse_sand(name):
    """A sine's crest and trough mirror each other: no net transport. Under a velocity-skewed flow
    over medium sand (no phase lag) every formula carries sand with the stronger crest."""
    sand = Sand(0.46e-3, S, NU, G)
    sine = transport_formulas[name].net_transport(WaveCycle.of(lambda t: 1.2 * np.sin(2 * math.pi * t / 7.5), 7.5), sand)
    assert sine.crest > 0.0 > sine.trough and abs(sine.net) < 1e-9 * sine.crest
    skewed = transport_formulas[name].net_transport(WaveCycle.of(stokes2(1.0, 0.2, 7.5), 7.5), sand)
    assert skewed.net > 0.05 * skewed.crest > 0.0


@pytest.mark.parametrize("name", QUASI_STEADY)
def test_a_quasi_steady_formulas_net_transport_is_the_quadrature_of_its_rate(name):
    velocity = stokes2(1.0, 0.2, 7.5)
    cycle = WaveCycle.of(velocity, 7.5, samples=2**14)
    u1 = 0.5 * (cycle.crest_velocity + cycle.trough_velocity)

    def rate(t):
        return transport_rate(name, np.array([velocity(t)]), u1, 7.5, D, S, NU, G)[0]

    exact = quad(rate, 0.0, 7.5, limit=400)[0] / 7.5
    assert transport_formulas[name].net_transport(cycle, Sand(D, S, NU, G)).net == pytest.approx(exact, rel=1e-3)


def santoss_by_hand(u1, u2, period, d50, d90):
    """van der A et al. (2013) written out again, eq. by eq., for u = U₁ sin ωt − U₂ cos 2ωt in a
    tunnel (no current, c_w = ∞), the flow's timings found by root-finding, not by sampling."""
    u = stokes2(u1, u2, period)
    du = lambda t: (2 * math.pi / period) * (u1 * math.cos(2 * math.pi * t / period) + 2 * u2 * math.sin(4 * math.pi * t / period))  # noqa: E731
    # zero crossings: u(0) = −U₂ < 0, so the up-crossing comes first, in the first quarter
    t_up = brentq(u, 0.0, period / 4)
    t_down = brentq(u, period / 4, 3 * period / 4)
    t_crest = brentq(du, t_up, t_down)
    t_trough = minimize_scalar(u, bounds=(t_down, t_up + period), method="bounded", options={"xatol": 1e-12}).x
    u_c, u_t = u(t_crest), -u(t_trough)
    T_c, T_t = t_down - t_up, period - (t_down - t_up)
    T_cu, T_tu = t_crest - t_up, t_trough - t_down
    u_hat = math.sqrt(2 * quad(lambda t: u(t) ** 2, 0, period, limit=200)[0] / period)  # eq. 8
    a_hat = u_hat * period / (2 * math.pi)  # eq. 9
    delta = (S - 1) * G * d50
    d_star = d50 * ((S - 1) * G / NU**2) ** (1 / 3)
    theta_cr = 0.3 / (1 + 1.2 * d_star) + 0.055 * (1 - math.exp(-0.02 * d_star))  # eq. 3
    mu = 6.0 if d50 <= 0.15e-3 else (1.0 if d50 >= 0.2e-3 else 6 - 5 * (d50 - 0.15e-3) / 0.05e-3)  # eq. A.2
    psi = (1.27 * max(u_c, u_t)) ** 2 / delta  # Appendix B
    m_eta = 0.55 if d50 <= 0.22e-3 else (1.0 if d50 >= 0.3e-3 else 0.55 + 0.45 * (d50 - 0.22e-3) / 0.08e-3)
    m_lambda = 0.73 if d50 <= 0.22e-3 else (1.0 if d50 >= 0.3e-3 else 0.73 + 0.27 * (d50 - 0.22e-3) / 0.08e-3)
    n_ripple = 1.0 if psi <= 190 else (0.0 if psi >= 240 else 0.5 * (1 + math.cos(math.pi * (psi - 190) / 50)))
    eta = a_hat * m_eta * n_ripple * (0.275 - 0.022 * psi**0.42)
    lam = a_hat * m_lambda * n_ripple * (1.97 - 0.44 * psi**0.21)
    ripple = 0.4 * eta**2 / lam if n_ripple > 0 else 0.0

    def f_w(x):  # eq. A.4 (and 21), x = excursion / roughness
        return 0.00251 * math.exp(5.21 * x**-0.19) if x > 1.587 else 0.3

    def k_s(k):  # eqs. A.3, A.5 with no current
        theta_mean = 0.25 * f_w(a_hat / k) * u_hat**2 / delta
        return max(d50, d50 * (mu + 6 * (theta_mean - 1))) + ripple

    k = brentq(lambda k: k_s(k) - k, d50 * 0.999 + ripple, 1.0, xtol=1e-16)
    f_c = f_w((2 * T_cu / T_c) ** 2.6 * a_hat / k)  # eq. 21
    f_t = f_w((2 * T_tu / T_t) ** 2.6 * a_hat / k)
    theta_c = 0.5 * f_c * (u_c / math.sqrt(2)) ** 2 / delta  # eqs. 10–17
    theta_t = 0.5 * f_t * (u_t / math.sqrt(2)) ** 2 / delta
    factor = 25.0 if d50 <= 0.15e-3 else (13.0 if d50 >= 0.2e-3 else 25 - 12 * (d50 - 0.15e-3) / 0.05e-3)  # eq. C.1
    height_c = eta if n_ripple > 0 else d50 * factor * 0.5 * f_c * u_c**2 / delta
    height_t = eta if n_ripple > 0 else d50 * factor * 0.5 * f_t * u_t**2 / delta
    w_s = NU / d50 * (math.sqrt(10.36**2 + 1.049 * d_star**3) - 10.36)  # Soulsby (1997)
    P_c = 8.2 * height_c / (2 * (T_c - T_cu) * w_s)  # eqs. 27–28, c_w = ∞
    P_t = 8.2 * height_t / (2 * (T_t - T_tu) * w_s)
    omega_c = 11 * max(theta_c - theta_cr, 0) ** 1.2 if theta_c > theta_cr else 0.0  # eq. 2
    omega_t = 11 * max(theta_t - theta_cr, 0) ** 1.2 if theta_t > theta_cr else 0.0
    omega_cc, omega_ct = (omega_c / P_c, (1 - 1 / P_c) * omega_c) if P_c > 1 else (omega_c, 0.0)  # eqs. 23–26
    omega_tt, omega_tc = (omega_t / P_t, (1 - 1 / P_t) * omega_t) if P_t > 1 else (omega_t, 0.0)
    phi = (math.sqrt(theta_c) * T_c * (omega_cc + T_c / (2 * T_cu) * omega_tc)
           - math.sqrt(theta_t) * T_t * (omega_tt + T_t / (2 * T_tu) * omega_ct)) / period  # eq. 1
    return phi * math.sqrt(delta * d50**2), {"phase_lag_crest": P_c, "phase_lag_trough": P_t, "ripple_height": eta, "roughness": k}


@pytest.mark.parametrize("u1, u2, period, d50", [
    (1.0, 0.2, 7.5, 0.28e-3),   # medium sand, sheet flow, no phase lag
    (1.2, 0.24, 5.0, 0.15e-3),    # fine sand: its crest's load partly left for the trough (P_c > 1)
    (0.35, 0.07, 5.0, 0.28e-3),  # a weak flow over ripples (ψ < 190)
    (0.64, 0.128, 5.0, 0.27e-3),  # between ripples and a flat bed (190 < ψ < 240)
])
def test_santoss_follows_its_equations_written_out_again(u1, u2, period, d50):
    """The registered formula against the equations of van der A et al. (2013), eqs. 1–28 and
    Appendices A–C, evaluated here independently (root-finding for the timings and roughness),
    within 1e-4: what separates them is the formula's sampling of the cycle (2¹⁶ samples)."""
    expected, parts = santoss_by_hand(u1, u2, period, d50, 1.25 * d50)
    got = transport_formulas["santoss2013"].net_transport(WaveCycle.of(stokes2(u1, u2, period), period, samples=2**16), Sand(d50, S, NU, G))
    assert got.net == pytest.approx(expected, rel=1e-4)
    for key, value in parts.items():
        assert got.details[key] == pytest.approx(value, rel=1e-4, abs=1e-12)


def test_santoss_phase_lag_turns_fine_sand_against_the_skewness():
    """van der A et al. (2013, §4–5; O'Donoghue & Wright 2004): under a strongly velocity-skewed,
    short-period flow, fine sand still aloft at the flow reversal is carried back by the trough,
    so the net transport falls well below the quasi-steady one, and can reverse; medium sand
    under the same flow has no phase lag and follows the skewness."""
    cycle = WaveCycle.of(stokes2(1.2, 0.24, 5.0), 5.0)
    fine, medium = Sand(0.15e-3, S, NU, G), Sand(0.28e-3, S, NU, G)
    santoss = transport_formulas["santoss2013"]
    fine_net, medium_net = santoss.net_transport(cycle, fine), santoss.net_transport(cycle, medium)
    assert fine_net.details["phase_lag_crest"] > 1.0 > medium_net.details["phase_lag_crest"]
    assert fine_net.net < 0.3 * transport_formulas["ribberink1998"].net_transport(cycle, fine).net
    assert medium_net.net > 0.0


def test_a_free_stream_with_two_crests_a_period_is_refused():
    twice = WaveCycle.of(lambda t: np.sin(4 * math.pi * t / 5.0), 5.0)
    with pytest.raises(ValueError, match="crosses zero upwards 2 times"):
        transport_formulas["santoss2013"].net_transport(twice, Sand(D, S, NU, G))
