"""Warp kernels of the extended grid: the volume-averaged fluid on a staggered x–y–z grid from the
floor, through the bed, to a top above the boundary layer, and its coupling to the grains.

The grid is nx × ny columns of Δx × Δy, periodic in x and y, each of the nz stretched cells of the
water column (faces z_0 = 0 < … < z_nz, the top). Arrays are 2D, [column, k] with column
i + nx j: u on the west face of each cell, v on its south face, w on its bottom face (k = 0..nz,
w[·, nz] the top). For the interstitial velocity u = (u, v, w) and the porosity ε (Revil-Baudard
& Chauchat 2013; Maurin et al. 2015; the water column's equation with the horizontal terms):

    ε ∂u/∂t + ε (u·∇)u = ε (dU∞/dt(t − x/c) + G) x̂ − (ε/ρ) ∇p' + ∇_h·(ε ν_e ∇_h u)
                         + ∂/∂z (ε ν_e ∂u/∂z) + (S − K u)/ρ,         ν_e = ν + ν_t,
    ∇·(ε u + φ ū_p) = 0                                               (the mixture's volume).

Each u-face column is a water column: its closure (``physics/closures``) makes ν_t from its own
u and ε, and its vertical diffusion and drag are implicit (the column's ``advance_velocity``),
so that a horizontally uniform state steps exactly as the column does. Advection (first-order
upwind) and horizontal diffusion are explicit; v takes the ν_t of the u-columns around it and
w that of the two beside it. A fractional step then projects the predicted velocity u* onto the
mixture's volume conservation, with the drag implicit in the correction (as in the in-bed grid):

    u = u* − m ∇p',   m = Δt ε/(ρ ε + Δt K),   ∇·(ε m ∇p') = ∇·(ε u* + φ ū_p),

p' = 0 at the top (an open top: water the bed displaces leaves through it), ∂p'/∂z = 0 at the
floor. The pressure equation is symmetric positive definite and is solved by conjugate gradients
(:mod:`wavebed.fluid.grid_pressure`).

Grains meet the grid on the cell centres (the nodes): each grain's volume is shared among the four
columns around it linearly in x and y (cloud-in-cell) and among the cells of each column by the
exact sphere–slab volumes, so that ε conserves the grains' volume to round-off. A grain reads
what a node sees, linear in x, y and z between the eight nodes around it: ε over the column's
masked biweight kernel (``bed_average``), u averaged over a sphere (``sphere_average``), both
shared with the water column, and ∂p'/∂z over the masked kernel too; and it leaves its drag coefficient c = β V_p/(1 − ε) and c u_p on
the same nodes with the same weights, which ``spread`` hands to the cells with the transpose of
the sphere average. So the exchange conserves momentum exactly, and a horizontally uniform bed
sees what it sees in the column.
"""

from __future__ import annotations


import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.fluid.column_kernels import (
    ColumnConstants,
    ForcingTable,
    Stencils,
    bed_average,
    make_advance_velocity,
    node_below,
    sphere_average,
    table_value,
)
from wavebed.fluid.exact_sums import add_exactly
from wavebed.fluid.exchange import Sampling, samplings
from wavebed.fluid.slabs import GridShape, horizontal_weights, locate, wrap
from wavebed.physics import closures, walls
from wavebed.physics.closures import Column

f64 = wp.float64
vec3 = wp.vec3d

wp.set_module_options(MODULE_OPTIONS)

# the grid's columns have no side walls (column.channel_width is refused there): the law is never evaluated
advance_velocity = make_advance_velocity(walls.side_wall_laws[walls.DEFAULT])


