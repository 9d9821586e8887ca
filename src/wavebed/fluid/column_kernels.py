"""Warp kernels of the horizontally averaged water column (1DV) and its coupling to the grains.

The column is nz horizontal slabs between faces z_0 = 0 (the floor) < z_1 < … < z_nz (the top), of
horizontal area A (the grains' box length × its thickness). For the interstitial velocity u(z, t)
along x, with the porosity ε(z) of the slab averages (Revil-Baudard & Chauchat 2013, J. Geophys.
Res. 118, 619, eq. 4; Maurin et al. 2015, Comput. Fluids 111, 48; without the grains' Reynolds
stresses):

    ε ∂u/∂t = ε (dU∞/dt + G) + ∂/∂z [ε (ν + ν_t) ∂u/∂z] + (S_x − K u)/ρ,

θ-implicit in the diffusion (θ = 1, backward Euler, by default: ν_t is lagged a step, and
Crank–Nicolson then lets the floor stress ring) and fully implicit in the drag K and the side
walls' friction. At the floor the stress is the closure's C_0 u_0 (no slip resolved, or a
rough-wall law); the top is free slip or carries a given stress.

Grains and column meet on the cell centres (the nodes): a grain reads what the fluid and the bed
look like at its height, linear between the two nodes around it (``smooth_bed`` makes those
views once per fluid step), and leaves its drag coefficient c_i = β V_p/(1 − ε_i), c_i u_p and
its vertical drag on the same two nodes; ``spread_drag`` turns them into K, S_x and f_z per cell
with the transpose of the sphere average that made the grains' u. So the exchange conserves
momentum exactly and costs O(1) per grain, while cells may be finer than a grain.

Vertically, the mixture conserves volume, ε w + φ w̄_p = q (q the superficial inflow through the
floor, 0 for a wall), and its momentum is taken quasi-steady: ε ∂p'/∂z = f_z, p' = 0 at the top,
f_z the vertical drag of the grains on the water. The grains feel c_i (u_f − u_p) and
−V_p ∂p'/∂z, and V_p ρ (dU∞/dt + G_p) along x, the pressure gradient that drives the free stream
(MODEL.md §4 in the paper's mode, here with the forcing's part of the pressure); optionally the
shear lift, the added mass and turbulent fluctuations. Buoyancy, the hydrostatic part, is a
reduced gravity.
"""

from __future__ import annotations

import math

import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.physics import closures, fluctuations
from wavebed.fluid.exact_sums import add_exactly
from wavebed.fluid.exchange import Sampling, samplings
from wavebed.fluid.slabs import locate, volume_below
from wavebed.physics.closures import Column, solve_tridiagonal

f64 = wp.float64
vec3 = wp.vec3d

HALF_PI = 0.5 * math.pi  # a name, not f64(0.5 * math.pi), which Warp would evaluate in float32

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class ForcingTable:
    """dU∞/dt tabulated at ``step`` from t = 0 (see :mod:`wavebed.physics.forcing`): all the device
    needs of the free stream."""

    acceleration: wp.array(dtype=f64)
    step: f64
    periodic: wp.int32
    pressure_acceleration: f64  # G_p [m/s²]: the steady pressure gradient's part, felt by grains too
    slope_acceleration: f64  # g S [m/s²]: gravity along a sloping bed, on the fluid


@wp.struct
class ColumnConstants:
    area: f64  # horizontal area A of the column [m²]
    density: f64
    viscosity: f64
    min_porosity: f64
    inflow: f64  # superficial velocity q through the floor [m/s]
    implicitness: f64  # θ of the diffusion term
    top_stress: f64  # τ_top [Pa] on the top face
    smoothing: f64  # half-width H of the biweight kernel over which a grain sees the bed [m]
    bed_solid_fraction: f64  # φ_c: a cell counts fully as bed from this solid fraction up
    spread_radius: f64  # R̄: the grains' drag reaches the cells of a sphere of this radius around its node [m]
    channel_width: f64  # W of a narrow flume whose side walls rub on the water [m]; 0: no side walls
    lift_coefficient: f64  # C_L of the shear lift (0: none)
    added_mass_coefficient: f64  # C_A of the added mass (0: none)
    fluctuations: wp.int32  # how grains see turbulent fluctuations: a code of physics/fluctuations.py
    seed: wp.int32  # of the fluctuations' random numbers


