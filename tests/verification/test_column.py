"""Verification of the water column (1DV) without grains: closed forms and published experiments.

Each expected value is computed here from its source, independently of the column code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.physics import closures
from wavebed.physics.forcing import oscillation, steady, with_current

NU = 1.0e-6
RHO = 1000.0


def harmonic(times: np.ndarray, values: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude and phase (of a sin ωt + b cos ωt = A sin(ωt + φ)) of the first harmonic, by least squares."""
    basis = np.stack([np.sin(omega * times), np.cos(omega * times)], axis=1)
    (a, b), *_ = np.linalg.lstsq(basis, values, rcond=None)
    return np.hypot(a, b), np.arctan2(b, a)


def run_periods(model: ColumnModel, period: float, steps_per_period: int, periods: int, every: int = 1):
    """Spin up for ``periods`` periods, then record the last one: times, u profiles, floor stresses."""
    dt = period / steps_per_period
    end = model.run(dt, steps_per_period * periods)
    times, profiles, stresses = [], [], []

    def record(time):
        times.append(time)
        profiles.append(model.velocity())
        stresses.append(model.floor_shear_stress())

    model.run(dt, steps_per_period, end, every=every, callback=record)
    return np.array(times), np.array(profiles), np.array(stresses)


def test_stokes_second_problem_amplitude_phase_and_wall_shear():
    """Laminar oscillatory flow over a smooth wall (Stokes 1851; Schlichting, Boundary-Layer Theory,
    §5.3): u = U₀[sin ωt − e^{−z/δ} sin(ωt − z/δ)], δ = √(2ν/ω); τ_0 = √2 ρνU₀/δ sin(ωt + π/4).
    Asked: amplitude within 1 % of U₀ and phase within 1° at every height, the wall shear's 45° lead
    within 1°."""
    period, velocity = 2.0, 0.1
    omega = 2.0 * math.pi / period
    delta = math.sqrt(2.0 * NU / omega)
    faces = stretched_faces(15.0 * delta, delta / 30.0)
    model = ColumnModel(ColumnSettings(faces=tuple(faces), area=1.0, closure="laminar"), oscillation("sine", period, velocity))
    times, profiles, stresses = run_periods(model, period, 2000, 4, every=10)
    z = model.centres
    exact = velocity * (np.sin(omega * times)[:, None] - np.exp(-z / delta) * np.sin(omega * times[:, None] - z / delta))
    amplitude, phase = harmonic(times, profiles, omega)
    exact_amplitude, exact_phase = harmonic(times, exact, omega)
    assert np.max(np.abs(amplitude - exact_amplitude)) < 0.01 * velocity
    assert np.degrees(np.max(np.abs(phase - exact_phase))) < 1.0
    stress_amplitude, lead = harmonic(times, stresses, omega)
    assert stress_amplitude == pytest.approx(math.sqrt(2.0) * RHO * NU * velocity / delta, rel=0.01)
    assert np.degrees(lead) == pytest.approx(45.0, abs=1.0)


def steady_state(settings: ColumnSettings, forcing, *, dt: float, steps: int) -> ColumnModel:
    model = ColumnModel(settings, forcing)
    model.run(dt, steps)
    return model


def test_couette_flow_under_a_driving_stress():
    """Plane Couette flow (Schlichting §5.1): a stress τ on the top of a layer of depth h over a
    wall gives u = τ z/(ρν). Asked: within 0.1 % at every centre."""
    h, stress = 0.01, 1.0e-3
    faces = stretched_faces(h, h / 50)
    model = steady_state(
        ColumnSettings(faces=tuple(faces), area=1.0, closure="laminar", top_stress=stress), steady(), dt=2.0, steps=2000
    )
    exact = stress * model.centres / (RHO * NU)
    assert np.max(np.abs(model.velocity() - exact)) < 1.0e-3 * exact.max()
    assert model.floor_shear_stress() == pytest.approx(stress, rel=1e-6)