@wp.struct
class Faces:
    """A velocity component on its faces: the column arrays a water column step works on."""

    u: wp.array2d(dtype=f64)  # the velocity on the faces
    eps: wp.array2d(dtype=f64)  # ε at the faces
    drag: wp.array2d(dtype=f64)  # K at the faces
    source: wp.array2d(dtype=f64)  # S + ρ (explicit terms), per unit volume
    nu_t: wp.array2d(dtype=f64)  # ν_t on the z-faces of each face column
    k: wp.array2d(dtype=f64)  # k–ω state of each face column
    omega: wp.array2d(dtype=f64)
    status: wp.array2d(dtype=f64)  # [τ_0, C_0] of each face column
    mobility: wp.array2d(dtype=f64)  # m of the pressure correction


@wp.struct
class Work:
    lower: wp.array2d(dtype=f64)
    diagonal: wp.array2d(dtype=f64)
    upper: wp.array2d(dtype=f64)
    right: wp.array2d(dtype=f64)


@wp.func
def column_at(i: wp.int32, j: wp.int32, shape: GridShape) -> wp.int32:
    return wrap(i, shape.nx) + shape.nx * wrap(j, shape.ny)


@wp.func
def face_column(faces: Faces, work: Work, z_face: wp.array(dtype=f64), z_centre: wp.array(dtype=f64), col: wp.int32) -> Column:
    """The water column of one face column: views of the rows the column step reads."""
    column = Column()
    column.nz = z_centre.shape[0]
    column.z_face = z_face
    column.z_centre = z_centre
    column.u = faces.u[col]
    column.eps = faces.eps[col]
    column.drag = faces.drag[col]
    column.nu_t = faces.nu_t[col]
    column.k = faces.k[col]
    column.omega = faces.omega[col]
    column.status = faces.status[col]
    column.lower = work.lower[col]
    column.diagonal = work.diagonal[col]
    column.upper = work.upper[col]
    column.right = work.right[col]
    return column


@wp.func
def cell_volume(shape: GridShape, z_face: wp.array(dtype=f64), k: wp.int32) -> f64:
    return shape.dx * shape.dy * (z_face[k + 1] - z_face[k])


# --- the grains' volume and flux on the cells ------------------------------------------------------

@wp.kernel
def finish_porosity(
    solid: wp.array2d(dtype=f64),
    solid_momentum: wp.array2d(dtype=vec3),
    fixed_solid: wp.array2d(dtype=f64),
    z_face: wp.array(dtype=f64),
    shape: GridShape,
    min_porosity: f64,
    eps: wp.array2d(dtype=f64),
    solid_flux: wp.array2d(dtype=vec3),
    mobile_fraction: wp.array2d(dtype=f64),
    rise: wp.array2d(dtype=f64),
):
    """ε = 1 − Σ V/V_cell (not below min_porosity), the fixed grains included; the solid flux
    φ ū_p = Σ V u_p / V_cell, the solid's mean rise velocity w̄_p and the mobile grains' solid
    fraction; clears the sums."""
    col, k = wp.tid()
    volume = cell_volume(shape, z_face, k)
    total = solid[col, k] + fixed_solid[col, k]
    mobile_fraction[col, k] = solid[col, k] / volume
    eps[col, k] = wp.max(f64(1.0) - total / volume, min_porosity)
    solid_flux[col, k] = solid_momentum[col, k] / volume
    rise[col, k] = wp.where(total > f64(0.0), solid_momentum[col, k][2] / wp.max(total, f64(1.0e-300)), f64(0.0))
    solid[col, k] = f64(0.0)
    solid_momentum[col, k] = vec3(f64(0.0), f64(0.0), f64(0.0))


# --- the drag the grains left on the nodes, onto the cells and faces -------------------------------


