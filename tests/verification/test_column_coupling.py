"""Verification of the water column coupled to grains: drag through a fixed bed, fluidisation,
momentum exchange. Expected values are computed here from their sources."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DIAMETER, PAPER_LAW, small_case
from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.errors import InstabilityError
from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.fluid.coupled import CoupledModel
from wavebed.physics.fluctuations import fluctuation_models
from wavebed.physics.forcing import oscillation, steady

RHO, NU, RHO_S, G = 1000.0, 1.0e-6, 2650.0, 9.81
MU = RHO * NU


def hex_bed(columns: int, rows: int, *, fixed: bool = True) -> tuple[ParticleSet, np.ndarray]:
    """Touching grains on a hexagonal lattice in the x–z plane, the lowest row on the floor; and
    each grain's row."""
    xs, zs, row = [], [], []
    for r in range(rows):
        for c in range(columns):
            xs.append((c + 0.5 * (r % 2) + 0.25) * DIAMETER)
            zs.append(0.5 * DIAMETER + r * DIAMETER * math.sqrt(3.0) / 2.0)
            row.append(r)
    n = len(xs)
    particles = ParticleSet(position=np.stack([xs, np.zeros(n), zs], axis=1), diameter=np.full(n, DIAMETER), density=RHO_S, fixed=np.full(n, fixed))
    return particles, np.array(row)


def column_over(particles, length, forcing, *, cell=DIAMETER / 10, top=0.04, gravity=0.0, motion="plane", width=0.0, **settings) -> CoupledModel:
    grains = GranularModel(particles, PAPER_LAW, Box(length, True, [Wall((0, 0, 0), (0, 0, 1))], length_y=width), gravity=(0, 0, -gravity),
                           skin=0.2 * DIAMETER, motion=motion)
    column = ColumnModel(
        ColumnSettings(faces=tuple(stretched_faces(top, cell)), area=length * DIAMETER, length_x=length, smoothing=1.25 * DIAMETER, **settings), forcing
    )
    return CoupledModel(grains, column)


def ergun_force_per_grain(q: float, phi: float) -> float:
    """Ergun (1952): ΔP/L = 150 μ q φ²/(ε³ d²) + 1.75 ρ q² φ/(ε³ d) at superficial velocity q and
    solid fraction φ; each grain of a uniform bed carries ΔP/L · V_p/φ [N]."""
    eps = 1.0 - phi
    gradient = 150 * MU * q * phi**2 / (eps**3 * DIAMETER**2) + 1.75 * RHO * q**2 * phi / (eps**3 * DIAMETER)
    return gradient * math.pi * DIAMETER**3 / 6.0 / phi


@pytest.mark.parametrize("cell", [DIAMETER / 10, DIAMETER / 20])
def test_drag_on_every_layer_of_a_fixed_bed_is_ergun(cell):
    """Upward flow at superficial q through a fixed bed of six hexagonal layers. Ergun (1952):
    ΔP/L = 150 μ q φ²/(ε³ d²) + 1.75 ρ q² φ/(ε³ d), so each grain of a uniform bed carries
    ΔP/L · V_p/φ. The bed's solid fraction in the one-grain slab is that of the lattice,
    φ = (π d³/6)/(d · d · √3 d/2) = π/(3√3). Asked: the fluid force (drag + pressure gradient) on
    every layer, the top and the bottom one included, within 10 % of that (the issue's figure)."""
    particles, row = hex_bed(10, 6)
    q = 0.02
    model = column_over(particles, 10 * DIAMETER, steady(), cell=cell, closure="laminar", drag="gidaspow", inflow_velocity=q)
    model.compute_forces(1e-5)
    model.step(1e-5, 2)
    g = model.granular
    force = g.drag_coefficient.numpy() * g.fluid_velocity.numpy()[:, 2] + g.external_force.numpy()[:, 2]
    per_grain = ergun_force_per_grain(q, math.pi / (3.0 * math.sqrt(3.0)))
    for r in range(6):
        assert force[row == r].mean() == pytest.approx(per_grain, rel=0.10), f"layer {r}"


def ergun_relaxation_time(phi: float) -> float:
    """τ = m/c of a grain at rest in still water through a packed bed of solid fraction φ: Ergun's
    viscous β = 150 φ² μ/(ε d²) (Gidaspow 1994's form of Ergun 1952), c = β V_p/φ, so
    τ = ρ_s V_p/c = ρ_s ε d²/(150 φ μ) [s]."""
    return RHO_S * (1.0 - phi) * DIAMETER**2 / (150.0 * phi * MU)