@wp.func
def table_value(values: wp.array(dtype=f64), forcing: ForcingTable, time: f64) -> f64:
    n = values.shape[0]
    position = time / forcing.step
    last = f64(float(n - 1))
    if forcing.periodic != 0:
        position = position - last * wp.floor(position / last)
    position = wp.clamp(position, f64(0.0), last)
    i = wp.min(int(wp.floor(position)), n - 2)
    s = position - f64(float(i))
    return (f64(1.0) - s) * values[i] + s * values[i + 1]


@wp.kernel
def finish_porosity(
    solid: wp.array2d(dtype=f64),
    solid_momentum: wp.array2d(dtype=vec3),
    fixed_solid: wp.array2d(dtype=f64),
    z_face: wp.array(dtype=f64),
    constants: ColumnConstants,
    eps: wp.array(dtype=f64),
    rise_velocity: wp.array(dtype=f64),
):
    """ε = 1 − Σ V / (A Δz) (not below min_porosity), the fixed grains' volume included, and the
    solid's mean vertical velocity w̄_p = Σ V w_p / Σ V, from the deposit of the one column
    (``slabs.deposit_solid``); clears the sums."""
    k = wp.tid()
    volume = constants.area * (z_face[k + 1] - z_face[k])
    total = solid[0, k] + fixed_solid[0, k]
    eps[k] = wp.max(f64(1.0) - total / volume, constants.min_porosity)
    rise_velocity[k] = wp.where(total > f64(0.0), solid_momentum[0, k][2] / wp.max(total, f64(1.0e-300)), f64(0.0))
    solid[0, k] = f64(0.0)
    solid_momentum[0, k] = vec3(f64(0.0), f64(0.0), f64(0.0))


@wp.kernel
def highest_grain_cell(eps: wp.array(dtype=f64), top: wp.array(dtype=wp.int32)):
    """top[0]: the highest cell holding any solid (0 if none). A grain centred in cell j holds
    part of its volume there, and reads the nodes j − 1 … j + 1 only, so what grains see of the
    bed is needed up to node top + 1 and no higher (one thread: a scan from the top down)."""
    k = eps.shape[0] - 1
    while k > 0 and eps[k] >= f64(1.0):
        k -= 1
    top[0] = k


@wp.func
def diffusivity(column: Column, constants: ColumnConstants, f: wp.int32) -> f64:
    """ε (ν + ν_t) on an interior face f (the floor's stress is the closure's C_0 u_0)."""
    return f64(0.5) * (column.eps[f - 1] + column.eps[f]) * (constants.viscosity + column.nu_t[f])