@wp.kernel
def spread(
    z_face: wp.array(dtype=f64),
    shape: GridShape,
    stencils: Stencils,
    node_drag: wp.array2d(dtype=f64),
    node_source: wp.array2d(dtype=vec3),
    drag: wp.array2d(dtype=f64),
    source: wp.array2d(dtype=vec3),
):
    """K and S per unit volume of each cell: the nodes of its column, spread over the cells of a
    sphere of radius R̄ around each (the water column's ``spread_drag``, which also skips the
    nodes the grains left nothing on)."""
    col, k = wp.tid()
    first = stencils.spread_first[k]
    k_sum = f64(0.0)
    s_sum = vec3(f64(0.0), f64(0.0), f64(0.0))
    for j in range(stencils.spread_count[k]):
        c = first + j
        if node_drag[col, c] != f64(0.0) or wp.length_sq(node_source[col, c]) != f64(0.0):
            share = stencils.spread_share[k, j]
            k_sum += share * node_drag[col, c]
            s_sum += share * node_source[col, c]
    volume = cell_volume(shape, z_face, k)
    drag[col, k] = k_sum / volume
    source[col, k] = s_sum / volume


@wp.func
def upwind(a: f64, minus: f64, centre: f64, plus: f64, h_minus: f64, h_plus: f64) -> f64:
    """a ∂q/∂s by first-order upwinding."""
    if a > f64(0.0):
        return a * (centre - minus) / h_minus
    return a * (plus - centre) / h_plus


@wp.func
def vertical_neighbours(q: wp.array2d(dtype=f64), col: wp.int32, k: wp.int32, nz: wp.int32) -> wp.vec2d:
    """(q below, q above) of a centre-level value: no slip under the first centre, zero gradient
    over the last."""
    below = f64(0.0)
    if k > 0:
        below = q[col, k - 1]
    above = q[col, wp.min(k + 1, nz - 1)]
    return wp.vec2d(below, above)


@wp.func
def horizontal_face_terms(
    q: wp.array2d(dtype=f64),
    col: wp.int32,
    k: wp.int32,
    nz: wp.int32,
    behind: wp.int32,
    ahead: wp.int32,
    left: wp.int32,
    right: wp.int32,
    across: f64,
    rising: f64,
    spacing: f64,
    side_spacing: f64,
    h_below: f64,
    h_above: f64,
    e: f64,
    nu: f64,
) -> f64:
    """∇_h·(ε ν_e ∇_h q) − ε (u·∇)q on a horizontal face of the component q that is normal to it:
    its neighbours ``behind``/``ahead`` along its own direction (``spacing`` apart), ``left``/``right``
    across it (``side_spacing``), carried across by ``across`` and up by ``rising`` (first-order
    upwind)."""
    here = q[col, k]
    vertical = vertical_neighbours(q, col, k, nz)
    advection = upwind(here, q[behind, k], here, q[ahead, k], spacing, spacing)
    advection += upwind(across, q[left, k], here, q[right, k], side_spacing, side_spacing)
    advection += upwind(rising, vertical[0], here, vertical[1], h_below, h_above)
    diffusion = e * nu * ((q[ahead, k] - f64(2.0) * here + q[behind, k]) / (spacing * spacing)
                          + (q[right, k] - f64(2.0) * here + q[left, k]) / (side_spacing * side_spacing))
    return diffusion - e * advection


