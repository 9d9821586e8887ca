"""Verification of the fluid and its coupling against analytic and empirical answers."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import DIAMETER, PAPER_LAW
from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.fluid.coupled import CoupledModel
from wavebed.fluid.in_bed import FluidModel, FluidSettings, LinearWave
from wavebed.physics import waves
from wavebed.physics.drag import terminal_velocity
from wavebed.physics.porosity import porosity_schemes

RHO, NU, RHO_S, G = 1000.0, 1e-6, 2650.0, 9.81
G_BUOYANT = G * (1 - RHO / RHO_S)


def hex_bed(columns, rows, spacing, fixed=True):
    """A hexagonal lattice of grains, periodic in x over columns × spacing."""
    xs, zs = [], []
    for r in range(rows):
        for c in range(columns):
            xs.append((c + 0.5 * (r % 2) + 0.25) * spacing)
            zs.append((r + 0.5) * spacing * math.sqrt(3) / 2)
    n = len(xs)
    position = np.stack([xs, np.zeros(n), zs], axis=1)
    return ParticleSet(position=position, diameter=np.full(n, DIAMETER), density=RHO_S, fixed=np.full(n, fixed))


def coupled(particles, length, settings, *, wave=None, gravity=0.0, height=math.inf):
    grains = GranularModel(particles, PAPER_LAW, Box(length, True, [Wall((0, 0, 0), (0, 0, 1))], height=height), gravity=(0, 0, -gravity), skin=0.2 * DIAMETER)
    return CoupledModel(grains, FluidModel(settings, wave))


def test_single_grain_settles_at_the_schiller_naumann_velocity_along_the_ode():
    # Expected: m dw/dt = (m − m_f) g − ½ ρ C_D (πd²/4) |w| w, C_D of Schiller & Naumann (1933),
    # integrated by scipy; terminal 0.284 m/s for 2 mm quartz (issue "coupled fluid"). 1 %.
    particles = ParticleSet(position=[[0.01, 0, 0.25]], diameter=[DIAMETER], density=RHO_S, fixed=[False])
    settings = FluidSettings(length_x=0.02, computed_height=0.01, cell_size=5e-3, top="open", sides="periodic", drag="oda1995")
    model = coupled(particles, 0.02, settings, gravity=G_BUOYANT, height=0.3)
    dt = 1e-5
    model.compute_forces(dt)
    times, speeds = [], []
    for _ in range(12):
        model.step(dt, 2500)
        times.append(model.time)
        speeds.append(-model.velocities()[0, 2])
    mass = RHO_S * math.pi * DIAMETER**3 / 6
    area = math.pi * DIAMETER**2 / 4

    def rhs(t, w):
        re = max(RHO * abs(w[0]) * DIAMETER / (RHO * NU), 1e-12)
        cd = 24 / re * (1 + 0.15 * re**0.687)
        return [G_BUOYANT - 0.5 * RHO * cd * area * w[0] * abs(w[0]) / mass]

    ode = solve_ivp(rhs, (0, times[-1]), [0.0], t_eval=times, rtol=1e-10, atol=1e-12).y[0]
    assert np.allclose(speeds, ode, rtol=0.01)
    assert speeds[-1] == pytest.approx(terminal_velocity(DIAMETER, RHO_S, RHO, RHO * NU), rel=0.01)
    assert speeds[-1] == pytest.approx(0.284, rel=0.01)


@pytest.mark.parametrize("scheme", porosity_schemes.names())
@pytest.mark.parametrize("superficial", [0.002, 0.01, 0.05])
def test_fixed_bed_pressure_drop_is_ergun(scheme, superficial):
    # Ergun (1952): Δp/H = 150 μ U (1−ε)²/(ε³ d²) + 1.75 ρ U² (1−ε)/(ε³ d), ε the bed's porosity
    # as the scheme measures it; gidaspow drag; 2 % (measured: 1e-7).
    spacing = 1.2 * DIAMETER
    dz = spacing * math.sqrt(3)  # cells tile the lattice: every bed cell has the same ε
    particles = hex_bed(4, 16, spacing)
    length = 4 * spacing
    settings = FluidSettings(
        length_x=length, computed_height=8 * dz + 2 * dz, cell_size=dz, top="open", bottom="inflow",
        inflow_velocity=superficial, sides="periodic", drag="gidaspow", porosity=scheme,
        slab_thickness=DIAMETER, smoothing_width=dz,
    )
    model = coupled(particles, length, settings)
    model.compute_forces(1e-5)
    model.step(1e-5, 2000)
    fields = model.fluid.fields()
    eps, p = fields["porosity"][:, 0], fields["p"][:, 0]
    low, high = 2, 5
    e = eps[low : high + 1].mean()
    assert np.ptp(eps[low : high + 1]) < 1e-9
    mu = RHO * NU
    ergun = (150 * mu * superficial * (1 - e) ** 2 / (e**3 * DIAMETER**2) + 1.75 * RHO * superficial**2 * (1 - e) / (e**3 * DIAMETER)) * (high - low) * dz
    assert p[low] - p[high] == pytest.approx(ergun, rel=0.02)


def test_drag_on_the_fluid_is_minus_the_drag_on_the_grains(tmp_path):
    particles = hex_bed(20, 6, 1.1 * DIAMETER, fixed=False)
    particles.position[:, 2] += 0.3 * DIAMETER  # loose: let it move
    length = 20 * 1.1 * DIAMETER
    wave = LinearWave(0.02, 2.0, 0.05, 0.008)
    settings = FluidSettings(length_x=length, computed_height=0.008, cell_size=2.2e-3, top="waves", sides="periodic")
    model = coupled(particles, length, settings, wave=wave, gravity=G_BUOYANT, height=0.1)
    model.compute_forces(1e-5)
    for _ in range(3):
        model.step(1e-5, 200)
        on_grains, on_fluid = model.momentum_exchange()
        g = model.granular
        scale = np.abs(g.drag_coefficient.numpy()[:, None] * (g.fluid_velocity.numpy() - g.v.numpy())).sum()
        assert scale > 0
        assert np.abs(on_grains + on_fluid).max() < 1e-12 * scale


def test_rigid_porous_bed_under_a_wave_follows_the_darcy_pore_pressure():
    # A rigid bed of depth D on an impermeable base under a wave of pressure p0 cos(kx − ωt) at its
    # surface: Darcy flow makes p' harmonic, p' = p0 cosh(kz)/cosh(kD) cos(kx − ωt) (e.g. Sleath
    # 1970, J. Hydraul. Div. 96; Liu 1973). Periodic sides one wavelength apart; 3 %.
    spacing = 1.1 * DIAMETER
    columns, rows = 180, 32
    length = columns * spacing
    depth = rows * spacing * math.sqrt(3) / 2
    h = 0.1
    k = 2 * math.pi / length
    period = 2 * math.pi / math.sqrt(G * k * math.tanh(k * h))
    assert waves.wavelength(h, period) == pytest.approx(length, rel=1e-9)
    wave = LinearWave(0.01, period, h, depth)
    dz = spacing * math.sqrt(3)
    settings = FluidSettings(length_x=length, computed_height=depth, cell_size=dz, cell_size_x=2 * spacing, top="waves", sides="periodic", porosity="area")
    model = coupled(hex_bed(columns, rows, spacing), length, settings, wave=wave)
    model.compute_forces(1e-5)
    model.step(1e-5, 300)
    fluid = model.fluid
    assert fluid.grid.dx == pytest.approx(2 * spacing)
    x, z = fluid.cell_centres()
    p = fluid.fields()["p"]
    phase = k * x - 2 * math.pi * model.time / period
    basis = np.stack([np.cos(phase), np.sin(phase)], axis=1)
    amplitude = np.array([np.hypot(*np.linalg.lstsq(basis, row, rcond=None)[0]) for row in p])
    surface = RHO * G * 0.5 * wave.height / math.cosh(k * h)
    expected = surface * np.cosh(k * z) / math.cosh(k * depth)
    assert expected[0] / expected[-1] < 0.75  # the test is not trivial: the pressure decays 25 %+
    assert np.allclose(amplitude, expected, rtol=0.03)


def small_coupled(**settings):
    particles = hex_bed(10, 4, 1.1 * DIAMETER, fixed=False)
    particles.position[:, 2] += 0.2 * DIAMETER
    length = 10 * 1.1 * DIAMETER
    wave = LinearWave(0.02, 2.0, 0.05, 0.006)
    base = dict(length_x=length, computed_height=0.006, cell_size=2.2e-3, top="waves", sides="periodic")
    return coupled(particles, length, FluidSettings(**{**base, **settings}), wave=wave, gravity=G_BUOYANT, height=0.1)


def pressure_matrix(fluid) -> tuple[np.ndarray, np.ndarray]:
    """(A, right side) of the pressure equation p'/D − Σ a p'_n = −rhs, dense, from the stencil
    the kernel assembled (weights, diagonal, rhs); the neighbours as MODEL.md §3's grid has them:
    periodic or clamped in x (a clamped one carries a zero weight), clamped in z."""
    nx, nz = fluid.nx, fluid.nz
    weights, inverse, rhs = fluid.pressure_weights.numpy(), fluid.inverse_diagonal.numpy(), fluid.rhs.numpy()
    column = (lambda i: i % nx) if fluid.grid.periodic else (lambda i: min(max(i, 0), nx - 1))
    a = np.zeros((nx * nz, nx * nz))
    for k in range(nz):
        for i in range(nx):
            c = i + nx * k
            a[c, c] += 1.0 / inverse[c]
            around = (column(i - 1) + nx * k, column(i + 1) + nx * k, i + nx * max(k - 1, 0), i + nx * min(k + 1, nz - 1))
            for weight, m in zip(weights[c], around):
                a[c, m] -= weight
    return a, -rhs


@pytest.mark.parametrize(
    "grid",
    [
        {},  # periodic, 10 × 3: numbered column by column, the columns interleaved
        {"sides": "open"},  # column by column in order
        {"computed_height": 0.03},  # 10 × 14: numbered row by row
        {"length_x": 2.2e-3, "computed_height": 0.02},  # one periodic column, its own neighbour
        {"length_x": 4.4e-3, "computed_height": 0.02},  # two periodic columns, each the other's neighbour twice
    ],
)
def test_direct_pressure_solve_is_the_dense_solution(grid):
    # expected: numpy's LU solve of the same matrix, assembled here from the stencil
    model = small_coupled(**grid)
    model.compute_forces(1e-5)
    model.step(1e-5, 5)
    a, right = pressure_matrix(model.fluid)
    assert np.abs(a - a.T).max() == 0.0  # the operator is symmetric, as Cholesky needs
    expected = np.linalg.solve(a, right)
    assert model.fluid.p.numpy() == pytest.approx(expected, abs=1e-9 * np.abs(expected).max())
    sweeps, change, _ = model.fluid.status.numpy()
    assert sweeps == 1 and change < 1e-10 * np.abs(expected).max()


def test_direct_and_sor_pressure_solves_agree():
    # SOR to 1e-10 Pa and the direct solve: the same grains after 20 steps, the same pressure
    runs = {}
    for solver in ("direct", "sor"):
        model = small_coupled(pressure_solver=solver, pressure_tolerance=1e-10)
        model.compute_forces(1e-5)
        model.step(1e-5, 20)
        runs[solver] = model.fluid.p.numpy(), model.granular.x.numpy()
    assert runs["sor"][0] == pytest.approx(runs["direct"][0], abs=1e-7)
    assert runs["sor"][1] == pytest.approx(runs["direct"][1], abs=1e-12)


def test_a_pressure_solve_that_does_not_converge_stops_the_run():
    from wavebed.errors import InstabilityError

    model = small_coupled(pressure_solver="sor", max_pressure_iterations=2, pressure_tolerance=1e-12)
    model.compute_forces(1e-5)
    model.step(1e-5, 3)
    with pytest.raises(InstabilityError, match=r"pressure solve did not converge in 2 sweeps .* at cell column \d+, row \d+") as error:
        model.check_health(1e-5, model.time, 3, 0.25)
    assert error.value.quantity == "pressure"


def test_a_direct_solve_left_with_a_residual_above_the_tolerance_stops_the_run():
    from wavebed.errors import InstabilityError

    # round-off leaves ~1e-14 Pa; a tolerance far below it must be reported, not passed over
    model = small_coupled(pressure_tolerance=1e-30)
    model.compute_forces(1e-5)
    model.step(1e-5, 3)
    with pytest.raises(InstabilityError, match=r"direct pressure solve left a residual: .* Pa > tolerance 1\.0e-30 Pa, largest at cell column \d+, row \d+"):
        model.check_health(1e-5, model.time, 3, 0.25)


def test_a_nan_in_the_fluid_names_the_cell_and_the_quantity():
    from wavebed.errors import InstabilityError

    model = small_coupled()
    model.compute_forces(1e-5)
    model.step(1e-5, 3)
    p = model.fluid.p.numpy()
    p[model.fluid.nx + 2] = np.nan
    model.fluid.p.assign(p)
    with pytest.raises(InstabilityError, match="fluid p is not finite at cell column 2, row 1"):
        model.check_health(1e-5, model.time, 3, 0.25)


def test_a_fluid_step_past_the_cfl_limit_is_refused():
    from wavebed.errors import InstabilityError

    model = small_coupled()
    model.compute_forces(1e-5)
    model.step(1e-5, 3)
    model.fluid.u.zero_()
    model.fluid.w.zero_()
    with pytest.raises(InstabilityError, match="diffusion number"):
        model.fluid.check_health(10.0, model.time, 3)  # ν Δt/Δx² = 2
    model.fluid.u.fill_(1.0)
    with pytest.raises(InstabilityError, match="advection CFL"):
        model.fluid.check_health(0.01, model.time, 3)  # |u| Δt/Δx = 4.5


@pytest.fixture(scope="module")
def column_bed(tmp_path_factory):
    """A settled bed of 150 grains in a 10 d periodic column (sphere-in-slab porosity)."""
    from conftest import small_case
    from wavebed.bed import make_bed

    tmp = tmp_path_factory.mktemp("column")
    case = small_case(
        tmp, domain={"length": 0.02, "height": 0.2}, grains={"count": 150}, bed={"settling_friction": 0.0},
        coupling={"porosity": "sphere_in_slab", "drag": "gidaspow", "top": "open", "bottom": "inflow",
                  "sides": "periodic", "computed_height": 0.06},
    )
    make_bed(case)
    return case


def run_column(case, superficial, seconds):
    """Steady upward flow through the bed; returns (Δp over the bed / its buoyant weight per
    area, averaged over the second half, bed surface rise [m], porosity by row at the start)."""
    from wavebed.bed import bed_surface_height, load_bed, model_from_bed
    from wavebed.config import buoyant_gravity
    from wavebed.build.fluid import in_bed_fluid
    from wavebed.config import set_value

    case = set_value(case, "coupling.inflow_velocity", superficial)
    bed = load_bed(case.bed_path())
    model = CoupledModel(model_from_bed(case, bed, gravity=buoyant_gravity(case)), in_bed_fluid(case, None, bed.surface_height))
    model.compute_forces(case.time.dt)
    rows = model.fluid.fields()["porosity"].mean(axis=1)
    mobile = model.mobile
    weight = np.sum((RHO_S - RHO) * math.pi * model.diameter[mobile] ** 3 / 6 * G) / (case.domain.length * model.fluid.settings.slab_thickness)
    drops = []
    for chunk in range(10):
        model.step(case.time.dt, int(round(seconds / case.time.dt / 10)))
        if chunk >= 5:
            p = model.fluid.fields()["p"].mean(axis=1)
            drops.append(1.5 * p[0] - 0.5 * p[1])  # at the floor; p' = 0 at the open top
    rise = bed_surface_height(model.positions(), model.diameter, mobile, case.domain.length) - bed.surface_height
    return np.mean(drops) / weight, rise, rows, weight, model.fluid.grid.dz


def ergun_drop(rows, dz, superficial):
    mu = RHO * NU
    e = rows[rows < 0.99]
    return np.sum(150 * mu * superficial * (1 - e) ** 2 / (e**3 * DIAMETER**2) + 1.75 * RHO * superficial**2 * (1 - e) / (e**3 * DIAMETER)) * dz


def test_bed_fluidises_at_the_wen_yu_velocity_and_then_carries_its_weight(column_bed):
    # Wen & Yu (1966): Re_mf = √(33.7² + 0.0408 Ar) − 33.7, U_mf ≈ 0.023 m/s for 2 mm sand in
    # water, for beds of ε_mf ≈ 0.41. The bed is deposited without friction (bed.settling_friction
    # = 0), which packs it to that porosity in the sphere-in-slab measure (a frictional deposit
    # gives ε ≈ 0.45 and a 1.3× larger U_mf). Fixed below U_mf, fluidised above it with Δp equal to
    # the buoyant weight per area (issue: onset within 15 %, Δp within 3 %).
    mu = RHO * NU
    archimedes = DIAMETER**3 * RHO * (RHO_S - RHO) * G / mu**2
    wen_yu = (math.sqrt(33.7**2 + 0.0408 * archimedes) - 33.7) * mu / (RHO * DIAMETER)
    assert wen_yu == pytest.approx(0.023, rel=0.03)
    _, _, rows, weight, dz = run_column(column_bed, 0.0, 0.01)
    lo, hi = 1e-4, 0.2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ergun_drop(rows, dz, mid) < weight else (lo, mid)
    assert 0.5 * (lo + hi) == pytest.approx(wen_yu, rel=0.15)  # Ergun for this bed's ε meets W there
    fixed, rise_fixed, *_ = run_column(column_bed, 0.85 * wen_yu, 0.3)
    assert fixed < 0.97 and abs(rise_fixed) < 0.2 * DIAMETER
    fluidised, rise_fluidised, *_ = run_column(column_bed, 1.15 * wen_yu, 0.6)
    assert fluidised == pytest.approx(1.0, abs=0.03)
    assert rise_fluidised > max(0.1 * DIAMETER, 2 * abs(rise_fixed))  # it has started to expand