def test_the_shortest_drag_relaxation_is_ergun_s_in_a_packed_bed():
    """Six hexagonal layers of mobile grains at rest in still water: each grain's (m + m_a)/c is
    Ergun's viscous relaxation time at the lattice's solid fraction π/(3√3) (0.046 s for 2 mm
    quartz), the shortest within 1 %: the inner layers see the lattice's ε (they agree to 0.05 %);
    those at the floor and the surface see the bed smoothed over 1.25 d and relax 3 % slower."""
    particles, _ = hex_bed(10, 6, fixed=False)
    model = column_over(particles, 10 * DIAMETER, steady(), closure="laminar", drag="gidaspow")
    model.compute_forces(1e-5)
    tau, grain, height = model.shortest_drag_relaxation()
    assert tau == pytest.approx(ergun_relaxation_time(math.pi / (3.0 * math.sqrt(3.0))), rel=0.01)
    assert 0 <= grain < particles.count and 0.0 < height < 6 * DIAMETER


def test_a_coupling_interval_beyond_a_quarter_of_the_drag_relaxation_stops_the_run():
    """The same bed with the fluid every 1,500 steps of 1e-5 s: 0.015 s, more than a quarter of the
    0.046 s relaxation (COUPLING_LAG_LIMIT), is stopped at the health check, naming the key and what
    it may be; every 1,000 steps (0.01 s) runs. A grain step of 0.015 s with the fluid at every step
    is told to lower the time step instead."""
    particles, _ = hex_bed(10, 6, fixed=False)
    for every, stops in ((1500, True), (1000, False)):
        model = column_over(particles, 10 * DIAMETER, steady(), closure="laminar", drag="gidaspow")
        model.fluid_every = every
        model.compute_forces(1e-5)
        if not stops:
            model.check_health(1e-5, 0.0, 0, 0.05)
            continue
        with pytest.raises(InstabilityError, match=r"coupling.fluid_every x time.dt = 0.015 s exceeds 0.25 of .*lower coupling.fluid_every to at most 115\d at this time.dt"):
            model.check_health(1e-5, 0.0, 0, 0.05)
    # where one fluid step a grain step is already too long, the time step is what to lower
    model = column_over(particles, 10 * DIAMETER, steady(), closure="laminar", drag="gidaspow")
    model.compute_forces(0.015)
    with pytest.raises(InstabilityError, match=r"lower time.dt to at most 0.0116 s \(coupling.fluid_every = 1 spans too much already\)"):
        model.check_health(0.015, 0.0, 0, 0.05)


@pytest.mark.parametrize("lift", [0.0, 0.2])
def test_grain_and_fluid_drag_cancel_in_a_tunnel(lift):
    """Mobile grains on a bed under an oscillating free stream: at each exchange the drag (and
    the lift) the grains receive is what the fluid gives up (Newton's third law, to round-off)."""
    particles, _ = hex_bed(10, 4, fixed=False)
    particles.fixed[:10] = True
    model = column_over(particles, 10 * DIAMETER, oscillation("sine", 2.0, 0.3), closure="mixing_length", gravity=G * (1 - RHO / RHO_S),
                        lift_coefficient=lift)
    dt = 1e-5
    model.compute_forces(dt)
    for _ in range(5):
        model.step(dt, 2000)
        on_grains, on_fluid = model.momentum_exchange()
        scale = np.abs(model.granular.drag_coefficient.numpy()).sum() * 0.3
        assert np.allclose(on_grains, -on_fluid, atol=1e-12 * scale + 1e-15)
    assert np.abs(model.velocities()[~particles.fixed, 0]).max() > 0.0  # the flow does move them