def make_advance_velocity(wall_law):
    """The x-momentum θ-step with the side walls' friction of ``wall_law`` (a function of
    :data:`wavebed.physics.walls.side_wall_laws`)."""

    @wp.func
    def side_wall_friction(u: f64, constants: ColumnConstants) -> f64:
        """λ [1/s] of the two side walls' drag on the water of a flume of width W:
        λ u = (2/W) τ_w/ρ, τ_w = ρ (f/8) u² (Darcy–Weisbach); 0 without side walls."""
        if constants.channel_width <= f64(0.0):
            return f64(0.0)
        f = wp.static(wall_law)(wp.abs(u), constants.channel_width, constants.viscosity)
        return f64(2.0) / constants.channel_width * f64(0.125) * f * wp.abs(u)

    @wp.func
    def advance_velocity(column: Column, constants: ColumnConstants, source: wp.array(dtype=f64), drive: f64, dt: f64):
        """One θ-step of the x-momentum equation (module docstring); writes τ_0 to status[0]."""
        n = column.nz
        theta = constants.implicitness
        rho = constants.density
        u_floor_old = column.u[0]
        for c in range(n):
            dz = column.z_face[c + 1] - column.z_face[c]
            if c == 0:
                below = dt * column.status[1] / dz
                below_old = -column.u[0]
            else:
                below = dt * diffusivity(column, constants, c) / ((column.z_centre[c] - column.z_centre[c - 1]) * dz)
                below_old = column.u[c - 1] - column.u[c]
            above = f64(0.0)
            above_old = f64(0.0)
            if c < n - 1:
                above = dt * diffusivity(column, constants, c + 1) / ((column.z_centre[c + 1] - column.z_centre[c]) * dz)
                above_old = column.u[c + 1] - column.u[c]
            eps = column.eps[c]
            column.lower[c] = wp.where(c > 0, -theta * below, f64(0.0))
            column.upper[c] = -theta * above
            # the side walls' drag, implicit with its coefficient from the last velocity
            column.diagonal[c] = eps * (f64(1.0) + dt * side_wall_friction(column.u[c], constants)) + dt * column.drag[c] / rho + theta * (below + above)
            column.right[c] = (
                eps * column.u[c] + dt * eps * drive + dt * source[c] / rho
                + (f64(1.0) - theta) * (above * above_old + below * below_old)
            )
            if c == n - 1:
                # the top face's stress is given: free slip (0) or a driving stress (Couette)
                column.right[c] = column.right[c] + dt * constants.top_stress / (rho * dz)
        solve_tridiagonal(column, column.u)
        # the floor stress of this step, θ-weighted as the scheme used it
        column.status[0] = rho * column.status[1] * (theta * column.u[0] + (f64(1.0) - theta) * u_floor_old)

    return advance_velocity


def make_column_step(closure_update, wall_law):
    """The fluid step of one closure and side-wall law: forcing, eddy viscosity, x-momentum,
    vertical flow."""
    advance_velocity = make_advance_velocity(wall_law)

    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def column_step(
        column: Column,
        parameters: closures.ClosureParameters,
        constants: ColumnConstants,
        forcing: ForcingTable,
        clock: wp.array(dtype=f64),
        dt: f64,
        source: wp.array(dtype=f64),
        node_drag: wp.array(dtype=f64),
        node_source: wp.array(dtype=f64),
        node_vertical: wp.array(dtype=f64),
        fluid_acceleration: wp.array(dtype=f64),
        exchange_count: wp.array(dtype=wp.int32),
    ):
        """Advance the column from clock[0] − dt to clock[0] (one thread: a few hundred cells),
        with the drag K, S_x that spread_drag made of the last exchange; the nodes are cleared for
        the next one. The vertical flow w and p′ are for output only: ColumnModel.fields makes them."""
        # the driving pressure gradient where the θ-scheme weighs the step: its end for backward
        # Euler, its middle for Crank–Nicolson
        weighted = clock[0] - (f64(1.0) - constants.implicitness) * dt
        drive = table_value(forcing.acceleration, forcing, weighted) + forcing.pressure_acceleration + forcing.slope_acceleration
        wp.static(closure_update)(column, parameters, dt)
        n = column.nz
        added_mass = constants.added_mass_coefficient > f64(0.0)
        if added_mass:
            for c in range(n):
                fluid_acceleration[c] = column.u[c]
        advance_velocity(column, constants, source, drive, dt)
        if added_mass:
            for c in range(n):
                fluid_acceleration[c] = (column.u[c] - fluid_acceleration[c]) / dt
        for c in range(n):
            node_drag[c] = f64(0.0)
            node_source[c] = f64(0.0)
            node_vertical[c] = f64(0.0)
        exchange_count[0] = exchange_count[0] + 1

    return column_step


@wp.func
def kernel_fraction(s: f64, width: f64) -> f64:
    """∫_{−H}^{s} of the biweight kernel (15/16H)(1 − (ζ/H)²)², H = width: (8 + 15u − 10u³ + 3u⁵)/16,
    u = s/H clamped to [−1, 1] (a polynomial, so a cell's share costs no transcendental)."""
    u = wp.clamp(s / width, f64(-1.0), f64(1.0))
    u2 = u * u
    return (f64(8.0) + u * (f64(15.0) + u2 * (f64(-10.0) + f64(3.0) * u2))) / f64(16.0)