@wp.kernel
def explicit_terms(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    shape: GridShape,
    density: f64,
    viscosity: f64,
    eps: wp.array2d(dtype=f64),
    seen_eps: wp.array2d(dtype=f64),
    seen_rise: wp.array2d(dtype=f64),
    drag: wp.array2d(dtype=f64),
    source: wp.array2d(dtype=vec3),
    solid_flux: wp.array2d(dtype=vec3),
    x_faces: Faces,
    y_faces: Faces,
    z_faces: Faces,
    face_solid_flux: wp.array2d(dtype=vec3),
):
    """On the west, south and bottom faces of a cell (and the top face of a top cell): ε, K, and
    the source S + ρ (ε (−(u·∇)u) + ∇_h·(ε ν_e ∇_h u)) of the predictors, and the solid flux
    φ ū_p of the pressure equation. The x- and
    y-faces take the cells' ε, as the water column does; the z-faces the bed view's
    (``view_bed``)."""
    col, k = wp.tid()
    nx = shape.nx
    nz = shape.nz
    i = col % nx
    j = col / nx
    west = column_at(i - 1, j, shape)
    east = column_at(i + 1, j, shape)
    south = column_at(i, j - 1, shape)
    north = column_at(i, j + 1, shape)
    dx = shape.dx
    dy = shape.dy
    u = x_faces.u
    v = y_faces.u
    w = z_faces.u
    h_below = wp.where(k > 0, z_centre[k] - z_centre[wp.max(k - 1, 0)], z_centre[0])
    h_above = wp.where(k < nz - 1, z_centre[wp.min(k + 1, nz - 1)] - z_centre[k], f64(1.0))
    # the x-face between the west cell and this one: u, carried across by v
    e = f64(0.5) * (eps[west, k] + eps[col, k])
    x_faces.eps[col, k] = e
    x_faces.drag[col, k] = f64(0.5) * (drag[west, k] + drag[col, k])
    v_here = f64(0.25) * (v[west, k] + v[col, k] + v[column_at(i - 1, j + 1, shape), k] + v[north, k])
    w_here = f64(0.25) * (w[west, k] + w[col, k] + w[west, k + 1] + w[col, k + 1])
    terms = horizontal_face_terms(u, col, k, nz, west, east, south, north, v_here, w_here, dx, dy, h_below, h_above, e,
                                  viscosity + f64(0.5) * (x_faces.nu_t[col, k] + x_faces.nu_t[col, k + 1]))
    x_faces.source[col, k] = f64(0.5) * (source[west, k][0] + source[col, k][0]) + density * terms
    # the y-face between the south cell and this one: v, carried across by u
    e = f64(0.5) * (eps[south, k] + eps[col, k])
    y_faces.eps[col, k] = e
    y_faces.drag[col, k] = f64(0.5) * (drag[south, k] + drag[col, k])
    u_here = f64(0.25) * (u[south, k] + u[col, k] + u[column_at(i + 1, j - 1, shape), k] + u[east, k])
    w_here = f64(0.25) * (w[south, k] + w[col, k] + w[south, k + 1] + w[col, k + 1])
    terms = horizontal_face_terms(v, col, k, nz, south, north, west, east, u_here, w_here, dy, dx, h_below, h_above, e,
                                  viscosity + f64(0.5) * (y_faces.nu_t[col, k] + y_faces.nu_t[col, k + 1]))
    y_faces.source[col, k] = f64(0.5) * (source[south, k][1] + source[col, k][1]) + density * terms
    # the bottom z-face of this cell, and the top face of a top cell
    bottom_solid = f64(0.0)
    for f in range(k, wp.where(k == nz - 1, nz + 1, k + 1)):
        lo = wp.max(f - 1, 0)
        hi = wp.min(f, nz - 1)
        # V_f K_f = ½ (V_lo K_lo + V_hi K_hi): the transpose of the centre average of w
        v_lo = wp.where(f > 0, z_face[lo + 1] - z_face[lo], f64(0.0))
        v_hi = wp.where(f < nz, z_face[hi + 1] - z_face[hi], f64(0.0))
        e = (v_lo * seen_eps[col, lo] + v_hi * seen_eps[col, hi]) / (v_lo + v_hi)
        z_faces.eps[col, f] = e
        z_faces.drag[col, f] = (v_lo * drag[col, lo] + v_hi * drag[col, hi]) / (v_lo + v_hi)
        # φ w̄_p on the z-face (component 2 of face_solid_flux[col, f])
        z_solid = (v_lo * seen_rise[col, lo] + v_hi * seen_rise[col, hi]) / (v_lo + v_hi)
        if f == nz:
            face_solid_flux[col, f] = vec3(f64(0.0), f64(0.0), z_solid)
        nu = viscosity + f64(0.5) * (z_faces.nu_t[col, lo] + z_faces.nu_t[col, hi])
        u_here = f64(0.25) * (u[col, lo] + u[east, lo] + u[col, hi] + u[east, hi])
        v_here = f64(0.25) * (v[col, lo] + v[north, lo] + v[col, hi] + v[north, hi])
        zb = wp.where(f > 0, z_face[f] - z_face[wp.max(f - 1, 0)], f64(1.0))
        za = wp.where(f < nz, z_face[wp.min(f + 1, nz)] - z_face[f], f64(1.0))
        w_below = wp.where(f > 0, w[col, wp.max(f - 1, 0)], w[col, f])
        w_above = w[col, wp.min(f + 1, nz)]
        advection = upwind(u_here, w[west, f], w[col, f], w[east, f], dx, dx)
        advection += upwind(v_here, w[south, f], w[col, f], w[north, f], dy, dy)
        advection += upwind(w[col, f], w_below, w[col, f], w_above, zb, za)
        diffusion = e * nu * ((w[east, f] - f64(2.0) * w[col, f] + w[west, f]) / (dx * dx) + (w[north, f] - f64(2.0) * w[col, f] + w[south, f]) / (dy * dy))
        z_faces.source[col, f] = (v_lo * source[col, lo][2] + v_hi * source[col, hi][2]) / (v_lo + v_hi) + density * (diffusion - e * advection)
        if f == k:
            bottom_solid = z_solid
    # φ ū_p on the west, south and bottom faces, for the pressure equation
    face_solid_flux[col, k] = vec3(
        f64(0.5) * (solid_flux[west, k][0] + solid_flux[col, k][0]),
        f64(0.5) * (solid_flux[south, k][1] + solid_flux[col, k][1]),
        bottom_solid,
    )