def test_single_grain_settles_at_the_schiller_naumann_velocity():
    """A 2 mm quartz grain falling through still water in a wide column (φ < 1 % around it):
    terminal velocity (ρ_s − ρ) g V = ½ ρ C_D (π d²/4) w², C_D = 24(1 + 0.15 Re^0.687)/Re
    (Schiller & Naumann 1933), solved here by bisection. Asked: within 2 %; the remaining
    difference is the grain's own 1 % solid fraction in the drag law's ε."""
    particles = ParticleSet(position=[[0.1, 0, 0.2]], diameter=[DIAMETER], density=RHO_S, fixed=[False])
    model = column_over(particles, 0.4, steady(), top=0.3, cell=DIAMETER / 5, closure="laminar", drag="oda1995", gravity=G * (1 - RHO / RHO_S))
    dt = 1e-5
    model.compute_forces(dt)
    model.step(dt, 30000)
    volume, area = math.pi * DIAMETER**3 / 6, math.pi * DIAMETER**2 / 4
    lo, hi = 1e-4, 2.0
    for _ in range(100):
        w = 0.5 * (lo + hi)
        re = RHO * w * DIAMETER / MU
        drag = 0.5 * RHO * 24 / re * (1 + 0.15 * re**0.687) * area * w * w
        lo, hi = (w, hi) if drag < (RHO_S - RHO) * G * volume else (lo, w)
    assert -model.velocities()[0, 2] == pytest.approx(0.5 * (lo + hi), rel=0.02)


def wen_yu_minimum_fluidisation(diameter: float) -> float:
    """Wen & Yu (1966): Re_mf = √(33.7² + 0.0408 Ar) − 33.7, Ar = d³ ρ (ρ_s − ρ) g/μ² [m/s]."""
    archimedes = diameter**3 * RHO * (RHO_S - RHO) * G / MU**2
    return (math.sqrt(33.7**2 + 0.0408 * archimedes) - 33.7) * MU / (RHO * diameter)


@pytest.fixture(scope="module", params=[2.0e-3, 1.0e-3], ids=["2mm", "1mm"])
def column_bed_case(request, tmp_path_factory):
    """A settled bed of 150 grains, deposited without friction, in a 10 d periodic column."""
    from wavebed.bed import make_bed

    d = request.param
    tmp = tmp_path_factory.mktemp(f"column{d}")
    case = small_case(
        tmp, domain={"length": 10 * d, "height": 100 * d}, grains={"count": 150, "diameter": d},
        bed={"settling_friction": 0.0},
        coupling={"fluid": "column", "drag": "gidaspow", "bottom": "inflow"},
        forcing={"kind": "current"}, column={"closure": "laminar", "top": 30 * d},
    )
    make_bed(case)
    return case


def fluidise(case, superficial: float, seconds: float, cell: float):
    """Upward flow at ``superficial`` through the bed for ``seconds``: (the fluid's upward force
    on the mobile grains, drag and pressure gradient, over their buoyant weight, averaged over the
    second half; the rise of the bed surface [m])."""
    from wavebed.bed import bed_surface_height, load_bed, model_from_bed
    from wavebed.build import coupled_model
    from wavebed.config import buoyant_gravity
    from wavebed.config import set_value

    case = set_value(case, "coupling.inflow_velocity", superficial)
    case = set_value(case, "column.cell_size", cell)
    bed = load_bed(case.bed_path())
    model = coupled_model(case, model_from_bed(case, bed, gravity=buoyant_gravity(case)), bed.surface_height)
    model.compute_forces(case.time.dt)
    mobile = model.mobile
    weight = np.sum((RHO_S - RHO) * math.pi * model.diameter[mobile] ** 3 / 6 * G)
    g = model.granular
    drops = []
    for chunk in range(10):
        model.step(case.time.dt, int(round(seconds / case.time.dt / 10)))
        if chunk >= 5:
            slip = g.fluid_velocity.numpy()[:, 2] - g.v.numpy()[:, 2]
            force = g.drag_coefficient.numpy() * slip + g.external_force.numpy()[:, 2]
            drops.append(force[mobile].sum())
    rise = bed_surface_height(model.positions(), model.diameter, mobile, case.domain.length) - bed.surface_height
    return np.mean(drops) / weight, rise


def bed_porosity(case) -> float:
    """ε of the settled bed between one diameter above the floor and one below its surface, from
    the grains' exact sphere volumes in the one-grain slab (independent of the column code)."""
    from wavebed.bed import load_bed

    bed = load_bed(case.bed_path())
    d = case.grains.diameter
    low, high = d, bed.surface_height - d
    z, r = bed.particles.position[:, 2], 0.5 * bed.particles.diameter
    below = np.clip(low - z, -r, r)
    above = np.clip(high - z, -r, r)
    volume = math.pi * (r * r * (above - below) - (above**3 - below**3) / 3.0)
    return 1.0 - volume.sum() / (case.domain.length * d * (high - low))


