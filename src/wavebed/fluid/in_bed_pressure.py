"""The in-bed grid's pressure: the mixture's Poisson equation on the MAC grid with the grains' drag
implicit in the face mobilities, solved by banded Cholesky (``direct``) or SOR, and the
projection of the predicted velocity (MODEL.md §3)."""

from __future__ import annotations

import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.fluid.in_bed_kernels import (
    Grid,
    TopRow,
    cell,
    solid_flux_x,
    solid_flux_z,
    u_face,
    u_face_porosity,
    w_face,
    w_face_porosity,
)

f64 = wp.float64
vec3 = wp.vec3d

wp.set_module_options(MODULE_OPTIONS)


@wp.func
def pressure_stencil(
    coefficient_u: wp.array(dtype=f64), coefficient_w: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid
) -> wp.vec4d:
    """Weights of the west, east, south and north neighbours of cell (i, k) in the pressure
    equation: zero across faces of fixed flux (open sides, the bottom) and across the top face,
    whose Dirichlet value goes into the diagonal and the right-hand side instead."""
    west = wp.where(grid.periodic != 0 or i > 0, coefficient_u[u_face(i, k, grid)], f64(0.0))
    east = wp.where(grid.periodic != 0 or i < grid.nx - 1, coefficient_u[u_face(i + 1, k, grid)], f64(0.0))
    south = wp.where(k > 0, coefficient_w[w_face(i, k, grid)], f64(0.0))
    north = wp.where(k < grid.nz - 1, coefficient_w[w_face(i, k + 1, grid)], f64(0.0))
    return wp.vec4d(west, east, south, north)


@wp.struct
class PressureSystem:
    """What the pressure equation is made from (the predictor's u*, w* and face coefficients, ε
    and ū_p, the grid and its top row) and what ``assemble_pressure`` makes of it (rhs, the
    inverted diagonal and the neighbour weights), for either solver."""

    u_star: wp.array(dtype=f64)
    w_star: wp.array(dtype=f64)
    eps: wp.array(dtype=f64)
    grain_velocity: wp.array(dtype=vec3)
    coefficient_u: wp.array(dtype=f64)
    coefficient_w: wp.array(dtype=f64)
    grid: Grid
    top: TopRow
    rhs: wp.array(dtype=f64)
    inverse_diagonal: wp.array(dtype=f64)
    weights: wp.array(dtype=wp.vec4d)


@wp.func
def assemble_pressure(system: PressureSystem):
    """The pressure equation of the volume-conserving mixture, cell by cell,

        ∇·[(ε b + φ_m Δt/ρ_s) ∇p'] = ∇·(ε u*) + ∇·((1−ε) ū_p),

    as  p'_c / D_c − Σ a_n p'_n = −rhs_c: the neighbour weights a (west, east, south, north), the
    inverted diagonal D_c and rhs. The last term is ∂ε/∂t by the grains' continuity; the
    φ_m Δt/ρ_s part of the operator, φ_m the solid fraction of the mobile grains, is their own
    response to −V_p∇p' within the step. Left out, the explicit feedback of ∂ε/∂t on the grains is
    unstable where pores are narrow (ε ≈ 0.1 of the area scheme): the fluid displaced by a moving
    grain then weighs several times the grain. Faces with a fixed flux (bottom, open sides) carry
    no pressure term; the top face is Dirichlet half a cell above the top centres, folded into the
    diagonal and rhs."""
    grid = system.grid
    eps = system.eps
    grain_velocity = system.grain_velocity
    nx = grid.nx
    nz = grid.nz
    for k in range(nz):
        for i in range(nx):
            c = i + nx * k
            divergence = (
                u_face_porosity(eps, i + 1, k, grid) * system.u_star[u_face(i + 1, k, grid)]
                - u_face_porosity(eps, i, k, grid) * system.u_star[u_face(i, k, grid)]
                + solid_flux_x(eps, grain_velocity, i + 1, k, grid) - solid_flux_x(eps, grain_velocity, i, k, grid)
            ) / grid.dx + (
                w_face_porosity(eps, i, k + 1, grid) * system.w_star[w_face(i, k + 1, grid)]
                - w_face_porosity(eps, i, k, grid) * system.w_star[w_face(i, k, grid)]
                + solid_flux_z(eps, grain_velocity, i, k + 1, grid) - solid_flux_z(eps, grain_velocity, i, k, grid)
            ) / grid.dz
            a = pressure_stencil(system.coefficient_u, system.coefficient_w, i, k, grid)
            system.weights[c] = a
            total = a[0] + a[1] + a[2] + a[3]
            if k == nz - 1:
                top_face = system.coefficient_w[w_face(i, k + 1, grid)]
                total += f64(2.0) * top_face
                divergence -= f64(2.0) * top_face * system.top.p[i]
            system.inverse_diagonal[c] = f64(1.0) / total
            system.rhs[c] = divergence