# --- the predictors ---------------------------------------------------------------------------------


def make_predict_horizontal(closure_update):
    """u* of every x-face column: its closure, then the water column's implicit step; v* of every
    y-face column with the ν_t of the u-columns around it."""

    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def predict_horizontal(
        z_face: wp.array(dtype=f64),
        z_centre: wp.array(dtype=f64),
        shape: GridShape,
        parameters: closures.ClosureParameters,
        constants: ColumnConstants,
        forcing: ForcingTable,
        clock: wp.array(dtype=f64),
        dt: f64,
        x_faces: Faces,
        y_faces: Faces,
        work: Work,
        component: wp.int32,
    ):
        col = wp.tid()
        nz = shape.nz
        if component == 0:
            column = face_column(x_faces, work, z_face, z_centre, col)
            wp.static(closure_update)(column, parameters, dt)
            # the free stream's drive at the face's x, a progressive wave's delay included
            x = f64(float(col % shape.nx)) * shape.dx
            weighted = clock[0] - (f64(1.0) - constants.implicitness) * dt - x * shape.delay
            drive = table_value(forcing.acceleration, forcing, weighted) + forcing.pressure_acceleration + forcing.slope_acceleration
            advance_velocity(column, constants, x_faces.source[col], drive, dt)
        else:
            i = col % shape.nx
            j = col / shape.nx
            a = col
            b = column_at(i + 1, j, shape)
            c = column_at(i, j - 1, shape)
            d = column_at(i + 1, j - 1, shape)
            for f in range(nz + 1):
                y_faces.nu_t[col, f] = f64(0.25) * (x_faces.nu_t[a, f] + x_faces.nu_t[b, f] + x_faces.nu_t[c, f] + x_faces.nu_t[d, f])
            y_faces.status[col, 1] = f64(0.25) * (x_faces.status[a, 1] + x_faces.status[b, 1] + x_faces.status[c, 1] + x_faces.status[d, 1])
            column = face_column(y_faces, work, z_face, z_centre, col)
            advance_velocity(column, constants, y_faces.source[col], f64(0.0), dt)

    return predict_horizontal