def test_poiseuille_flow_of_a_half_channel():
    """Pressure-driven laminar flow between a wall and a free-slip plane (half of plane Poiseuille
    flow, Schlichting §5.2): u = (G/2ν)(2hz − z²) for G = −(1/ρ) dp/dx. Asked: within 0.1 %."""
    h, gradient = 0.01, -1.0e-2  # dp/dx [Pa/m]
    faces = stretched_faces(h, h / 50)
    forcing = with_current(steady(), pressure_gradient=gradient, density=RHO)
    model = steady_state(ColumnSettings(faces=tuple(faces), area=1.0, closure="laminar"), forcing, dt=2.0, steps=2000)
    z = model.centres
    exact = (-gradient / RHO) / (2.0 * NU) * (2.0 * h * z - z * z)
    # second-order finite volumes: the cell-centre error is (Δz²/8) u'' relative to u ~ h² u''/2
    assert np.max(np.abs(model.velocity() - exact)) < 1.0e-3 * exact.max()
    assert model.floor_shear_stress() == pytest.approx(-gradient * h, rel=1e-6)


@pytest.mark.parametrize(
    "closure, tolerance",
    [
        # Prandtl's mixing length with the rough-wall law: the log law within 5 % (the figure)
        ("mixing_length", 0.05),
        # Wilcox's k–ω with his rough-wall ω: its roughness function gives z₀ ≈ k_s/35 instead of
        # Nikuradse's k_s/30 (measured here), 6 % above the log law at z = 2 k_s and falling with height
        ("k_omega", 0.07),
    ],
)
def test_rough_open_channel_log_law(closure, tolerance):
    """Uniform open-channel flow down a slope S over a fully rough bed (Nikuradse 1933): between
    z = 2 k_s and 0.2 h, u = (u*/κ) ln(1 + z/z₀), u* = √(g h S), κ = 0.41, z₀ = k_s/30. Here
    h = 0.3 m, S = 1.6e-3, k_s = 5 mm: k_s⁺ = u* k_s/ν ≈ 340, fully rough. Also the floor stress
    balances the weight, τ_0 = ρ g h S, to 1e-6."""
    h, slope, ks, g = 0.3, 1.6e-3, 5.0e-3, 9.81
    u_star = math.sqrt(g * h * slope)
    faces = stretched_faces(h, 0.01, first_cell=ks / 300, stretching=1.08)
    forcing = with_current(steady(), bed_slope=slope)
    model = ColumnModel(ColumnSettings(faces=tuple(faces), area=1.0, closure=closure, floor_roughness=ks), forcing, gravity=g)
    model.run(0.05, 16000)
    z, u = model.centres, model.velocity()
    assert model.floor_shear_stress() == pytest.approx(RHO * g * h * slope, rel=1e-6)
    region = (z > 2 * ks) & (z < 0.2 * h)
    log_law = u_star / 0.41 * np.log(1.0 + z[region] / (ks / 30.0))
    assert np.max(np.abs(u[region] / log_law - 1.0)) < tolerance
    slope_fit = np.polyfit(np.log(z[region]), u[region], 1)[0]
    assert u_star / slope_fit == pytest.approx(0.41, rel=0.07)


def test_rough_turbulent_oscillatory_boundary_layer_jensen_test_13():
    """Jensen, Sumer & Fredsøe (1989), J. Fluid Mech. 206, 265, test 13: a rough wall (sand paper,
    k_s = 0.84 mm) in an oscillating water tunnel, U₀ = 2 m/s, T = 9.72 s (a/k_s ≈ 3700,
    Re = 6e6), half-depth 0.145 m. The friction factor f_w = 2 τ_max/(ρ U₀²) is compared with
    Swart (1974), f_w = exp(5.213 (k_s/a)^0.194 − 5.977) = 0.0073, and Soulsby (1997),
    f_w = 1.39 (a/z₀)^−0.52 = 0.0033: the two empirical laws differ by 2.2× here, and the band
    accepted is that spread, from 0.9 × Soulsby to 1.1 × Swart. The bed shear leads the free stream
    by 10–20° in rough turbulent flow at a/k_s ~ 10³–10⁴ (Jensen et al. 1989, fig. 17; Fredsøe &
    Deigaard 1992, fig. 2.12); accepted 8–25°."""
    period, velocity, ks = 9.72, 2.0, 0.84e-3
    omega = 2.0 * math.pi / period
    excursion = velocity / omega
    swart = math.exp(5.213 * (ks / excursion) ** 0.194 - 5.977)
    soulsby = 1.39 * (excursion / (ks / 30.0)) ** -0.52
    faces = stretched_faces(0.145, 0.01, first_cell=1.0e-5, stretching=1.08)
    model = ColumnModel(
        ColumnSettings(faces=tuple(faces), area=1.0, closure="k_omega", floor_roughness=ks), oscillation("sine", period, velocity)
    )
    times, _, stresses = run_periods(model, period, 3000, 5)
    friction_factor = 2.0 * stresses.max() / (RHO * velocity**2)
    assert 0.9 * soulsby < friction_factor < 1.1 * swart
    lead = math.pi / 2 - (omega * times[np.argmax(stresses)]) % (2.0 * math.pi)
    assert 8.0 < math.degrees(lead) < 25.0