def ergun_minimum_fluidisation(diameter: float, porosity: float) -> float:
    """Wen & Yu's (1966) starting point, Ergun's law at the bed's own ε_mf: the buoyant weight per
    volume (1 − ε)(ρ_s − ρ) g = 150 μ U (1 − ε)²/(ε³ d²) + 1.75 ρ U² (1 − ε)/(ε³ d), solved for U."""
    e = porosity
    a = 1.75 * RHO * (1 - e) / (e**3 * diameter)
    b = 150 * MU * (1 - e) ** 2 / (e**3 * diameter**2)
    c = -(1 - e) * (RHO_S - RHO) * G
    return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)


@pytest.mark.parametrize("cell_in_diameters", [0.1, pytest.param(0.05, marks=pytest.mark.slow)])
def test_bed_fluidises_at_the_ergun_wen_yu_velocity(column_bed_case, cell_in_diameters):
    """U_mf from Ergun's law at the bed's measured ε (Wen & Yu's own relation before their
    constants): at 0.9 of it the bed stays (the fluid's force below its weight, no rise), at 1.1
    it is fluidised (the fluid carries its buoyant weight within 5 %, and it expands); so the
    simulated U_mf lies within 10 % of it, at two cell sizes (d/10; d/20 in the slow suite).
    Wen & Yu's constants (Re_mf = √(33.7² + 0.0408 Ar) − 33.7) stand for ε_mf ≈ 0.38 in the
    viscous regime and 0.415 in the inertial one; a frictionless deposit of plane grains has
    ε ≈ 0.396, so for 1 mm grains (Re_mf ≈ 9, viscous) their U_mf is 8 % below Ergun's at the
    bed's ε, for 2 mm 2 %: Ergun's U_mf at the bed's ε is asked to be within 10 % of Wen–Yu's."""
    d = column_bed_case.grains.diameter
    eps = bed_porosity(column_bed_case)
    assert 0.37 < eps < 0.42
    u_mf = ergun_minimum_fluidisation(d, eps)
    assert u_mf == pytest.approx(wen_yu_minimum_fluidisation(d), rel=0.10)
    cell = cell_in_diameters * d
    held, rise_held = fluidise(column_bed_case, 0.9 * u_mf, 0.3, cell)
    assert held < 0.97 and abs(rise_held) < 0.2 * d
    carried, rise_carried = fluidise(column_bed_case, 1.1 * u_mf, 0.6, cell)
    assert carried == pytest.approx(1.0, abs=0.05)
    assert rise_carried > max(0.1 * d, 2 * abs(rise_held))


def test_added_mass_slows_a_grain_starting_to_fall():
    """A grain released from rest in still water starts with a = (s − 1) g/(s + C_A) (the
    Basset–Boussinesq–Oseen equation at t → 0, drag and history terms still nil; C_A = ½ for a
    sphere, Maxey & Riley 1983): after 1 ms within 1 % of a·t, and (s − 1) g/s without it."""
    s = RHO_S / RHO
    for coefficient in (0.0, 0.5):
        particles = ParticleSet(position=[[0.1, 0, 0.2]], diameter=[DIAMETER], density=RHO_S, fixed=[False])
        model = column_over(particles, 0.4, steady(), top=0.3, cell=DIAMETER / 5, closure="laminar",
                            gravity=G * (1 - RHO / RHO_S), added_mass_coefficient=coefficient)
        model.compute_forces(1e-5)
        model.step(1e-5, 100)
        expected = (s - 1) * G / (s + coefficient) * 1e-3
        assert -model.velocities()[0, 2] == pytest.approx(expected, rel=0.01)


def test_shear_lift_on_a_grain_in_couette_flow():
    """In plane Couette flow, u = γ z with γ = τ/(ρν), a fixed grain at height z feels the lift of
    Wiberg & Smith (1985), ½ ρ C_L (π d²/4)[(γ(z + R))² − (γ(z − R))²] = ½ ρ C_L π R² · 4 γ² z R,
    upwards; C_L = 0.2. Asked: within 1 % (the column's u is linear between centres)."""
    stress, top = 2.0e-3, 0.02
    particles = ParticleSet(position=[[0.1, 0, 0.012]], diameter=[DIAMETER], density=RHO_S, fixed=[True])
    model = column_over(particles, 0.4, steady(), top=top, cell=DIAMETER / 10, closure="laminar",
                        top_stress=stress, lift_coefficient=0.2)
    model.compute_forces(1e-3)
    model.fluid.run(0.5, 4000)  # the Couette profile, with the grain's drag negligible in a 0.4 m wide slab
    model.fluid.exchange()
    gamma = stress / (RHO * NU)
    r, z = DIAMETER / 2, 0.012
    u = model.fluid.velocity()
    assert u[-1] == pytest.approx(gamma * model.fluid.centres[-1], rel=0.02)
    lift = 0.5 * RHO * 0.2 * math.pi * r * r * 4 * gamma**2 * z * r
    assert model.granular.external_force.numpy()[0, 2] == pytest.approx(lift, rel=0.03)