@wp.func
def neighbour_sum(p: wp.array(dtype=f64), a: wp.vec4d, i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    """Σ a_n p'_n over the four neighbours; cell() clamps, so an absent neighbour is read in range
    and weighted by zero."""
    return (
        a[0] * p[cell(i - 1, k, grid)] + a[1] * p[cell(i + 1, k, grid)]
        + a[2] * p[cell(i, k - 1, grid)] + a[3] * p[cell(i, k + 1, grid)]
    )


@wp.kernel
def solve_pressure(
    system: PressureSystem,
    tolerance: f64,
    max_iterations: wp.int32,
    relaxation: f64,
    p: wp.array(dtype=f64),
    status: wp.array(dtype=f64),
):
    """The pressure equation (``assemble_pressure``) by SOR in one launch, warm-started from the
    last pressure, until no cell changes by more than ``tolerance``.
    status = [sweeps, largest change of the last sweep, its cell]."""
    assemble_pressure(system)
    grid = system.grid
    nx = grid.nx
    nz = grid.nz
    sweeps = int(0)
    change = f64(0.0)
    worst = int(0)
    converged = int(0)
    while sweeps < max_iterations and converged == 0:
        change = f64(0.0)
        for k in range(nz):
            for i in range(nx):
                c = i + nx * k
                delta = relaxation * ((neighbour_sum(p, system.weights[c], i, k, grid) - system.rhs[c]) * system.inverse_diagonal[c] - p[c])
                p[c] = p[c] + delta
                if wp.abs(delta) > change:
                    change = wp.abs(delta)
                    worst = c
        sweeps += 1
        if change < tolerance:
            converged = 1
    status[0] = f64(float(sweeps))
    status[1] = change
    status[2] = f64(float(worst))


@wp.kernel
def solve_pressure_direct(
    system: PressureSystem,
    position: wp.array(dtype=wp.int32),
    cell_at: wp.array(dtype=wp.int32),
    band: wp.array2d(dtype=f64),
    work: wp.array(dtype=f64),
    p: wp.array(dtype=f64),
    status: wp.array(dtype=f64),
):
    """The pressure equation (``assemble_pressure``) solved exactly, in one launch: its matrix
    A = D⁻¹ − Σ a is symmetric and diagonally dominant (strictly in the top row, whose Dirichlet
    face ties every column down), so positive definite, and banded once the cells are numbered
    along the shorter side of the grid (``position``: cell → row of A, ``cell_at`` its inverse;
    bandwidth b = band.shape[1] − 1). A banded Cholesky factorisation A = L Lᵀ (Golub & Van Loan,
    *Matrix Computations*, 4th ed., alg. 4.3.5) costs N b²/2 for N cells, then one forward and
    one backward substitution. ``band`` holds row n of L as L[n, n − j] in column j.
    status = [1, the largest change an SOR sweep would still make (the solve's residual over the
    diagonal), its cell]."""
    assemble_pressure(system)
    grid = system.grid
    nx = grid.nx
    nz = grid.nz
    count = nx * nz
    b = band.shape[1] - 1
    for n in range(count):
        for j in range(b + 1):
            band[n, j] = f64(0.0)
    for k in range(nz):
        for i in range(nx):
            c = i + nx * k
            n = position[c]
            a = system.weights[c]
            band[n, 0] += f64(1.0) / system.inverse_diagonal[c]
            neighbours = wp.vec4i(cell(i - 1, k, grid), cell(i + 1, k, grid), cell(i, k - 1, grid), cell(i, k + 1, grid))
            for side in range(4):
                # each coupling is stored once, in the later row; a cell its own neighbour (one
                # periodic column) couples to itself
                m = position[neighbours[side]]
                if m <= n:
                    band[n, n - m] -= a[side]
    for n in range(count):
        first = wp.max(n - b, 0)
        for j in range(first, n + 1):
            s = band[n, n - j]
            for l in range(first, j):
                s -= band[n, n - l] * band[j, j - l]
            if j < n:
                band[n, n - j] = s / band[j, 0]
            else:
                band[n, 0] = wp.sqrt(s)
    for n in range(count):
        s = -system.rhs[cell_at[n]]
        for l in range(wp.max(n - b, 0), n):
            s -= band[n, n - l] * work[l]
        work[n] = s / band[n, 0]
    for step in range(count):
        row = count - 1 - step
        s = work[row]
        for m in range(row + 1, wp.min(row + b + 1, count)):
            s -= band[m, m - row] * work[m]
        work[row] = s / band[row, 0]
    for n in range(count):
        p[cell_at[n]] = work[n]
    change = f64(0.0)
    worst = int(0)
    for k in range(nz):
        for i in range(nx):
            c = i + nx * k
            residual = wp.abs((neighbour_sum(p, system.weights[c], i, k, grid) - system.rhs[c]) * system.inverse_diagonal[c] - p[c])
            if residual > change:
                change = residual
                worst = c
    status[0] = f64(1.0)
    status[1] = change
    status[2] = f64(float(worst))


@wp.kernel
def project(
    u_star: wp.array(dtype=f64),
    w_star: wp.array(dtype=f64),
    p: wp.array(dtype=f64),
    mobility_u: wp.array(dtype=f64),
    mobility_w: wp.array(dtype=f64),
    grid: Grid,
    top: TopRow,
    u: wp.array(dtype=f64),
    w: wp.array(dtype=f64),
    gradient_u: wp.array(dtype=f64),
    gradient_w: wp.array(dtype=f64),
):
    """u = u* − b ∇p' on faces with a pressure term; faces of fixed flux keep u* (and have no
    gradient). ∇p' is kept on the faces for the exchange to interpolate to the grains."""
    t = wp.tid()
    u_faces = (grid.nx + 1) * grid.nz
    if t < u_faces:
        i = t % (grid.nx + 1)
        k = t / (grid.nx + 1)
        if grid.periodic == 0 and (i == 0 or i == grid.nx):
            u[t] = u_star[t]
            gradient_u[t] = f64(0.0)
        else:
            ii = wp.where(i == grid.nx, 0, i)
            gradient = (p[cell(ii, k, grid)] - p[cell(ii - 1, k, grid)]) / grid.dx
            u[t] = u_star[t] - mobility_u[u_face(ii, k, grid)] * gradient
            gradient_u[t] = gradient
    else:
        f = t - u_faces
        i = f % grid.nx
        k = f / grid.nx
        if k == 0:
            w[f] = w_star[f]
            gradient_w[f] = f64(0.0)
        else:
            if k == grid.nz:
                gradient = (top.p[i] - p[cell(i, grid.nz - 1, grid)]) / (f64(0.5) * grid.dz)
            else:
                gradient = (p[cell(i, k, grid)] - p[cell(i, k - 1, grid)]) / grid.dz
            w[f] = w_star[f] - mobility_w[f] * gradient
            gradient_w[f] = gradient


