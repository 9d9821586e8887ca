"""The extended grid's pressure equation, A p' = b, by conjugate gradients preconditioned with
exact line solves along z.

A is the seven-point operator −∇·(ε m ∇) of :mod:`wavebed.fluid.grid_kernels` (periodic in x and
y, ∂p'/∂z = 0 on the floor, p' = 0 on the top): symmetric positive definite. The cells are much
thinner than they are wide near the bed (Δz = d/10 against Δx of a few d), so the vertical
coupling dominates; the preconditioner's line part M_L solves each column's tridiagonal part of A
exactly (line Jacobi; Thomas, one thread per column), which removes that anisotropy. What it
leaves are the modes alike in every column and smooth along it: for those the horizontal
couplings cancel in A but weigh in M_L's diagonal, and in a tall column of fine cells (its
vertical coupling weak at the largest scales) their preconditioned eigenvalues fall towards 0.
A coarse correction on the plane averages removes them: M⁻¹ = M_L⁻¹ + Rᵀ A_c⁻¹ R, R summing each
level over the columns, A_c = R A Rᵀ the columns' vertical couplings summed, tridiagonal, factored
once per solve (a two-level additive Schwarz preconditioner whose coarse space is the water
column; Toselli & Widlund 2005, *Domain Decomposition Methods*, ch. 2). M is symmetric positive
definite, so the iteration is the standard preconditioned CG (Saad 2003, *Iterative Methods for
Sparse Linear Systems*, 2nd ed., alg. 9.1), started from the last step's p'.

Every iteration is five launches of fixed shape, so that a step's solve is recorded once and
replayed (a CUDA graph on a GPU). The scalars of iteration n live in row n of a small table
(r·z, d·Ad, r·r, done); once ‖r‖ ≤ tol ‖b‖ a row is marked done, the solve is no longer
``pending``, and the remaining iterations of that step are skipped (each is a conditional node of
the recorded step: ``devices.ConditionalLaunches``). The health check reads the table: a solve that used every iteration
without converging stops the run.
"""

from __future__ import annotations

import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.fluid.grid_kernels import Faces, GridShape, column_at

f64 = wp.float64
vec3 = wp.vec3d

wp.set_module_options(MODULE_OPTIONS)

RZ, DQ, RR, DONE = 0, 1, 2, 3


# --- the pressure equation and the correction ----------------------------------------------------------


@wp.kernel
def pressure_system(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    shape: GridShape,
    density: f64,
    grain_density: f64,
    inflow: f64,
    dt: f64,
    x_faces: Faces,
    y_faces: Faces,
    z_faces: Faces,
    face_solid_flux: wp.array2d(dtype=vec3),
    mobile_fraction: wp.array2d(dtype=f64),
    transmissibility: wp.array2d(dtype=vec3),
    rhs: wp.array2d(dtype=f64),
):
    """Per cell: the mobilities m = Δt ε/(ρ ε + Δt K) of its west, south and bottom faces (and of
    the top face of a top cell); the coefficients T = ε m A_f/h of ∇·(ε m ∇p') on the first three,
    transmissibility[col, k] = (T_west, T_south, T_bottom) (the top face's: ``top_coefficient``);
    and the right side b = −∫∇·(ε u* + φ ū_p) dV, the cell's net outflow negated. The mobile
    grains answer the same pressure over the fluid step, their flux changing by −φ_m Δt/ρ_s ∇p'
    (as in the in-bed grid), so T = (ε m + φ_m Δt/ρ_s) A_f/h: without it, the pressure that the
    grains' last flux calls for overshoots, and the grains and p' oscillate."""
    col, k = wp.tid()
    nx = shape.nx
    nz = shape.nz
    i = col % nx
    j = col / nx
    east = column_at(i + 1, j, shape)
    north = column_at(i, j + 1, shape)
    dx = shape.dx
    dy = shape.dy
    dz = z_face[k + 1] - z_face[k]
    grains = dt / grain_density
    west = column_at(i - 1, j, shape)
    south = column_at(i, j - 1, shape)
    e = x_faces.eps[col, k]
    m = dt * e / (density * e + dt * x_faces.drag[col, k])
    x_faces.mobility[col, k] = m
    t_west = (e * m + f64(0.5) * (mobile_fraction[west, k] + mobile_fraction[col, k]) * grains) * dy * dz / dx
    e = y_faces.eps[col, k]
    m = dt * e / (density * e + dt * y_faces.drag[col, k])
    y_faces.mobility[col, k] = m
    t_south = (e * m + f64(0.5) * (mobile_fraction[south, k] + mobile_fraction[col, k]) * grains) * dx * dz / dy
    t_bottom = f64(0.0)
    if k > 0:
        e = z_faces.eps[col, k]
        m = dt * e / (density * e + dt * z_faces.drag[col, k])
        z_faces.mobility[col, k] = m
        below = z_face[k] - z_face[k - 1]
        mobile = (below * mobile_fraction[col, k - 1] + dz * mobile_fraction[col, k]) / (below + dz)
        t_bottom = (e * m + mobile * grains) * dx * dy / (z_centre[k] - z_centre[k - 1])
    if k == nz - 1:
        e = z_faces.eps[col, nz]
        m = dt * e / (density * e + dt * z_faces.drag[col, nz])
        z_faces.mobility[col, nz] = m
    transmissibility[col, k] = vec3(t_west, t_south, t_bottom)
    # superficial flux ε u* + φ ū_p on the six faces
    west_flux = x_faces.eps[col, k] * x_faces.u[col, k] + face_solid_flux[col, k][0]
    east_flux = x_faces.eps[east, k] * x_faces.u[east, k] + face_solid_flux[east, k][0]
    south_flux = y_faces.eps[col, k] * y_faces.u[col, k] + face_solid_flux[col, k][1]
    north_flux = y_faces.eps[north, k] * y_faces.u[north, k] + face_solid_flux[north, k][1]
    bottom_flux = inflow
    if k > 0:
        bottom_flux = z_faces.eps[col, k] * z_faces.u[col, k] + face_solid_flux[col, k][2]
    top_flux = z_faces.eps[col, k + 1] * z_faces.u[col, k + 1] + face_solid_flux[col, k + 1][2]
    if nx == 1:
        east_flux = west_flux
    if shape.ny == 1:
        north_flux = south_flux
    outflow = (east_flux - west_flux) * dy * dz + (north_flux - south_flux) * dx * dz + (top_flux - bottom_flux) * dx * dy
    rhs[col, k] = -outflow