@wp.func
def in_column(z_face: wp.array(dtype=f64), nz: wp.int32, z: f64, r: f64) -> f64:
    """The volume of a sphere of radius r at height z inside the column [m³]."""
    return volume_below(z_face[nz] - z, r) - volume_below(z_face[0] - z, r)


@wp.func
def first_spreading_node(z_face: wp.array(dtype=f64), nz: wp.int32, k: wp.int32, r: f64) -> wp.int32:
    """The lowest node (cell centre) whose spreading sphere of radius r reaches cell k; the nodes
    from it up while z_centre[c] < z_face[k+1] + r are the ones to gather."""
    return locate(z_face, nz, z_face[k] - r)


@wp.func
def spreading_share(z_face: wp.array(dtype=f64), z_centre: wp.array(dtype=f64), k: wp.int32, c: wp.int32, r: f64) -> f64:
    """W_ck: the share of node c's spreading sphere (its in-column volume) that lies in cell k."""
    zc = z_centre[c]
    nz = z_centre.shape[0]
    return (volume_below(z_face[k + 1] - zc, r) - volume_below(z_face[k] - zc, r)) / in_column(z_face, nz, zc, r)


@wp.struct
class Stencils:
    """The weights of ``bed_average``, ``sphere_average`` and the drag's spreading, which depend on
    the faces alone: tabulated once (``tabulate_stencils``), so that each fluid step only sums.
    The water column and every column of the extended grid (same faces) share them."""

    kernel_first: wp.array(dtype=wp.int32)  # per centre c: the lowest cell its biweight kernel reaches
    kernel_count: wp.array(dtype=wp.int32)  # and how many cells it reaches
    kernel_weight: wp.array2d(dtype=f64)  # [c, j]: the kernel's integral over cell kernel_first[c] + j
    sphere_first: wp.array(dtype=wp.int32)  # per centre c: the lowest cell its sphere of radius R̄ reaches
    sphere_count: wp.array(dtype=wp.int32)
    sphere_volume: wp.array2d(dtype=f64)  # [c, j]: that sphere's volume in cell sphere_first[c] + j [m³]
    sphere_inside: wp.array(dtype=f64)  # per centre: the sphere's volume inside the column [m³]
    spread_first: wp.array(dtype=wp.int32)  # per cell k: the lowest node whose spreading sphere reaches it
    spread_count: wp.array(dtype=wp.int32)
    spread_share: wp.array2d(dtype=f64)  # [k, j]: W_ck of node c = spread_first[k] + j


def make_cell_integrals(integral):
    """A function that tabulates, for a centre c at height z, the increments over each cell of
    ``integral(s, width)`` (a cumulative profile, s = z_face − z, constant beyond ±width) from the
    cell holding z − width up: the kernel's weights of ``bed_average`` (kernel_fraction) and the
    sphere's volumes of ``sphere_average`` (volume_below). Returns the row's length."""

    @wp.func
    def tabulate(z_face: wp.array(dtype=f64), nz: wp.int32, z: f64, width: f64, c: wp.int32,
                 first: wp.array(dtype=wp.int32), weights: wp.array2d(dtype=f64)) -> wp.int32:
        k = locate(z_face, nz, z - width)
        first[c] = k
        below = wp.static(integral)(z_face[k] - z, width)
        j = int(0)
        while k < nz and z_face[k] < z + width:
            above = wp.static(integral)(z_face[k + 1] - z, width)
            if j < weights.shape[1]:
                weights[c, j] = above - below
            below = above
            k += 1
            j += 1
        return j

    return tabulate


kernel_integrals = make_cell_integrals(kernel_fraction)
sphere_integrals = make_cell_integrals(volume_below)