@pytest.mark.parametrize("closure", closures.closures.names())
def test_depth_integrated_momentum_balance(closure):
    """Over a rough floor in a tunnel, every step: ρ ∫ ∂u/∂t dz = ρ h dU∞/dt − τ_0 (free-slip top).
    The acceleration is taken from successive profiles, the forcing from the free-stream law's
    derivative, τ_0 from the model; asked: the residual within 1 % of ρ h max|dU∞/dt|."""
    period, velocity, ks = 5.0, 0.5, 2.0e-3
    omega = 2.0 * math.pi / period
    faces = stretched_faces(0.1, 0.005, first_cell=2.0e-5, stretching=1.1)
    model = ColumnModel(
        ColumnSettings(faces=tuple(faces), area=1.0, closure=closure, floor_roughness=ks), oscillation("sine", period, velocity)
    )
    dt = period / 1000
    end = model.run(dt, 1500)
    thickness = np.diff(faces)
    residuals = []
    before = model.velocity()
    for n in range(1, 200):
        time = end + n * dt
        model.step(dt, time)
        after = model.velocity()
        acceleration = RHO * np.sum(thickness * (after - before)) / dt
        forcing = RHO * faces[-1] * velocity * omega * math.cos(omega * time)
        residuals.append(forcing - model.floor_shear_stress() - acceleration)
        before = after
    assert np.max(np.abs(residuals)) < 0.01 * RHO * faces[-1] * velocity * omega


def test_stretched_faces():
    faces = stretched_faces(0.1, 0.002, uniform_height=0.01, stretching=1.2)
    assert faces[0] == 0.0 and faces[-1] == pytest.approx(0.1)
    sizes = np.diff(faces)
    assert np.allclose(sizes[:5], 0.002)
    assert np.all(sizes[5:-1] / sizes[4:-2] == pytest.approx(1.2))
    # growth stops at cell_size; the last cell, fitted to the top, is at most 1.5 cell sizes
    sizes = np.diff(stretched_faces(0.1, 0.01, first_cell=1e-4, stretching=1.1))
    assert np.all(sizes[:-1] <= 0.01 + 1e-12) and sizes[-1] <= 0.015


def test_side_walls_of_a_narrow_flume_hold_plane_poiseuille_flow():
    """Far above the floor of a flume of width W the side walls alone balance the driving
    gradient; laminar, that is plane Poiseuille flow of mean velocity G W²/(12ν) (Schlichting
    §5.2), which the wall law's laminar branch f = 96/Re (D_h = 2W) gives exactly. Asked: 0.1 %."""
    width, gradient = 2.0e-3, -5.0  # m, Pa/m: Re = ū 2W/ν ≈ 330, laminar
    faces = stretched_faces(0.05, 5.0e-4)
    forcing = with_current(steady(), pressure_gradient=gradient, density=RHO)
    model = ColumnModel(ColumnSettings(faces=tuple(faces), area=1.0, closure="laminar", channel_width=width), forcing)
    model.run(0.05, 4000)
    expected = (-gradient / RHO) * width**2 / (12.0 * NU)
    assert model.velocity()[-1] == pytest.approx(expected, rel=1e-3)