@wp.func
def top_coefficient(
    z_face: wp.array(dtype=f64), z_centre: wp.array(dtype=f64), shape: GridShape, z_faces: Faces,
    mobile_fraction: wp.array2d(dtype=f64), grain_mobility: f64, col: wp.int32,
) -> f64:
    """T_top of a top cell: its coupling to p' = 0 on the top face."""
    nz = shape.nz
    mobility = z_faces.eps[col, nz] * z_faces.mobility[col, nz] + mobile_fraction[col, nz - 1] * grain_mobility
    return mobility * shape.dx * shape.dy / (z_face[nz] - z_centre[nz - 1])


@wp.kernel
def project(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    shape: GridShape,
    p: wp.array2d(dtype=f64),
    x_faces: Faces,
    y_faces: Faces,
    z_faces: Faces,
):
    """u = u* − m ∇p' on the west, south and bottom faces of each cell (and the top face of a top
    cell, with p' = 0 on it)."""
    col, k = wp.tid()
    nx = shape.nx
    nz = shape.nz
    i = col % nx
    j = col / nx
    if nx > 1:
        x_faces.u[col, k] = x_faces.u[col, k] - x_faces.mobility[col, k] * (p[col, k] - p[column_at(i - 1, j, shape), k]) / shape.dx
    if shape.ny > 1:
        y_faces.u[col, k] = y_faces.u[col, k] - y_faces.mobility[col, k] * (p[col, k] - p[column_at(i, j - 1, shape), k]) / shape.dy
    if k > 0:
        z_faces.u[col, k] = z_faces.u[col, k] - z_faces.mobility[col, k] * (p[col, k] - p[col, k - 1]) / (z_centre[k] - z_centre[k - 1])
    if k == nz - 1:
        z_faces.u[col, nz] = z_faces.u[col, nz] + z_faces.mobility[col, nz] * p[col, k] / (z_face[nz] - z_centre[k])



@wp.struct
class Operator:
    z_face: wp.array(dtype=f64)
    z_centre: wp.array(dtype=f64)
    shape: GridShape
    z_faces: Faces  # the top faces' ε and mobility
    transmissibility: wp.array2d(dtype=vec3)  # (T_west, T_south, T_bottom) of each cell
    mobile_fraction: wp.array2d(dtype=f64)  # of the top cells, whose grains answer p' too
    grain_mobility: f64  # Δt/ρ_s