@wp.kernel
def tabulate_stencils(z_face: wp.array(dtype=f64), z_centre: wp.array(dtype=f64), constants: ColumnConstants, stencils: Stencils):
    """Row c of each stencil: the kernel's and the sphere's weights at centre c, and the shares of
    the nodes whose spreading spheres reach cell c. A row longer than the table is counted, not
    written; the caller checks the counts."""
    c = wp.tid()
    nz = z_centre.shape[0]
    z = z_centre[c]
    r = constants.spread_radius
    stencils.kernel_count[c] = kernel_integrals(z_face, nz, z, constants.smoothing, c, stencils.kernel_first, stencils.kernel_weight)
    stencils.sphere_count[c] = sphere_integrals(z_face, nz, z, r, c, stencils.sphere_first, stencils.sphere_volume)
    stencils.sphere_inside[c] = in_column(z_face, nz, z, r)
    node = first_spreading_node(z_face, nz, c, r)
    stencils.spread_first[c] = node
    j = int(0)
    while node < nz and z_centre[node] < z_face[c + 1] + r:
        if j < stencils.spread_share.shape[1]:
            stencils.spread_share[c, j] = spreading_share(z_face, z_centre, c, node, r)
        node += 1
        j += 1
    stencils.spread_count[c] = j


@wp.func
def bed_average(
    stencils: Stencils,
    c: wp.int32,
    eps: wp.array(dtype=f64),
    rise_velocity: wp.array(dtype=f64),
    vertical_force: wp.array(dtype=f64),
    constants: ColumnConstants,
) -> vec3:
    """(ε, φ w̄_p, f_z) a grain centred at centre c sees of the bed: averages over a biweight kernel
    of half-width H (its integral over each cell tabulated in ``stencils``), each cell weighted
    also by min(φ_k/φ_c, 1), so that a packed bed's layers, thinner than H, are averaged out (each
    layer, the top one included, then feels Ergun's drag) and the clear water over a bed, whose
    weight is zero, does not dilute what its top grains see. Where no cell around holds grains:
    (1, 0, 0)."""
    first = stencils.kernel_first[c]
    total = f64(0.0)
    porosity = f64(0.0)
    flux = f64(0.0)
    force = f64(0.0)
    for j in range(stencils.kernel_count[c]):
        k = first + j
        phi = f64(1.0) - eps[k]
        weight = stencils.kernel_weight[c, j] * wp.min(phi / constants.bed_solid_fraction, f64(1.0))
        total += weight
        porosity += weight * eps[k]
        flux += weight * phi * rise_velocity[k]
        force += weight * vertical_force[k]
    if total > f64(0.0):
        return vec3(porosity / total, flux / total, force / total)
    return vec3(f64(1.0), f64(0.0), f64(0.0))


@wp.func
def sphere_average(stencils: Stencils, c: wp.int32, values: wp.array(dtype=f64)) -> f64:
    """Σ_k W_ck values_k: the average of a cell profile over the part of the sphere of radius R̄
    at centre c inside the column (W_ck: the share of that volume in cell k, tabulated)."""
    first = stencils.sphere_first[c]
    average = f64(0.0)
    for j in range(stencils.sphere_count[c]):
        average += stencils.sphere_volume[c, j] * values[first + j]
    return average / stencils.sphere_inside[c]


@wp.kernel
def smooth_bed(
    z_face: wp.array(dtype=f64),
    z_centre: wp.array(dtype=f64),
    eps: wp.array(dtype=f64),
    u: wp.array(dtype=f64),
    rise_velocity: wp.array(dtype=f64),
    vertical_force_last: wp.array(dtype=f64),
    nu_t: wp.array(dtype=f64),
    constants: ColumnConstants,
    stencils: Stencils,
    top: wp.array(dtype=wp.int32),
    seen_eps: wp.array(dtype=f64),
    seen_flux: wp.array(dtype=f64),
    seen_force: wp.array(dtype=f64),
    seen_u: wp.array(dtype=f64),
    seen_shear: wp.array(dtype=wp.vec2d),
):
    """What a grain centred at cell centre c sees of the water and the bed around it: ε, the
    solid flux φ w̄_p and the vertical force density f_z (``bed_average``); u averaged over a
    sphere of radius R̄ (the spreading operator W of the drag, transposed: ū_c = Σ_k W_ck u_k).
    With the velocity fluctuations on, also (|∂u/∂z|, ν_t |∂u/∂z|), the shear and the Reynolds
    stress over ρ. Only up to the node above the highest cell with grains (``highest_grain_cell``):
    no grain reads the nodes above, and half a column is often clear water."""
    c = wp.tid()
    if c > top[0] + 1:
        return
    nz = z_centre.shape[0]
    seen = bed_average(stencils, c, eps, rise_velocity, vertical_force_last, constants)
    seen_eps[c] = seen[0]
    seen_flux[c] = seen[1]
    seen_force[c] = seen[2]
    seen_u[c] = sphere_average(stencils, c, u)
    if constants.fluctuations != 0:
        below_c = wp.max(c - 1, 0)
        above_c = wp.min(c + 1, nz - 1)
        shear = wp.abs((u[above_c] - u[below_c]) / (z_centre[above_c] - z_centre[below_c]))
        seen_shear[c] = wp.vec2d(shear, f64(0.5) * (nu_t[c] + nu_t[c + 1]) * shear)