@wp.kernel
def predict_vertical(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    shape: GridShape,
    density: f64,
    viscosity: f64,
    inflow: f64,
    dt: f64,
    x_faces: Faces,
    z_faces: Faces,
    work: Work,
):
    """w* of every column on its faces 1..nz: vertical diffusion and drag implicit (Thomas), the
    floor's w fixed by the inflow, the top's ∂w/∂z = 0. Its ν_t is that of the two u-columns
    beside it."""
    col = wp.tid()
    nz = shape.nz
    east = column_at(col % shape.nx + 1, col / shape.nx, shape)
    w = z_faces.u
    w[col, 0] = inflow / z_faces.eps[col, 0]
    for f in range(nz + 1):
        z_faces.nu_t[col, f] = f64(0.5) * (x_faces.nu_t[col, f] + x_faces.nu_t[east, f])
    for f in range(1, nz + 1):
        r = f - 1
        e = z_faces.eps[col, f]
        h = wp.where(f < nz, z_centre[wp.min(f, nz - 1)] - z_centre[f - 1], z_face[nz] - z_centre[nz - 1])
        # ε (ν + ν_t) over the cell below (f − 1) and above (f) the face
        below_cell = f - 1
        eps_below = f64(0.5) * (z_faces.eps[col, f - 1] + e)
        d_below = eps_below * (viscosity + f64(0.5) * (z_faces.nu_t[col, below_cell] + z_faces.nu_t[col, below_cell + 1]))
        below = dt * d_below / ((z_face[f] - z_face[f - 1]) * h)
        above = f64(0.0)
        if f < nz:
            eps_above = f64(0.5) * (e + z_faces.eps[col, f + 1])
            d_above = eps_above * (viscosity + f64(0.5) * (z_faces.nu_t[col, f] + z_faces.nu_t[col, f + 1]))
            above = dt * d_above / ((z_face[f + 1] - z_face[f]) * h)
        work.lower[col, r] = wp.where(f > 1, -below, f64(0.0))
        work.upper[col, r] = -above
        work.diagonal[col, r] = e + dt * z_faces.drag[col, f] / density + below + above
        work.right[col, r] = e * w[col, f] + dt * z_faces.source[col, f] / density
        if f == 1:
            work.right[col, r] = work.right[col, r] + below * w[col, 0]
    # Thomas on the rows 0..nz−1 (faces 1..nz)
    for r in range(1, nz):
        m = work.lower[col, r] / work.diagonal[col, r - 1]
        work.diagonal[col, r] = work.diagonal[col, r] - m * work.upper[col, r - 1]
        work.right[col, r] = work.right[col, r] - m * work.right[col, r - 1]
    w[col, nz] = work.right[col, nz - 1] / work.diagonal[col, nz - 1]
    for q in range(nz - 1):
        r = nz - 2 - q
        w[col, r + 1] = (work.right[col, r] - work.upper[col, r] * w[col, r + 2]) / work.diagonal[col, r]


