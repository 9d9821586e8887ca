"""Verification of the extended grid (coupling.fluid = "grid"): its reduction to the water column,
a progressive wave's boundary layer, the pressure solve, drag through a fixed 3D bed, momentum.
Expected values are computed here from their sources, independently of the grid code."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

from conftest import DIAMETER, PAPER_LAW
from test_column import harmonic
from test_column_coupling import ergun_force_per_grain, hex_bed
from wavebed.dem.bodies import Box, ParticleSet, Wall
from wavebed.dem.model import GranularModel
from wavebed.fluid.column import ColumnModel, ColumnSettings, stretched_faces
from wavebed.fluid.grid import GridModel, GridSettings
from wavebed.fluid.coupled import CoupledModel
from wavebed.physics import waves
from wavebed.physics.closures import closures
from wavebed.physics.forcing import oscillation, steady, stokes_waves

RHO, NU, RHO_S, G = 1000.0, 1.0e-6, 2650.0, 9.81
MU = RHO * NU


@pytest.mark.parametrize("closure", closures.names())
def test_a_horizontally_uniform_grid_steps_exactly_as_the_column(closure):
    """Each column of the grid is a water column: with nothing varying along the bed, 3 × 2 columns
    under a tunnel's free stream give the column's velocity, eddy viscosity and floor stress to
    the bit, for every closure (rough floor k_s = d)."""
    forcing = oscillation("sine", 2.0, 0.4)
    faces = tuple(stretched_faces(0.05, DIAMETER / 10, uniform_height=5 * DIAMETER))
    common = dict(closure=closure, floor_roughness=DIAMETER)
    column = ColumnModel(ColumnSettings(faces=faces, area=1e-4, **common), forcing)
    grid = GridModel(GridSettings(faces=faces, length_x=0.03, length_y=0.02, nx=3, ny=2, **common), forcing)
    dt = 1e-3
    column.run(dt, 300)
    grid.run(dt, 300)
    assert np.array_equal(grid.velocity(), np.broadcast_to(column.velocity()[:, None, None], (len(faces) - 1, 2, 3)))
    assert np.array_equal(grid.x_faces.nu_t.numpy(), np.broadcast_to(column.eddy_viscosity(), (6, len(faces))))
    assert grid.floor_shear_stress() == column.floor_shear_stress()
    assert np.all(grid.z_faces.u.numpy() == 0.0) and np.all(grid.y_faces.u.numpy() == 0.0)


def test_progressive_wave_boundary_layer_has_the_phase_of_the_wave_along_x():
    """A laminar boundary layer under a progressive wave of small amplitude (Lamb 1932, §347;
    Longuet-Higgins 1953): at each x it is Stokes' second problem at the wave's local phase,
    u = U₁[sin θ − e^{−z/δ} sin(θ − z/δ)], θ = ω(t − x/c), c = L/T from the dispersion relation;
    the nonlinear terms are O(U₁/c) = 0.5 % here. Asked: amplitude within 1 % of U₁ and phase within
    1° at every height of 8 columns over one wavelength, 45° apart, so that the phase across them spans 360°."""
    period, depth = 2.0, 0.5
    length = 2.0 * math.pi / waves.wavenumber(depth, period, G)
    forcing = stokes_waves(0.004, period, depth, G, second_order=False)
    forcing = replace(forcing, wavelength=length)
    u1 = forcing.velocity_amplitude
    assert u1 / (length / period) < 0.01
    omega = 2.0 * math.pi / period
    delta = math.sqrt(2.0 * NU / omega)
    faces = stretched_faces(15.0 * delta, delta / 20.0)
    nx = 8
    grid = GridModel(GridSettings(faces=tuple(faces), length_x=length, length_y=0.01, nx=nx, closure="laminar"), forcing)
    steps = 1000
    dt = period / steps
    end = grid.run(dt, 3 * steps)
    times, profiles = [], []
    for n in range(1, steps + 1, 5):
        grid.run(dt, 5, end + (n - 1) * dt)
        times.append(end + (n + 4) * dt)
        profiles.append(grid.x_faces.u.numpy().copy())  # (columns, nz), on the x-faces x = i Δx
    times, profiles = np.array(times), np.array(profiles)
    z = grid.centres
    x_face = np.arange(nx) * length / nx
    for i in range(nx):
        theta = omega * (times[:, None] - x_face[i] * period / length)
        exact = u1 * (np.sin(theta) - np.exp(-z / delta) * np.sin(theta - z / delta))
        amplitude, phase = harmonic(times, profiles[:, i, :], omega)
        exact_amplitude, exact_phase = harmonic(times, exact, omega)
        assert np.max(np.abs(amplitude - exact_amplitude)) < 0.01 * u1, f"column {i}"
        assert np.degrees(np.max(np.abs(np.angle(np.exp(1j * (phase - exact_phase)))))) < 1.0, f"column {i}"


def random_3d_bed(count: int, length: float, width: float, *, seed: int = 3) -> ParticleSet:
    """Grains at random over a 3D box (overlaps are resolved by the first steps), the lowest
    quarter fixed."""
    rng = np.random.default_rng(seed)
    position = np.stack([rng.uniform(0, length, count), rng.uniform(0, width, count), rng.uniform(0.5, 4.0, count) * DIAMETER], axis=1)
    fixed = position[:, 2] < 1.2 * DIAMETER
    return ParticleSet(position=position, diameter=np.full(count, DIAMETER), density=RHO_S, fixed=fixed)


def grid_over(particles, length, width, forcing, *, nx, ny, motion="space", gravity=G * (1 - RHO / RHO_S), **settings) -> CoupledModel:
    grains = GranularModel(particles, PAPER_LAW, Box(length, True, [Wall((0, 0, 0), (0, 0, 1))], length_y=width), gravity=(0, 0, -gravity),
                           skin=0.2 * DIAMETER, motion=motion)
    faces = tuple(stretched_faces(0.03, DIAMETER / 10, uniform_height=6 * DIAMETER))
    grid = GridModel(GridSettings(faces=faces, length_x=length, length_y=width or DIAMETER, nx=nx, ny=ny, smoothing=1.25 * DIAMETER,
                                  **settings), forcing)
    return CoupledModel(grains, grid)


def assembled_operator(grid: GridModel) -> sparse.csr_matrix:
    """−∇·(T ∇) of the grid assembled here from its face coefficients: periodic x and y, no flux
    through the floor, p' = 0 on the top."""
    nx, ny, nz = grid.nx, grid.ny, grid.nz
    t = grid.transmissibility.numpy()  # (columns, nz, 3): west, south, bottom
    index = np.arange(nx * ny * nz).reshape(ny, nx, nz)
    rows, cols, values = [], [], []

    def couple(a, b, coefficient):
        rows.extend([a, b, a, b])
        cols.extend([a, b, b, a])
        values.extend([coefficient, coefficient, -coefficient, -coefficient])

    for j in range(ny):
        for i in range(nx):
            col = i + nx * j
            for k in range(nz):
                if nx > 1:
                    couple(index[j, i, k], index[j, (i - 1) % nx, k], t[col, k, 0])
                if ny > 1:
                    couple(index[j, i, k], index[(j - 1) % ny, i, k], t[col, k, 1])
                if k > 0:
                    couple(index[j, i, k], index[j, i, k - 1], t[col, k, 2])
            top = grid.z_faces.eps.numpy()[col, nz] * grid.z_faces.mobility.numpy()[col, nz]
            top += grid.mobile_fraction.numpy()[col, nz - 1] * grid.operator.grain_mobility
            rows.append(index[j, i, nz - 1])
            cols.append(index[j, i, nz - 1])
            values.append(top * grid.shape.dx * grid.shape.dy / (grid.faces[-1] - grid.centres[-1]))
    n = nx * ny * nz
    return sparse.csr_matrix((values, (rows, cols)), shape=(n, n))