@pytest.mark.parametrize("model_name", [name for name in fluctuation_models.names() if name != "none"])
def test_velocity_fluctuations_have_the_reynolds_stress_scale_and_keep_momentum(model_name):
    """With a fluctuation model on, a grain held in the log layer of a current sees u_f + u′
    with u′ Gaussian of variance ν_t |∂u/∂z| (the Reynolds stress over ρ; Gosman & Ioannides
    1983; for the Langevin models the stationary law of the Ornstein–Uhlenbeck process): its
    variance over many memory times within 15 % of the column's own ν_t |∂u/∂z| there, its mean
    within 3 standard errors of u_f (the samples independent once per memory time: 0.33/|∂u/∂z|
    held, or 2/|∂u/∂z| for an exponential memory of 1/|∂u/∂z|); and the drag the grains receive
    is still what the fluid gives up."""
    from wavebed.physics.forcing import with_current

    # five grains in a 4 m long slab: their wake in the mean flow is small
    particles = ParticleSet(position=[[0.5 + 0.5 * i, 0, 0.03] for i in range(5)], diameter=np.full(5, DIAMETER),
                            density=RHO_S, fixed=np.full(5, True))
    forcing = with_current(steady(), bed_slope=1e-3)
    model = column_over(particles, 4.0, forcing, top=0.06, cell=DIAMETER / 2, closure="mixing_length",
                        floor_roughness=DIAMETER, velocity_fluctuations=model_name)
    # samples over about 100 memory times (0.33/|∂u/∂z| held; 1/|∂u/∂z|, about 0.5 s here, for Langevin)
    dt = 1e-3 if model_name == "random_walk" else 2e-2
    model.compute_forces(dt)
    for n in range(1, 8001):  # the current, slowed by the grains' drag, to steady (h²/ν_t is about 40 s)
        model.fluid.step(0.02, n * 0.02)
        model.fluid.exchange()
    samples = []
    for n in range(1, 3001):
        model.fluid.step(dt, 160.0 + n * dt)
        model.fluid.exchange()
        samples.append(model.granular.fluid_velocity.numpy()[:, 0].copy())
        if n % 500 == 0:
            on_grains, on_fluid = model.momentum_exchange()
            assert np.allclose(on_grains, -on_fluid, rtol=1e-10, atol=1e-15)
    samples = np.array(samples)
    fluid = model.fluid
    z, u = fluid.centres, fluid.velocity()
    nu_t = fluid.eddy_viscosity()
    shear = np.abs(np.gradient(u, z))
    variance = np.interp(0.03, z, 0.5 * (nu_t[1:] + nu_t[:-1]) * shear)
    assert samples.var() == pytest.approx(variance, rel=0.15)
    memory = 0.33 if model_name == "random_walk" else 2.0  # in units of 1/|∂u/∂z|
    renewals = 3000 * dt * np.interp(0.03, z, shear) / memory * 5  # independent draws over all grains
    assert abs(samples.mean() - np.interp(0.03, z, fluid.velocity())) < 3 * np.sqrt(variance / renewals)