@wp.kernel
def centre_fields(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    shape: GridShape,
    p: wp.array2d(dtype=f64),
    x_faces: Faces,
    y_faces: Faces,
    z_faces: Faces,
    u_centre: wp.array2d(dtype=f64),
    v_centre: wp.array2d(dtype=f64),
    w_centre: wp.array2d(dtype=f64),
    pressure_gradient: wp.array2d(dtype=vec3),
    vertical_gradient: wp.array2d(dtype=f64),
):
    """The velocity at the cell centres (the mean of the two faces of each component) and ∇p'
    (the mean of the two face gradients; ∂p'/∂z = 0 on the floor, p' = 0 on the top)."""
    col, k = wp.tid()
    nx = shape.nx
    nz = shape.nz
    i = col % nx
    j = col / nx
    east = column_at(i + 1, j, shape)
    west = column_at(i - 1, j, shape)
    north = column_at(i, j + 1, shape)
    south = column_at(i, j - 1, shape)
    u_centre[col, k] = f64(0.5) * (x_faces.u[col, k] + x_faces.u[east, k])
    v_centre[col, k] = f64(0.5) * (y_faces.u[col, k] + y_faces.u[north, k])
    w_centre[col, k] = f64(0.5) * (z_faces.u[col, k] + z_faces.u[col, k + 1])
    gx = f64(0.0)
    if nx > 1:
        gx = (p[east, k] - p[west, k]) / (f64(2.0) * shape.dx)
    gy = f64(0.0)
    if shape.ny > 1:
        gy = (p[north, k] - p[south, k]) / (f64(2.0) * shape.dy)
    below = f64(0.0)
    if k > 0:
        below = (p[col, k] - p[col, k - 1]) / (z_centre[k] - z_centre[k - 1])
    above = f64(0.0)
    if k < nz - 1:
        above = (p[col, k + 1] - p[col, k]) / (z_centre[k + 1] - z_centre[k])
    else:
        above = -p[col, k] / (z_face[nz] - z_centre[k])
    pressure_gradient[col, k] = vec3(gx, gy, f64(0.5) * (below + above))
    vertical_gradient[col, k] = f64(0.5) * (below + above)


# --- what the grains see, and the exchange ----------------------------------------------------------


@wp.kernel
def view_bed(
    stencils: Stencils,
    eps: wp.array2d(dtype=f64),
    rise: wp.array2d(dtype=f64),
    zero: wp.array(dtype=f64),
    constants: ColumnConstants,
    seen_eps: wp.array2d(dtype=f64),
    seen_rise: wp.array2d(dtype=f64),
):
    """At each node: the ε and the vertical solid flux φ w̄_p over its column's masked kernel, what
    a grain there sees of the bed (the water column's ``bed_average``). The z-faces take their ε
    and solid flux from this view too: a cell is thinner than a grain, and the vertical flow
    through a packed bed, whose pressure drop Ergun's law gives at the bed's mean porosity, must
    not be squeezed through each layer's narrowest slab."""
    col, c = wp.tid()
    seen = bed_average(stencils, c, eps[col], rise[col], zero, constants)
    seen_eps[col, c] = seen[0]
    seen_rise[col, c] = seen[1]


@wp.kernel
def view_flow(
    stencils: Stencils,
    u_centre: wp.array2d(dtype=f64),
    v_centre: wp.array2d(dtype=f64),
    w_centre: wp.array2d(dtype=f64),
    eps: wp.array2d(dtype=f64),
    vertical_gradient: wp.array2d(dtype=f64),
    zero: wp.array(dtype=f64),
    constants: ColumnConstants,
    seen_velocity: wp.array2d(dtype=vec3),
    seen_gradient: wp.array2d(dtype=f64),
):
    """At each node: the velocity averaged over the spreading sphere (the transpose of ``spread``),
    and ∂p'/∂z over the bed view's masked kernel."""
    col, c = wp.tid()
    seen_gradient[col, c] = bed_average(stencils, c, eps[col], zero, vertical_gradient[col], constants)[2]
    seen_velocity[col, c] = vec3(
        sphere_average(stencils, c, u_centre[col]),
        sphere_average(stencils, c, v_centre[col]),
        sphere_average(stencils, c, w_centre[col]),
    )


@wp.struct
class GridView:
    """What the extended grid lends the exchange (``fluid/exchange.py``)."""

    z_face: wp.array(dtype=f64)
    z_centre: wp.array(dtype=f64)
    shape: GridShape
    forcing: ForcingTable
    clock: wp.array(dtype=f64)
    density: f64  # ρ_f [kg/m³]
    seen_eps: wp.array2d(dtype=f64)
    seen_velocity: wp.array2d(dtype=vec3)
    pressure_gradient: wp.array2d(dtype=vec3)
    seen_gradient: wp.array2d(dtype=f64)
    # the exchange's deposits on the nodes, summed exactly (fluid/exact_sums.py): node (col, level)
    # is row col nz + level of node_drag, its source's component c row 3 (col nz + level) + c
    node_drag: wp.array2d(dtype=wp.int64)
    node_source: wp.array2d(dtype=wp.int64)