def test_the_pressure_solve_matches_a_direct_solve_of_the_assembled_equation():
    """Grains settling in a 3D box over 3 × 2 columns make a pressure equation that varies in x, y
    and z. Its conjugate-gradient solution, started from the last step's p', equals scipy's
    direct solve (SuperLU) of the operator assembled here, within the asked tolerance, and stops
    iterating there."""
    particles = random_3d_bed(150, 12 * DIAMETER, 8 * DIAMETER)
    model = grid_over(particles, 12 * DIAMETER, 8 * DIAMETER, oscillation("sine", 2.0, 0.2), nx=3, ny=2, closure="laminar",
                      pressure_tolerance=1e-12, max_pressure_iterations=200)
    model.compute_forces(1e-5)
    model.step(1e-5, 200)
    grid = model.fluid
    taken, residual = grid.pressure_iterations()
    assert 0 < taken < 200 and residual <= 1e-12
    # the iterations after convergence were skipped (devices.ConditionalLaunches), inside the
    # grains' recorded loop: no later row of the solver's table was written
    assert grid.pressure_pending.numpy()[0] == 0 and not grid.solver_table.numpy()[taken + 1:].any()
    b = grid.rhs.numpy().reshape(grid.ny, grid.nx, grid.nz).ravel()
    direct = sparse_linalg.spsolve(assembled_operator(grid).tocsc(), b)
    p = grid.p.numpy().reshape(grid.ny, grid.nx, grid.nz).ravel()
    assert np.abs(b).max() > 0.0 and np.abs(direct).max() > 0.0
    assert np.allclose(p, direct, rtol=0, atol=1e-9 * np.abs(direct).max())