@wp.func
def couplings(op: Operator, col: wp.int32, k: wp.int32) -> wp.vec4d:
    """(T_x,west + T_x,east, T_y,south + T_y,north, T_bottom, T_top) of a cell; a direction with a
    single cell has no coupling (its neighbour is itself)."""
    nx = op.shape.nx
    nz = op.shape.nz
    i = col % nx
    j = col / nx
    t = op.transmissibility[col, k]
    horizontal_x = f64(0.0)
    if nx > 1:
        horizontal_x = t[0] + op.transmissibility[column_at(i + 1, j, op.shape), k][0]
    horizontal_y = f64(0.0)
    if op.shape.ny > 1:
        horizontal_y = t[1] + op.transmissibility[column_at(i, j + 1, op.shape), k][1]
    top = f64(0.0)
    if k < nz - 1:
        top = op.transmissibility[col, k + 1][2]
    else:
        top = top_coefficient(op.z_face, op.z_centre, op.shape, op.z_faces, op.mobile_fraction, op.grain_mobility, col)
    return wp.vec4d(horizontal_x, horizontal_y, t[2], top)


@wp.func
def apply_operator(op: Operator, p: wp.array2d(dtype=f64), col: wp.int32, k: wp.int32) -> f64:
    """(A p)_c = Σ_f T_f (p_c − p_neighbour), the top face's neighbour p' = 0."""
    nx = op.shape.nx
    nz = op.shape.nz
    i = col % nx
    j = col / nx
    here = p[col, k]
    t = op.transmissibility[col, k]
    result = f64(0.0)
    if nx > 1:
        east = column_at(i + 1, j, op.shape)
        result += t[0] * (here - p[column_at(i - 1, j, op.shape), k]) + op.transmissibility[east, k][0] * (here - p[east, k])
    if op.shape.ny > 1:
        north = column_at(i, j + 1, op.shape)
        result += t[1] * (here - p[column_at(i, j - 1, op.shape), k]) + op.transmissibility[north, k][1] * (here - p[north, k])
    if k > 0:
        result += t[2] * (here - p[col, k - 1])
    if k < nz - 1:
        result += op.transmissibility[col, k + 1][2] * (here - p[col, k + 1])
    else:
        result += top_coefficient(op.z_face, op.z_centre, op.shape, op.z_faces, op.mobile_fraction, op.grain_mobility, col) * here
    return result


@wp.kernel
def clear_table(table: wp.array2d(dtype=f64), norm: wp.array(dtype=f64), pending: wp.array(dtype=wp.int32)):
    """A new solve: the table and ‖b‖² cleared, and the solve pending until a row is done."""
    row = wp.tid()
    for n in range(4):
        table[row, n] = f64(0.0)
    if row == 0:
        norm[0] = f64(0.0)
        pending[0] = 1


@wp.kernel
def start_residual(op: Operator, b: wp.array2d(dtype=f64), p: wp.array2d(dtype=f64), r: wp.array2d(dtype=f64), norm: wp.array(dtype=f64)):
    """r = b − A p (p: the last step's pressure) and ‖b‖²."""
    col, k = wp.tid()
    r[col, k] = b[col, k] - apply_operator(op, p, col, k)
    wp.atomic_add(norm, 0, b[col, k] * b[col, k])


@wp.kernel
def update_and_precondition(
    op: Operator,
    iteration: wp.int32,
    direction: wp.array2d(dtype=f64),
    q: wp.array2d(dtype=f64),
    table: wp.array2d(dtype=f64),
    p: wp.array2d(dtype=f64),
    r: wp.array2d(dtype=f64),
    z: wp.array2d(dtype=f64),
    sweep: wp.array2d(dtype=f64),
    pivot: wp.array2d(dtype=f64),
    level_residual: wp.array(dtype=f64),
):
    """One column: p += α d, r −= α q (iteration ≥ 0, α = r·z/d·q), then the line part of the
    preconditioner, z = M_L⁻¹ r, by the Thomas algorithm on the column's tridiagonal part of A,
    factored once per solve (iteration −1: the modified upper coefficients c′_k into ``sweep``,
    the inverse pivots into ``pivot``); and its r into R r, the sums over the columns level by
    level, for the coarse part."""
    col = wp.tid()
    nz = op.shape.nz
    if iteration >= 0:
        alpha = table[iteration, RZ] / table[iteration, DQ]
        for k in range(nz):
            p[col, k] = p[col, k] + alpha * direction[col, k]
            r[col, k] = r[col, k] - alpha * q[col, k]
    else:
        previous_c = f64(0.0)
        for k in range(nz):
            t = couplings(op, col, k)
            lower = wp.where(k > 0, -t[2], f64(0.0))
            inverse = f64(1.0) / (t[0] + t[1] + t[2] + t[3] - lower * previous_c)
            previous_c = wp.where(k < nz - 1, -t[3], f64(0.0)) * inverse
            sweep[col, k] = previous_c
            pivot[col, k] = inverse
    previous_d = f64(0.0)
    for k in range(nz):
        lower = wp.where(k > 0, -op.transmissibility[col, k][2], f64(0.0))
        previous_d = (r[col, k] - lower * previous_d) * pivot[col, k]
        z[col, k] = previous_d
    for n in range(nz - 1):
        k = nz - 2 - n
        z[col, k] = z[col, k] - sweep[col, k] * z[col, k + 1]
    for k in range(nz):
        wp.atomic_add(level_residual, k, r[col, k])