@wp.struct
class GridNodes:
    """Where a grain read the grid: its horizontal weights in x and y (``horizontal_weights``),
    the levels below and above it and the upper one's weight."""

    hx: wp.vec3d
    hy: wp.vec3d
    lo: wp.int32
    hi: wp.int32
    up: f64


@wp.func
def corner_node(where: GridNodes, corner: wp.int32, nx: wp.int32):
    """(column, level, weight) of one of the eight nodes around a grain."""
    a = corner % 2
    b = (corner / 2) % 2
    up = corner / 4
    col = int(where.hx[a]) + nx * int(where.hy[b])
    level = wp.where(up == 1, where.hi, where.lo)
    weight = wp.where(a == 1, where.hx[2], f64(1.0) - where.hx[2]) * wp.where(b == 1, where.hy[2], f64(1.0) - where.hy[2]) * wp.where(up == 1, where.up, f64(1.0) - where.up)
    return col, level, weight


@wp.func
def grid_instant(view: GridView) -> f64:
    """The time [s]: the drive depends on each grain's x (a progressive wave's delay)."""
    return view.clock[0]


@wp.func
def grid_sees(view: GridView, time: f64, g: wp.int32, p: vec3, vg: vec3, r: f64, volume: f64):
    """ε, u_f and ∇p' linear between the eight nodes around the grain, ∂p'/∂z as the nodes' bed
    view sees it (``view_flow``: through a packed bed ∂p'/∂z peaks in each layer's narrowest
    slab, where a grain's centre sits, and a grain at the bed's top would see the clear
    water's); the pressure force V_p (ρ (dU∞/dt + G_p) x̂ − ∇p'), the drive taken at its x."""
    shape = view.shape
    nz = shape.nz
    where = GridNodes()
    where.hx = horizontal_weights(p[0], shape.dx, shape.nx)
    where.hy = horizontal_weights(p[1], shape.dy, shape.ny)
    node = node_below(view.z_centre, locate(view.z_face, nz, p[2]), p[2])
    where.lo = int(node[0])
    where.hi = wp.min(where.lo + 1, nz - 1)
    where.up = node[1]
    eps = f64(0.0)
    fluid = vec3(f64(0.0), f64(0.0), f64(0.0))
    gradient = vec3(f64(0.0), f64(0.0), f64(0.0))
    for corner in range(8):
        col, level, weight = corner_node(where, corner, shape.nx)
        eps += weight * view.seen_eps[col, level]
        fluid += weight * view.seen_velocity[col, level]
        gradient += weight * vec3(view.pressure_gradient[col, level][0], view.pressure_gradient[col, level][1], view.seen_gradient[col, level])
    drive = table_value(view.forcing.acceleration, view.forcing, time - p[0] * shape.delay) + view.forcing.pressure_acceleration
    return eps, fluid, volume * (vec3(view.density * drive, f64(0.0), f64(0.0)) - gradient), where


@wp.func
def grid_gives(view: GridView, where: GridNodes, g: wp.int32, c: f64, vg: vec3, fluid: vec3):
    """c and c u_p back onto the same nodes with the same weights, summed exactly: the nodes
    do not depend on the order the grains come in, hence on the ranks they are spread over."""
    for corner in range(8):
        col, level, weight = corner_node(where, corner, view.shape.nx)
        if weight > f64(0.0):
            node = col * view.shape.nz + level
            add_exactly(view.node_drag, node, weight * c)
            for component in range(3):
                add_exactly(view.node_source, 3 * node + component, weight * c * vg[component])


grid_sampling = samplings.register("grid")(Sampling("grid", GridView, grid_instant, grid_sees, grid_gives))