@wp.kernel
def spread_drag(
    z_face: wp.array(dtype=f64),
    constants: ColumnConstants,
    stencils: Stencils,
    node_drag: wp.array(dtype=f64),
    node_source: wp.array(dtype=f64),
    node_vertical: wp.array(dtype=f64),
    drag: wp.array(dtype=f64),
    source: wp.array(dtype=f64),
    vertical_force_last: wp.array(dtype=f64),
):
    """K_k = Σ_c W_ck N_c /(A Δz_k), likewise S_x and f_z: the drag the exchange left on the nodes
    (cell centres), spread over the cells of a sphere of radius R̄ around each node. A gather:
    each cell reads its nodes, and skips the shares of those the grains left nothing on (the
    clear water above a bed), which would add exact zeros."""
    k = wp.tid()
    first = stencils.spread_first[k]
    k_sum = f64(0.0)
    s_sum = f64(0.0)
    f_sum = f64(0.0)
    for j in range(stencils.spread_count[k]):
        c = first + j
        if node_drag[c] != f64(0.0) or node_source[c] != f64(0.0) or node_vertical[c] != f64(0.0):
            share = stencils.spread_share[k, j]
            k_sum += share * node_drag[c]
            s_sum += share * node_source[c]
            f_sum += share * node_vertical[c]
    volume = constants.area * (z_face[k + 1] - z_face[k])
    drag[k] = k_sum / volume
    source[k] = s_sum / volume
    vertical_force_last[k] = f_sum / volume


@wp.func
def at_height(values: wp.array(dtype=f64), z_centre: wp.array(dtype=f64), k: wp.int32, z: f64) -> f64:
    """A centre-valued profile at height z, linear between the centres around it (k: the cell
    holding z), held beyond the first and last centres."""
    node = node_below(z_centre, k, z)
    lo = int(node[0])
    return (f64(1.0) - node[1]) * values[lo] + node[1] * values[wp.min(lo + 1, z_centre.shape[0] - 1)]


@wp.func
def node_below(z_centre: wp.array(dtype=f64), k: wp.int32, z: f64) -> wp.vec2d:
    """(lower node, weight of the node above it) for linear weights between the centres around z
    (k: the cell holding z); a height beyond the first or last centre goes whole to it."""
    nz = z_centre.shape[0]
    lo = k
    if z < z_centre[k]:
        lo = k - 1
    if lo < 0:
        return wp.vec2d(f64(0.0), f64(0.0))
    if lo >= nz - 1:
        return wp.vec2d(f64(float(nz - 2)), f64(1.0))
    return wp.vec2d(f64(float(lo)), (z - z_centre[lo]) / (z_centre[lo + 1] - z_centre[lo]))