def test_flow_through_a_fixed_3d_bed_is_divergence_free():
    """With no grain moving, the mixture's volume conservation is ∇·(ε u) = 0: the superficial
    flux out of every cell, summed here over its six faces from the velocities and ε, vanishes
    (to the solver's tolerance) under a tunnel's free stream over a random fixed 3D bed."""
    particles = random_3d_bed(150, 12 * DIAMETER, 8 * DIAMETER)
    particles.fixed[:] = True
    model = grid_over(particles, 12 * DIAMETER, 8 * DIAMETER, oscillation("sine", 2.0, 0.3), nx=3, ny=2, closure="mixing_length",
                      pressure_tolerance=1e-12, max_pressure_iterations=200)
    model.compute_forces(1e-5)
    model.step(1e-5, 50)
    grid = model.fluid
    nx, ny, nz = grid.nx, grid.ny, grid.nz
    dx, dy, dz = grid.shape.dx, grid.shape.dy, np.diff(grid.faces)
    fx = (grid.x_faces.eps.numpy() * grid.x_faces.u.numpy()).reshape(ny, nx, nz)
    fy = (grid.y_faces.eps.numpy() * grid.y_faces.u.numpy()).reshape(ny, nx, nz)
    fz = (grid.z_faces.eps.numpy() * grid.z_faces.u.numpy()).reshape(ny, nx, nz + 1)
    outflow = (np.roll(fx, -1, axis=1) - fx) * dy * dz + (np.roll(fy, -1, axis=0) - fy) * dx * dz + (fz[..., 1:] - fz[..., :-1]) * dx * dy
    scale = np.abs(fx).max() * dy * dz.max()
    assert np.abs(grid.eps.numpy() - 1.0).max() > 0.3  # the bed is there
    assert np.abs(fz).max() > 1e-6 * np.abs(fx).max()  # and the flow goes over and through it
    assert np.abs(outflow).max() < 1e-9 * scale


@pytest.mark.parametrize("columns", [2, 1])
def test_drag_on_every_layer_of_a_fixed_bed_is_ergun(columns):
    """Upward flow at superficial q through a fixed bed of six hexagonal layers of plane grains (the
    water column's test, on the grid). Ergun (1952): ΔP/L = 150 μ q φ²/(ε³ d²) + 1.75 ρ q² φ/(ε³ d),
    so each grain of a uniform bed carries ΔP/L · V_p/φ, φ = π/(3√3) in the one-grain slab. Asked:
    the fluid force (drag + pressure, here the grid's own p') on every layer, the top and the
    bottom one included, within 10 %, on two columns and on one."""
    particles, row = hex_bed(10, 6)
    q = 0.02
    model = grid_over(particles, 10 * DIAMETER, 0.0, steady(), nx=columns, ny=1, motion="plane", closure="laminar", drag="gidaspow",
                      inflow_velocity=q, gravity=0.0)
    model.compute_forces(1e-5)
    model.step(1e-5, 20)
    g = model.granular
    force = g.drag_coefficient.numpy() * g.fluid_velocity.numpy()[:, 2] + g.external_force.numpy()[:, 2]
    per_grain = ergun_force_per_grain(q, math.pi / (3.0 * math.sqrt(3.0)))
    for r in range(6):
        assert force[row == r].mean() == pytest.approx(per_grain, rel=0.10), f"layer {r}"


def test_grain_and_fluid_drag_cancel_over_a_3d_bed_in_a_tunnel():
    """Mobile 3D grains under an oscillating free stream on 3 × 2 columns: at each exchange the
    drag the grains receive is what the fluid gives up (Newton's third law, to round-off)."""
    particles = random_3d_bed(150, 12 * DIAMETER, 8 * DIAMETER)
    model = grid_over(particles, 12 * DIAMETER, 8 * DIAMETER, oscillation("sine", 2.0, 0.3), nx=3, ny=2, closure="mixing_length")
    dt = 1e-5
    model.compute_forces(dt)
    for _ in range(4):
        model.step(dt, 500)
        on_grains, on_fluid = model.momentum_exchange()
        scale = np.abs(model.granular.drag_coefficient.numpy()).sum() * 0.3
        assert np.allclose(on_grains, -on_fluid, atol=1e-12 * scale + 1e-15)
    assert np.abs(model.velocities()[~particles.fixed, 1]).max() > 0.0  # they move in y too


def test_the_grid_serves_3d_grain_kernels_a_planar_state_unchanged():
    """Grains moving in space, in the slice, see the grid as the plane kernels do: the same
    planar state gives the same positions, drag and fluid to the bit through a thousand coupled
    steps over four columns."""
    results = []
    for motion in ("plane", "space"):
        particles, _ = hex_bed(10, 4, fixed=False)
        particles.fixed[:10] = True
        model = grid_over(particles, 10 * DIAMETER, 0.0, oscillation("sine", 2.0, 0.3), nx=4, ny=1, motion=motion, closure="mixing_length")
        model.compute_forces(1e-5)
        model.step(1e-5, 1000)
        results.append((model.positions()[:, [0, 2]], model.granular.drag_coefficient.numpy(), model.fluid.x_faces.u.numpy(), model.fluid.p.numpy()))
    for plane, space in zip(*results):
        assert np.array_equal(plane, space)