def test_the_column_serves_3d_grains_unchanged():
    """The column reads only heights and velocities: grains moving in space (``motion =
    "space"``) in a tunnel get the same forces, to the bit, as the same planar state in the plane
    kernels, through a thousand steps of two-way coupling."""
    results = []
    # the plane kernels; space ones in the slice; space ones in a 3D box periodic in y (10 d wide),
    # the planar state at y = 5 d
    for motion, width in (("plane", 0.0), ("space", 0.0), ("space", 10 * DIAMETER)):
        particles, _ = hex_bed(10, 4, fixed=False)
        particles.fixed[:10] = True
        particles.position[:, 1] = 0.5 * width
        model = column_over(particles, 10 * DIAMETER, oscillation("sine", 2.0, 0.3), closure="mixing_length",
                            gravity=G * (1 - RHO / RHO_S), motion=motion, width=width)
        model.compute_forces(1e-5)
        model.step(1e-5, 1000)
        position = model.positions()
        assert np.all(position[:, 1] == 0.5 * width)
        results.append((position[:, [0, 2]], model.granular.drag_coefficient.numpy(), model.fluid.velocity()))
    for plane, space, box in zip(*results):
        assert np.array_equal(plane, space) and np.array_equal(plane, box)


def test_what_a_grain_sees_is_the_kernel_and_sphere_average_of_the_profiles():
    """The column's tabulated averages (``Stencils``, ``bed_average``, ``sphere_average``) and the
    drag's spreading shares, against the same integrals computed here in NumPy from their
    definitions on a stretched column with a random bed: the biweight kernel's integral
    (8 + 15u − 10u³ + 3u⁵)/16 over each cell, weighted by min(φ/φ_c, 1); the sphere's volume in
    each slab, π(r²(s + r) − (s³ + r³)/3) between the slab's faces; W_ck that volume's share of the
    in-column sphere at node c. Asked: 1e-12."""
    import warp as wp

    from wavebed.fluid import column_kernels as kernels

    faces = stretched_faces(0.03, 1.0e-3, first_cell=2.0e-4, stretching=1.1)
    width, radius, phi_c = 2.5e-3, 1.0e-3, 0.3
    model = ColumnModel(ColumnSettings(faces=tuple(faces), area=1.0, smoothing=width, spread_radius=radius, bed_solid_fraction=phi_c), steady())
    nz, centres = model.nz, model.centres
    rng = np.random.default_rng(3)
    eps = np.where(np.arange(nz) < nz // 2, rng.uniform(0.3, 1.0, nz), 1.0)
    rise, force, values = rng.normal(size=(3, nz))
    out = wp.zeros((nz, 4), dtype=wp.float64)

    @wp.kernel
    def averages(constants: kernels.ColumnConstants, stencils: kernels.Stencils, eps: wp.array(dtype=wp.float64),
                 rise: wp.array(dtype=wp.float64), force: wp.array(dtype=wp.float64), values: wp.array(dtype=wp.float64),
                 out: wp.array2d(dtype=wp.float64)):
        c = wp.tid()
        seen = kernels.bed_average(stencils, c, eps, rise, force, constants)
        out[c, 0] = seen[0]
        out[c, 1] = seen[1]
        out[c, 2] = seen[2]
        out[c, 3] = kernels.sphere_average(stencils, c, values)

    arrays = [wp.array(a, dtype=wp.float64) for a in (eps, rise, force, values)]
    wp.launch(averages, dim=nz, inputs=[model.constants, model.stencils, *arrays, out])
    got = out.numpy()

    def kernel_integral(s):
        u = np.clip(s / width, -1.0, 1.0)
        return (8 + 15 * u - 10 * u**3 + 3 * u**5) / 16

    def volume_below(s):
        s = np.clip(s, -radius, radius)
        return np.pi * (radius**2 * (s + radius) - (s**3 + radius**3) / 3)

    phi = 1.0 - eps
    shares = np.zeros((nz, nz))  # [c, k]
    for c, z in enumerate(centres):
        weight = np.diff(kernel_integral(faces - z)) * np.minimum(phi / phi_c, 1.0)
        expected = [1.0, 0.0, 0.0] if weight.sum() == 0 else [np.sum(weight * a) / weight.sum() for a in (eps, phi * rise, force)]
        assert got[c, :3] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        slabs = np.diff(volume_below(faces - z))
        shares[c] = slabs / slabs.sum()
        assert got[c, 3] == pytest.approx(np.sum(shares[c] * values), rel=1e-12, abs=1e-15)
    first, count, table = (getattr(model.stencils, f"spread_{n}").numpy() for n in ("first", "count", "share"))
    for k in range(nz):
        tabulated = np.zeros(nz)
        tabulated[first[k]:first[k] + count[k]] = table[k, :count[k]]
        assert tabulated == pytest.approx(shares[:, k], rel=1e-12, abs=1e-15)
    assert model.stencils.kernel_count.numpy().max() > 10  # the kernel spans many of the fine cells