@wp.struct
class ColumnView:
    """What the water column lends the exchange (``fluid/exchange.py``)."""

    z_face: wp.array(dtype=f64)
    z_centre: wp.array(dtype=f64)
    constants: ColumnConstants
    forcing: ForcingTable
    clock: wp.array(dtype=f64)
    seen_eps: wp.array(dtype=f64)
    seen_flux: wp.array(dtype=f64)
    seen_force: wp.array(dtype=f64)
    seen_u: wp.array(dtype=f64)
    seen_shear: wp.array(dtype=wp.vec2d)
    u: wp.array(dtype=f64)
    fluid_acceleration: wp.array(dtype=f64)
    exchange_count: wp.array(dtype=wp.int32)
    fluctuation: wp.array(dtype=vec3)  # u′ (random walk) or u′/σ (the Langevin models)
    renewal: wp.array(dtype=f64)  # when the random walk draws again; when a Langevin model last stepped
    global_id: wp.array(dtype=wp.int32)  # each grain's id in the run: its stream of random numbers
    # the exchange's deposits on the nodes, summed exactly (fluid/exact_sums.py)
    node_drag: wp.array2d(dtype=wp.int64)
    node_source: wp.array2d(dtype=wp.int64)
    node_vertical: wp.array2d(dtype=wp.int64)
    lift_force: wp.array(dtype=f64)


@wp.struct
class ColumnNodes:
    """Where a grain read the column: the nodes below and above it and the upper one's weight;
    the mean u_f there (without the fluctuation) and the lift it felt."""

    lo: wp.int32
    hi: wp.int32
    t: f64
    u_mean: f64
    lift: f64


@wp.func
def column_instant(view: ColumnView) -> f64:
    """dU∞/dt + G_p [m/s²] now: the free stream's drive, the same for every grain."""
    return table_value(view.forcing.acceleration, view.forcing, view.clock[0]) + view.forcing.pressure_acceleration


@wp.func
def langevin_fluctuation(view: ColumnView, g: wp.int32, lo: wp.int32, hi: wp.int32, seen: wp.vec2d, clock: f64) -> vec3:
    """u′ = σ ω of grain g between the nodes lo and hi, where it sees (|∂u/∂z|, σ²) = ``seen``:
    ω = (u′, w′)/σ (in view.fluctuation) advanced from the time of its last update (view.renewal)
    to ``clock`` by the Ornstein–Uhlenbeck step of physics/fluctuations.py, with Thomson's drift
    ∂σ/∂z on w′/σ for the well-mixed model."""
    interval = clock - view.renewal[g]
    omega = view.fluctuation[g]
    sigma = wp.sqrt(wp.max(seen[1], f64(0.0)))
    if interval > f64(0.0):
        memory = fluctuations.langevin_memory(seen[0])
        drift = f64(0.0)
        if view.constants.fluctuations == fluctuations.LANGEVIN_WELL_MIXED and hi > lo:
            below = wp.sqrt(wp.max(view.seen_shear[lo][1], f64(0.0)))
            above = wp.sqrt(wp.max(view.seen_shear[hi][1], f64(0.0)))
            drift = (above - below) / (view.z_centre[hi] - view.z_centre[lo])
        state = wp.rand_init(view.constants.seed + view.exchange_count[0], view.global_id[g])
        along = fluctuations.ornstein_uhlenbeck(omega[0], f64(0.0), memory, interval, f64(wp.randn(state)))
        up = fluctuations.ornstein_uhlenbeck(omega[2], drift, memory, interval, f64(wp.randn(state)))
        omega = vec3(along, f64(0.0), up)
        view.fluctuation[g] = omega
        view.renewal[g] = clock
    return sigma * omega