@wp.kernel
def factor_coarse(op: Operator, coarse: wp.array2d(dtype=f64)):
    """One thread: the coarse operator A_c = R A Rᵀ (R sums each level over the columns: the
    horizontal couplings cancel, leaving the columns' vertical couplings summed, tridiagonal) and
    its Thomas factors: coarse[k] = (c′_k, 1/pivot_k)."""
    n = op.shape.nx * op.shape.ny
    nz = op.shape.nz
    previous_c = f64(0.0)
    for k in range(nz):
        below = f64(0.0)
        above = f64(0.0)
        for col in range(n):
            t = couplings(op, col, k)
            below += t[2]
            above += t[3]
        lower = wp.where(k > 0, -below, f64(0.0))
        inverse = f64(1.0) / (below + above - lower * previous_c)
        previous_c = wp.where(k < nz - 1, -above, f64(0.0)) * inverse
        coarse[k, 0] = previous_c
        coarse[k, 1] = inverse
        coarse[k, 2] = lower


@wp.kernel
def solve_coarse(op: Operator, iteration: wp.int32, coarse: wp.array2d(dtype=f64), table: wp.array2d(dtype=f64),
                 level_residual: wp.array(dtype=f64), correction: wp.array(dtype=f64)):
    """One thread: y = A_c⁻¹ R r by the Thomas factors; R r is cleared for the next iteration."""
    nz = op.shape.nz
    previous = f64(0.0)
    for k in range(nz):
        previous = (level_residual[k] - coarse[k, 2] * previous) * coarse[k, 1]
        correction[k] = previous
        level_residual[k] = f64(0.0)
    for m in range(nz - 1):
        k = nz - 2 - m
        correction[k] = correction[k] - coarse[k, 0] * correction[k + 1]


@wp.kernel
def finish_preconditioning(op: Operator, iteration: wp.int32, correction: wp.array(dtype=f64), table: wp.array2d(dtype=f64),
                           r: wp.array2d(dtype=f64), z: wp.array2d(dtype=f64)):
    """One column: z = M_L⁻¹ r + Rᵀ A_c⁻¹ R r (the two-level additive preconditioner, symmetric
    positive definite as the sum of two such), then r·z and r·r into the next row."""
    col = wp.tid()
    nz = op.shape.nz
    rz = f64(0.0)
    rr = f64(0.0)
    for k in range(nz):
        z[col, k] = z[col, k] + correction[k]
        rz += r[col, k] * z[col, k]
        rr += r[col, k] * r[col, k]
    wp.atomic_add(table, iteration + 1, RZ, rz)
    wp.atomic_add(table, iteration + 1, RR, rr)


@wp.kernel
def new_direction(
    iteration: wp.int32,
    tolerance: f64,
    z: wp.array2d(dtype=f64),
    norm: wp.array(dtype=f64),
    table: wp.array2d(dtype=f64),
    direction: wp.array2d(dtype=f64),
    pending: wp.array(dtype=wp.int32),
):
    """Row n + 1 is done once ‖r‖ ≤ tol ‖b‖, and the solve no longer pending (the later
    iterations are skipped: an iteration runs only while the solve is pending, so none of them
    finds its row done); else d = z + β d, β = (r·z)_{n+1}/(r·z)_n."""
    col, k = wp.tid()
    row = iteration + 1
    if table[row, RR] <= tolerance * tolerance * norm[0]:
        table[row, DONE] = f64(1.0)
        pending[0] = 0
        return
    beta = f64(0.0)
    if iteration >= 0:
        beta = table[row, RZ] / table[iteration, RZ]
    direction[col, k] = z[col, k] + beta * direction[col, k]


@wp.kernel
def apply_to_direction(op: Operator, iteration: wp.int32, direction: wp.array2d(dtype=f64), table: wp.array2d(dtype=f64), q: wp.array2d(dtype=f64)):
    """q = A d and d·q."""
    col, k = wp.tid()
    value = apply_operator(op, direction, col, k)
    q[col, k] = value
    wp.atomic_add(table, iteration, DQ, value * direction[col, k])