@wp.func
def column_sees(view: ColumnView, acceleration: f64, g: wp.int32, pos: vec3, vg: vec3, r: f64, volume: f64):
    """What a grain sees (smooth_bed) at its height, linear between the two cell centres around
    it: u_f, ε, the solid flux and f_z; w_f = (q − φ w̄_p)/ε and ∂p'/∂z = f_z/ε; the pressure
    force V_p ρ (dU∞/dt + G_p) x̂ − V_p ∂p'/∂z ẑ, with the shear lift, the added mass's fluid part
    and the velocity fluctuations when they are on."""
    constants = view.constants
    z_centre = view.z_centre
    nz = z_centre.shape[0]
    z = pos[2]
    node = node_below(z_centre, locate(view.z_face, nz, z), z)
    where = ColumnNodes()
    lo = int(node[0])
    t = node[1]
    hi = wp.min(lo + 1, nz - 1)
    where.lo = lo
    where.hi = hi
    where.t = t
    u_f = (f64(1.0) - t) * view.seen_u[lo] + t * view.seen_u[hi]
    where.u_mean = u_f
    eps = wp.min((f64(1.0) - t) * view.seen_eps[lo] + t * view.seen_eps[hi], f64(1.0) - f64(1.0e-9))
    solid_flux = (f64(1.0) - t) * view.seen_flux[lo] + t * view.seen_flux[hi]
    force = (f64(1.0) - t) * view.seen_force[lo] + t * view.seen_force[hi]
    fluid = vec3(u_f, f64(0.0), (constants.inflow - solid_flux) / eps)
    clock = view.clock[0]
    if constants.fluctuations != fluctuations.NONE:
        # (|∂u/∂z|, σ² = ν_t |∂u/∂z|) at the grain
        seen = (f64(1.0) - t) * view.seen_shear[lo] + t * view.seen_shear[hi]
        if constants.fluctuations == fluctuations.RANDOM_WALK:
            if clock >= view.renewal[g]:
                scale = wp.sqrt(wp.max(seen[1], f64(0.0)))
                state = wp.rand_init(constants.seed + view.exchange_count[0], view.global_id[g])
                view.fluctuation[g] = vec3(scale * f64(wp.randn(state)), f64(0.0), scale * f64(wp.randn(state)))
                # without turbulence there is nothing to draw: look again at the next exchange
                view.renewal[g] = wp.where(scale > f64(0.0), clock + fluctuations.random_walk_hold(seen[0]), clock)
            fluid = fluid + view.fluctuation[g]
        else:
            fluid = fluid + langevin_fluctuation(view, g, lo, hi, seen, clock)
    along = volume * constants.density * acceleration
    lift = f64(0.0)
    if constants.lift_coefficient > f64(0.0):
        # Wiberg & Smith (1985): F_L = ½ ρ C_L (π d²/4)(u_r,top² − u_r,bottom²), u_r the slip
        # at the grain's top and bottom
        top = at_height(view.u, z_centre, locate(view.z_face, nz, z + r), z + r) - vg[0]
        bottom = at_height(view.u, z_centre, locate(view.z_face, nz, z - r), z - r) - vg[0]
        lift = f64(HALF_PI) * constants.density * constants.lift_coefficient * r * r * (top * top - bottom * bottom)
    if constants.added_mass_coefficient > f64(0.0):
        # the added mass's fluid part, C_A ρ V ∂u_f/∂t (its grain part, C_A ρ V du_p/dt, is
        # in the grain's inertia: GranularModel.set_added_mass)
        local = (f64(1.0) - t) * view.fluid_acceleration[lo] + t * view.fluid_acceleration[hi]
        along += constants.added_mass_coefficient * constants.density * volume * local
    where.lift = lift
    view.lift_force[g] = lift
    return eps, fluid, vec3(along, f64(0.0), lift - volume * force / eps), where


@wp.func
def column_gives(view: ColumnView, where: ColumnNodes, g: wp.int32, c: f64, vg: vec3, fluid: vec3):
    """c_i, c_i u_p,x and the vertical drag onto the same two nodes with the same weights;
    spread_drag hands them to the cells with the transpose of the operator that made u_f, so
    the exchange conserves momentum exactly and costs O(1) per grain, whatever the cell size."""
    lo = where.lo
    hi = where.hi
    t = where.t
    vertical = -c * (fluid[2] - vg[2]) - where.lift
    # the fluid gives up c (u_f + u' − u_p); c u_f is implicit in the column's step
    source = c * (vg[0] - (fluid[0] - where.u_mean))
    add_exactly(view.node_drag, lo, (f64(1.0) - t) * c)
    add_exactly(view.node_source, lo, (f64(1.0) - t) * source)
    add_exactly(view.node_vertical, lo, (f64(1.0) - t) * vertical)
    add_exactly(view.node_drag, hi, t * c)
    add_exactly(view.node_source, hi, t * source)
    add_exactly(view.node_vertical, hi, t * vertical)


column_sampling = samplings.register("column")(Sampling("column", ColumnView, column_instant, column_sees, column_gives))
