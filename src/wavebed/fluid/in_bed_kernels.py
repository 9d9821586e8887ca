"""Warp kernels of the volume-averaged fluid on a staggered (MAC) grid, and of its coupling to the
grains. Equations (9)–(10) of the paper (MODEL.md §3), for the superficial velocity q = ε u:

    ∂ε/∂t + ∇·(ε u) = 0,
    ∂(ε u)/∂t + ∇·(ε u u) = −(ε/ρ) ∇p' + f/ρ + ν ∇²u,   f = −K u + S,

p' is the pressure less its hydrostatic part (the grains' buoyancy enters as a reduced gravity),
f = −K u + S the drag of the grains on the fluid, taken implicitly (see the coupling kernels). Layout: cell (i, k) has centre ((i+½)Δx, (k+½)Δz); u lives on x-faces
(i Δx, (k+½)Δz), i = 0..nx; w on z-faces ((i+½)Δx, k Δz), k = 0..nz. Arrays are flat:
cell i + nx k, u-face i + (nx+1) k, w-face i + nx k.

Boundaries: the top face z = nz Δz takes the wave-theory pressure (or p' = 0) and velocity;
the bottom is a no-slip wall (or a uniform inflow); the sides are periodic or "open"
(zero normal gradient of u, w and p').
"""

from __future__ import annotations


import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.fluid.exact_sums import add_exactly
from wavebed.fluid.exchange import Sampling, samplings
from wavebed.fluid.slabs import DEPOSIT_FIXED, DEPOSIT_MOBILE

f64 = wp.float64
vec3 = wp.vec3d

wp.set_module_options(MODULE_OPTIONS)

TOP_WAVES, TOP_OPEN = 0, 1
BOTTOM_WALL, BOTTOM_INFLOW = 0, 1


@wp.struct
class Grid:
    nx: wp.int32
    nz: wp.int32
    dx: wp.float64
    dz: wp.float64
    periodic: wp.int32  # sides periodic (1) or open (0)
    top: wp.int32  # TOP_WAVES or TOP_OPEN
    bottom: wp.int32  # BOTTOM_WALL or BOTTOM_INFLOW
    inflow: wp.float64  # superficial velocity through the bottom [m/s] when BOTTOM_INFLOW
    slab: wp.float64  # thickness t of the slice [m] (cell volume Δx Δz t)
    density: wp.float64  # ρ_f [kg/m³]
    viscosity: wp.float64  # ν [m²/s]
    grain_density: wp.float64  # ρ_s [kg/m³]
    min_porosity: wp.float64


@wp.struct
class Wave:
    """Linear wave: η = (H/2) cos(kx − ωt) over a bed whose surface is at z = bed_level."""

    k: wp.float64
    omega: wp.float64
    velocity_amplitude: wp.float64  # πH / (T sinh kh)
    pressure_amplitude: wp.float64  # ρ g H / (2 cosh kh)
    bed_level: wp.float64
    time: wp.float64


@wp.func
def wave_velocity(wave: Wave, x: f64, z: f64) -> vec3:
    """Orbital velocity (u, 0, w) of linear theory [m/s] (MODEL.md §2)."""
    s = wave.k * (z - wave.bed_level)
    phase = wave.k * x - wave.omega * wave.time
    return vec3(
        wave.velocity_amplitude * wp.cosh(s) * wp.cos(phase),
        f64(0.0),
        wave.velocity_amplitude * wp.sinh(s) * wp.sin(phase),
    )


@wp.func
def wave_pressure(wave: Wave, x: f64, z: f64) -> f64:
    """Dynamic pressure of linear theory [Pa]."""
    return wave.pressure_amplitude * wp.cosh(wave.k * (z - wave.bed_level)) * wp.cos(wave.k * x - wave.omega * wave.time)


@wp.func
def wave_kinematics(wave: Wave, x: f64, z: f64) -> tuple[vec3, vec3]:
    """(orbital velocity [m/s], dynamic pressure gradient [Pa/m]) of linear theory at a point,
    the same values as ``wave_velocity`` and the gradient of ``wave_pressure``, from one set of
    cosh, sinh, cos and sin."""
    s = wave.k * (z - wave.bed_level)
    phase = wave.k * x - wave.omega * wave.time
    ch = wp.cosh(s)
    sh = wp.sinh(s)
    c = wp.cos(phase)
    sn = wp.sin(phase)
    velocity = vec3(wave.velocity_amplitude * ch * c, f64(0.0), wave.velocity_amplitude * sh * sn)
    gradient = vec3(-wave.k * wave.pressure_amplitude * ch * sn, f64(0.0), wave.k * wave.pressure_amplitude * sh * c)
    return velocity, gradient


@wp.func
def column(i: wp.int32, grid: Grid) -> wp.int32:
    """Cell column i, wrapped (periodic) or clamped (open sides: zero normal gradient)."""
    if grid.periodic != 0:
        return (i % grid.nx + grid.nx) % grid.nx
    return wp.clamp(i, 0, grid.nx - 1)


@wp.func
def cell(i: wp.int32, k: wp.int32, grid: Grid) -> wp.int32:
    return column(i, grid) + grid.nx * wp.clamp(k, 0, grid.nz - 1)


@wp.func
def u_face(i: wp.int32, k: wp.int32, grid: Grid) -> wp.int32:
    if grid.periodic != 0:
        i = (i % grid.nx + grid.nx) % grid.nx
    else:
        i = wp.clamp(i, 0, grid.nx)
    return i + (grid.nx + 1) * k


@wp.func
def w_face(i: wp.int32, k: wp.int32, grid: Grid) -> wp.int32:
    return column(i, grid) + grid.nx * k


@wp.func
def u_face_porosity(eps: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    return f64(0.5) * (eps[cell(i - 1, k, grid)] + eps[cell(i, k, grid)])


@wp.func
def w_face_porosity(eps: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    if k >= grid.nz:
        # above the computed region the water is free of grains (ε = 1) under waves
        below = eps[cell(i, grid.nz - 1, grid)]
        return wp.where(grid.top == TOP_WAVES, f64(0.5) * (below + f64(1.0)), below)
    if k <= 0:
        return eps[cell(i, 0, grid)]
    return f64(0.5) * (eps[cell(i, k - 1, grid)] + eps[cell(i, k, grid)])


# --- porosity and mean grain velocity from the grains --------------------------------------------


def make_porosity_kernel(measure):
    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def deposit_solid(
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        radius: wp.array(dtype=f64),
        fixed: wp.array(dtype=wp.int32),
        reach: f64,
        width: f64,
        length_x: f64,
        grid: Grid,
        which: wp.int32,
        solid: wp.array2d(dtype=wp.int64),
        mobile_solid: wp.array2d(dtype=wp.int64),
        solid_momentum: wp.array2d(dtype=wp.int64),
        per_thread: wp.int32,
    ):
        """Add the solid measure (and measure × velocity) of the mobile or the fixed grains
        (``which``) to the cells each touches; the mobile grains' part also to ``mobile_solid``.
        The sums are exact (fluid/exact_sums.py: a vector's component c of cell i in row 3i + c),
        so the cells do not depend on the order the grains come in, or on their ranks."""
        top = grid.dz * f64(float(grid.nz))
        first = wp.tid() * per_thread
        for g in range(first, wp.min(first + per_thread, x.shape[0])):
            if (which == DEPOSIT_MOBILE and fixed[g] != 0) or (which == DEPOSIT_FIXED and fixed[g] == 0):
                continue
            p = x[g]
            r = radius[g]
            if p[2] - reach < top:
                i0 = int(wp.floor((p[0] - reach) / grid.dx))
                i1 = int(wp.floor((p[0] + reach) / grid.dx))
                k0 = wp.max(int(wp.floor((p[2] - reach) / grid.dz)), 0)
                k1 = wp.min(int(wp.floor((p[2] + reach) / grid.dz)), grid.nz - 1)
                for i in range(i0, i1 + 1):
                    x0 = grid.dx * f64(float(i)) - p[0]
                    for k in range(k0, k1 + 1):
                        z0 = grid.dz * f64(float(k)) - p[2]
                        m = wp.static(measure)(x0, x0 + grid.dx, z0, z0 + grid.dz, -p[2], r, width)
                        if m > f64(0.0):
                            # the grain box is periodic in x: a grain across x = L fills the first cells
                            c = ((i % grid.nx) + grid.nx) % grid.nx + grid.nx * k
                            add_exactly(solid, c, m)
                            if fixed[g] == 0:
                                add_exactly(mobile_solid, c, m)
                            for component in range(3):
                                add_exactly(solid_momentum, 3 * c + component, m * v[g][component])

    return deposit_solid


@wp.kernel
def finish_porosity(
    solid: wp.array(dtype=f64),
    mobile_solid: wp.array(dtype=f64),
    solid_momentum: wp.array(dtype=vec3),
    fixed_solid: wp.array(dtype=f64),
    cell_measure: f64,
    grid: Grid,
    keep_old: wp.int32,
    eps_old: wp.array(dtype=f64),
    eps: wp.array(dtype=f64),
    mobile_fraction: wp.array(dtype=f64),
    grain_velocity: wp.array(dtype=vec3),
):
    """ε = 1 − Σm / cell measure (not below min_porosity), the fixed grains' measure included,
    the previous ε kept; the mobile grains' solid fraction; ū_p = Σ m u_p / Σ m (the fixed grains
    at rest)."""
    c = wp.tid()
    total = solid[c] + fixed_solid[c]
    e = wp.max(f64(1.0) - total / cell_measure, grid.min_porosity)
    eps_old[c] = wp.where(keep_old != 0, eps[c], e)
    eps[c] = e
    mobile_fraction[c] = wp.min(mobile_solid[c] / cell_measure, f64(1.0) - e)
    if total > f64(0.0):
        grain_velocity[c] = solid_momentum[c] / total
    else:
        grain_velocity[c] = vec3(f64(0.0))


# --- fluid momentum predictor, pressure and projection ------------------------------------------


@wp.func
def wave_at(wave: Wave, clock: wp.array(dtype=f64)) -> Wave:
    """The wave at the time held in clock[0] (so recorded launches follow the clock)."""
    now = wave
    now.time = clock[0]
    return now


@wp.struct
class TopRow:
    """What the imposed wave gives the faces above the computed region at the clock's time, made
    once per fluid step (``wave_top_row``) instead of once for every face that reads it: u on
    the ghost x-faces (i Δx, (nz+½) Δz), i = −1..nx+1, at u[i + 1]; w on the ghost z-faces
    ((i+½) Δx, (nz+1) Δz), i = −1..nx, at w[i + 1]; p' on the top face above column i, at p[i]."""

    u: wp.array(dtype=f64)
    w: wp.array(dtype=f64)
    p: wp.array(dtype=f64)


@wp.kernel
def wave_top_row(grid: Grid, wave_shape: Wave, clock: wp.array(dtype=f64), top: TopRow):
    """Linear theory's u, w and p' on the top row's ghost faces (``TopRow``); zero with an open top."""
    t = wp.tid()
    wave = wave_at(wave_shape, clock)
    i = t - 1
    waves = grid.top == TOP_WAVES
    top.u[t] = wp.where(waves, wave_velocity(wave, grid.dx * f64(float(i)), grid.dz * (f64(float(grid.nz)) + f64(0.5)))[0], f64(0.0))
    if t < grid.nx + 2:
        top.w[t] = wp.where(waves, wave_velocity(wave, grid.dx * (f64(float(i)) + f64(0.5)), grid.dz * f64(float(grid.nz + 1)))[2], f64(0.0))
    if i >= 0 and i < grid.nx:
        top.p[i] = wp.where(waves, wave_pressure(wave, grid.dx * (f64(float(i)) + f64(0.5)), grid.dz * f64(float(grid.nz))), f64(0.0))


@wp.func
def u_at(u: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid, top: TopRow) -> f64:
    """Interstitial u at face (i, k), with ghost rows: no-slip below, wave theory (or zero gradient) above."""
    if k < 0:
        return -u[u_face(i, 0, grid)]
    if k >= grid.nz:
        if grid.top == TOP_WAVES:
            return top.u[i + 1]
        return u[u_face(i, grid.nz - 1, grid)]
    return u[u_face(i, k, grid)]


@wp.func
def w_at(w: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid, top: TopRow) -> f64:
    if k > grid.nz:
        if grid.top == TOP_WAVES:
            return top.w[i + 1]
        return w[w_face(i, grid.nz, grid)]
    if k < 0:
        return w[w_face(i, 0, grid)]
    return w[w_face(i, k, grid)]


@wp.func
def predict_u_face(
    i: wp.int32,
    k: wp.int32,
    u: wp.array(dtype=f64),
    w: wp.array(dtype=f64),
    eps_old: wp.array(dtype=f64),
    eps: wp.array(dtype=f64),
    drag_u: wp.array(dtype=f64),
    source_u: wp.array(dtype=f64),
    grid: Grid,
    top: TopRow,
    dt: f64,
) -> f64:
    """(ε^{n+1} + Δt K/ρ) u* = ε^n u^n + Δt [−∇·(ε u u) + S/ρ + ν∇²u] on an interior x-face
    (donor-cell advection, drag implicit)."""
    f = u_face(i, k, grid)
    uc = u[f]
    # fluxes of x-momentum through the cell centres either side and the corners above and below
    q_r = f64(0.5) * (eps_old[cell(i, k, grid)] * (uc + u_at(u, i + 1, k, grid, top)))
    q_l = f64(0.5) * (eps_old[cell(i - 1, k, grid)] * (uc + u_at(u, i - 1, k, grid, top)))
    flux_r = q_r * wp.where(q_r > f64(0.0), uc, u_at(u, i + 1, k, grid, top))
    flux_l = q_l * wp.where(q_l > f64(0.0), u_at(u, i - 1, k, grid, top), uc)
    q_t = f64(0.5) * (w_face_porosity(eps_old, i - 1, k + 1, grid) * w_at(w, i - 1, k + 1, grid, top)
                      + w_face_porosity(eps_old, i, k + 1, grid) * w_at(w, i, k + 1, grid, top))
    q_b = f64(0.5) * (w_face_porosity(eps_old, i - 1, k, grid) * w_at(w, i - 1, k, grid, top)
                      + w_face_porosity(eps_old, i, k, grid) * w_at(w, i, k, grid, top))
    flux_t = q_t * wp.where(q_t > f64(0.0), uc, u_at(u, i, k + 1, grid, top))
    flux_b = q_b * wp.where(q_b > f64(0.0), u_at(u, i, k - 1, grid, top), uc)
    advection = -(flux_r - flux_l) / grid.dx - (flux_t - flux_b) / grid.dz
    laplacian = (u_at(u, i + 1, k, grid, top) - f64(2.0) * uc + u_at(u, i - 1, k, grid, top)) / (grid.dx * grid.dx) + (
        u_at(u, i, k + 1, grid, top) - f64(2.0) * uc + u_at(u, i, k - 1, grid, top)
    ) / (grid.dz * grid.dz)
    rhs = advection + source_u[f] / grid.density + grid.viscosity * laplacian
    return (u_face_porosity(eps_old, i, k, grid) * uc + dt * rhs) / (u_face_porosity(eps, i, k, grid) + dt * drag_u[f] / grid.density)


@wp.func
def predict_w_face(
    i: wp.int32,
    k: wp.int32,
    u: wp.array(dtype=f64),
    w: wp.array(dtype=f64),
    eps_old: wp.array(dtype=f64),
    eps: wp.array(dtype=f64),
    drag_w: wp.array(dtype=f64),
    source_w: wp.array(dtype=f64),
    grid: Grid,
    top: TopRow,
    dt: f64,
) -> f64:
    """The same for w on a z-face; the bottom face is a wall (w = 0) or the inflow."""
    f = w_face(i, k, grid)
    if k == 0:
        return wp.where(grid.bottom == BOTTOM_INFLOW, grid.inflow / eps[cell(i, 0, grid)], f64(0.0))
    wc = w[f]
    q_t = f64(0.5) * eps_old[cell(i, k, grid)] * (wc + w_at(w, i, k + 1, grid, top))
    q_b = f64(0.5) * eps_old[cell(i, k - 1, grid)] * (wc + w_at(w, i, k - 1, grid, top))
    if k >= grid.nz:
        q_t = wc * w_face_porosity(eps_old, i, k, grid)
    flux_t = q_t * wp.where(q_t > f64(0.0), wc, w_at(w, i, k + 1, grid, top))
    flux_b = q_b * wp.where(q_b > f64(0.0), w_at(w, i, k - 1, grid, top), wc)
    q_r = f64(0.5) * (u_face_porosity(eps_old, i + 1, k - 1, grid) * u_at(u, i + 1, k - 1, grid, top)
                      + u_face_porosity(eps_old, i + 1, wp.min(k, grid.nz - 1), grid) * u_at(u, i + 1, k, grid, top))
    q_l = f64(0.5) * (u_face_porosity(eps_old, i, k - 1, grid) * u_at(u, i, k - 1, grid, top)
                      + u_face_porosity(eps_old, i, wp.min(k, grid.nz - 1), grid) * u_at(u, i, k, grid, top))
    flux_r = q_r * wp.where(q_r > f64(0.0), wc, w_at(w, i + 1, k, grid, top))
    flux_l = q_l * wp.where(q_l > f64(0.0), w_at(w, i - 1, k, grid, top), wc)
    advection = -(flux_r - flux_l) / grid.dx - (flux_t - flux_b) / grid.dz
    laplacian = (w_at(w, i + 1, k, grid, top) - f64(2.0) * wc + w_at(w, i - 1, k, grid, top)) / (grid.dx * grid.dx) + (
        w_at(w, i, k + 1, grid, top) - f64(2.0) * wc + w_at(w, i, k - 1, grid, top)
    ) / (grid.dz * grid.dz)
    rhs = advection + source_w[f] / grid.density + grid.viscosity * laplacian
    return (w_face_porosity(eps_old, i, k, grid) * wc + dt * rhs) / (w_face_porosity(eps, i, k, grid) + dt * drag_w[f] / grid.density)


@wp.func
def interior_column(i: wp.int32, grid: Grid) -> wp.int32:
    """The x-face whose value a boundary face takes: open sides copy their neighbour (zero
    normal gradient), the periodic face nx is face 0."""
    if grid.periodic != 0:
        return wp.where(i == grid.nx, 0, i)
    return wp.clamp(i, 1, grid.nx - 1)


@wp.kernel
def predict(
    u: wp.array(dtype=f64),
    w: wp.array(dtype=f64),
    eps_old: wp.array(dtype=f64),
    eps: wp.array(dtype=f64),
    mobile_fraction: wp.array(dtype=f64),
    drag_u: wp.array(dtype=f64),
    source_u: wp.array(dtype=f64),
    drag_w: wp.array(dtype=f64),
    source_w: wp.array(dtype=f64),
    grid: Grid,
    top: TopRow,
    dt: f64,
    u_star: wp.array(dtype=f64),
    w_star: wp.array(dtype=f64),
    mobility_u: wp.array(dtype=f64),
    mobility_w: wp.array(dtype=f64),
    coefficient_u: wp.array(dtype=f64),
    coefficient_w: wp.array(dtype=f64),
):
    """Predictor on every x- and z-face, and the face coefficients of the pressure equation:
    the velocity's mobility b = Δt ε/(ρ ε + Δt K) and (ε b + φ_mobile Δt/ρ_s)/h²."""
    t = wp.tid()
    grains = dt / grid.grain_density
    u_faces = (grid.nx + 1) * grid.nz
    if t < u_faces:
        i = t % (grid.nx + 1)
        k = t / (grid.nx + 1)
        source = interior_column(i, grid)
        u_star[t] = predict_u_face(source, k, u, w, eps_old, eps, drag_u, source_u, grid, top, dt)
        b = u_mobility(eps, drag_u, source, k, grid, dt)
        mobility_u[t] = b
        coefficient_u[t] = (u_face_porosity(eps, source, k, grid) * b + u_face_porosity(mobile_fraction, source, k, grid) * grains) / (grid.dx * grid.dx)
    else:
        f = t - u_faces
        i = f % grid.nx
        k = f / grid.nx
        w_star[f] = predict_w_face(i, k, u, w, eps_old, eps, drag_w, source_w, grid, top, dt)
        if k > 0:
            b = w_mobility(eps, drag_w, i, k, grid, dt)
            mobility_w[f] = b
            coefficient_w[f] = (w_face_porosity(eps, i, k, grid) * b + mobile_face_z(mobile_fraction, i, k, grid) * grains) / (grid.dz * grid.dz)


@wp.func
def u_mobility(eps: wp.array(dtype=f64), drag_u: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid, dt: f64) -> f64:
    """b = Δt ε /(ρ ε + Δt K): the velocity change per unit pressure gradient on an x-face,
    the implicit drag K included."""
    e = u_face_porosity(eps, i, k, grid)
    return dt * e / (grid.density * e + dt * drag_u[u_face(i, k, grid)])


@wp.func
def w_mobility(eps: wp.array(dtype=f64), drag_w: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid, dt: f64) -> f64:
    e = w_face_porosity(eps, i, k, grid)
    return dt * e / (grid.density * e + dt * drag_w[w_face(i, k, grid)])


@wp.func
def solid_flux_x(eps: wp.array(dtype=f64), grain_velocity: wp.array(dtype=vec3), i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    """(1 − ε) ū_p,x on an x-face, averaged from the cells either side."""
    left = cell(i - 1, k, grid)
    right = cell(i, k, grid)
    return f64(0.5) * ((f64(1.0) - eps[left]) * grain_velocity[left][0] + (f64(1.0) - eps[right]) * grain_velocity[right][0])


@wp.func
def solid_flux_z(eps: wp.array(dtype=f64), grain_velocity: wp.array(dtype=vec3), i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    """(1 − ε) ū_p,z on a z-face; none through the floor, half the top row's through the top."""
    if k <= 0:
        return f64(0.0)
    below = cell(i, k - 1, grid)
    flux = f64(0.5) * (f64(1.0) - eps[below]) * grain_velocity[below][2]
    if k < grid.nz:
        above = cell(i, k, grid)
        flux += f64(0.5) * (f64(1.0) - eps[above]) * grain_velocity[above][2]
    return flux


@wp.func
def mobile_face_z(mobile_fraction: wp.array(dtype=f64), i: wp.int32, k: wp.int32, grid: Grid) -> f64:
    """Mobile solid fraction on a z-face (grain-free above the computed region)."""
    below = mobile_fraction[cell(i, k - 1, grid)]
    if k >= grid.nz:
        return f64(0.5) * below
    return f64(0.5) * (below + mobile_fraction[cell(i, k, grid)])


# --- grain–fluid forces ---------------------------------------------------------------------
#
# The drag is implicit on the fluid side (MODEL.md §3, with the sign fixed): each grain i has a
# coefficient c_i = β_i V_i /(1 − ε_i), spread onto the faces with the bilinear weights w_if that
# also interpolate u_f to it: K_f = Σ w_if c_i / V_cell, S_f = Σ w_if c_i u_p,i / V_cell. After a
# fluid step the exchange kernel samples u_f at every grain and deposits K, S for the next step
# from the same state, so at that instant Σ c_i (u_f(x_i) − u_p,i) is exactly Σ V (K u − S).


@wp.func
def bilinear_weights(s: f64, t: f64) -> wp.vec4d:
    return wp.vec4d((f64(1.0) - s) * (f64(1.0) - t), s * (f64(1.0) - t), (f64(1.0) - s) * t, s * t)


@wp.func
def u_stencil(pos: vec3, grid: Grid) -> tuple[wp.vec4i, wp.vec4d]:
    """The four x-faces (i Δx, (k+½) Δz) around a point and their bilinear weights."""
    fx = pos[0] / grid.dx
    i = int(wp.floor(fx))
    s = fx - f64(float(i))
    fz = wp.clamp(pos[2] / grid.dz - f64(0.5), f64(0.0), f64(float(grid.nz - 1)))
    k = wp.min(int(wp.floor(fz)), wp.max(grid.nz - 2, 0))
    t = wp.min(fz - f64(float(k)), f64(1.0))
    k1 = wp.min(k + 1, grid.nz - 1)
    faces = wp.vec4i(u_face(i, k, grid), u_face(i + 1, k, grid), u_face(i, k1, grid), u_face(i + 1, k1, grid))
    return faces, bilinear_weights(s, t)


@wp.func
def w_stencil(pos: vec3, grid: Grid) -> tuple[wp.vec4i, wp.vec4d]:
    """The four z-faces ((i+½) Δx, k Δz) around a point and their bilinear weights."""
    gx = pos[0] / grid.dx - f64(0.5)
    i = int(wp.floor(gx))
    s = gx - f64(float(i))
    gz = wp.clamp(pos[2] / grid.dz, f64(0.0), f64(float(grid.nz)))
    k = wp.min(int(wp.floor(gz)), grid.nz - 1)
    t = gz - f64(float(k))
    faces = wp.vec4i(w_face(i, k, grid), w_face(i + 1, k, grid), w_face(i, k + 1, grid), w_face(i + 1, k + 1, grid))
    return faces, bilinear_weights(s, t)


@wp.func
def porosity_at(eps: wp.array(dtype=f64), pos: vec3, grid: Grid) -> f64:
    """ε at a point, bilinear between cell centres (clamped at the bottom and top rows)."""
    cx = pos[0] / grid.dx - f64(0.5)
    i = int(wp.floor(cx))
    s = cx - f64(float(i))
    cz = wp.clamp(pos[2] / grid.dz - f64(0.5), f64(0.0), f64(float(grid.nz - 1)))
    k = wp.min(int(wp.floor(cz)), wp.max(grid.nz - 2, 0))
    t = wp.min(cz - f64(float(k)), f64(1.0))
    k1 = wp.min(k + 1, grid.nz - 1)
    c = bilinear_weights(s, t)
    return (
        c[0] * eps[cell(i, k, grid)] + c[1] * eps[cell(i + 1, k, grid)]
        + c[2] * eps[cell(i, k1, grid)] + c[3] * eps[cell(i + 1, k1, grid)]
    )


@wp.func
def faces_at(on_u: wp.array(dtype=f64), on_w: wp.array(dtype=f64), fu: wp.vec4i, cu: wp.vec4d, fw: wp.vec4i, cw: wp.vec4d) -> vec3:
    """A face-centred vector (x part on x-faces, z part on z-faces) at a point, bilinear on its
    stencils: the fluid velocity, or ∇p' from the face gradients the projection used."""
    return vec3(
        cu[0] * on_u[fu[0]] + cu[1] * on_u[fu[1]] + cu[2] * on_u[fu[2]] + cu[3] * on_u[fu[3]],
        f64(0.0),
        cw[0] * on_w[fw[0]] + cw[1] * on_w[fw[1]] + cw[2] * on_w[fw[2]] + cw[3] * on_w[fw[3]],
    )


@wp.struct
class InBedView:
    """What the in-bed grid lends the exchange (``fluid/exchange.py``)."""

    u: wp.array(dtype=f64)
    w: wp.array(dtype=f64)
    gradient_u: wp.array(dtype=f64)
    gradient_w: wp.array(dtype=f64)
    eps: wp.array(dtype=f64)
    grid: Grid
    wave_shape: Wave
    clock: wp.array(dtype=f64)
    # the exchange's deposits on the faces, summed exactly (fluid/exact_sums.py)
    drag_u: wp.array2d(dtype=wp.int64)
    source_u: wp.array2d(dtype=wp.int64)
    drag_w: wp.array2d(dtype=wp.int64)
    source_w: wp.array2d(dtype=wp.int64)


@wp.struct
class InBedStencil:
    """Where a grain read the in-bed grid: its x- and z-face stencils, and whether it is inside."""

    fu: wp.vec4i
    cu: wp.vec4d
    fw: wp.vec4i
    cw: wp.vec4d
    inside: wp.int32


@wp.func
def in_bed_instant(view: InBedView) -> Wave:
    return wave_at(view.wave_shape, view.clock)


@wp.func
def in_bed_sees(view: InBedView, wave: Wave, g: wp.int32, pos: vec3, vg: vec3, r: f64, volume: f64):
    """Inside the computed region: u_f and ∇p' bilinear on the face stencils, ε bilinear between
    the centres, F_p = −V_p ∇p'. Above it the grain feels wave theory at ε = 1 (MODEL.md §1)."""
    where = InBedStencil()
    grid = view.grid
    where.inside = wp.where(pos[2] < grid.dz * f64(float(grid.nz)), 1, 0)
    fu, cu = u_stencil(pos, grid)
    fw, cw = w_stencil(pos, grid)
    where.fu = fu
    where.cu = cu
    where.fw = fw
    where.cw = cw
    fluid = vec3(f64(0.0))
    gradient = vec3(f64(0.0))
    porosity = f64(1.0)
    if where.inside != 0:
        fluid = faces_at(view.u, view.w, fu, cu, fw, cw)
        gradient = faces_at(view.gradient_u, view.gradient_w, fu, cu, fw, cw)
        porosity = porosity_at(view.eps, pos, grid)
    else:
        fluid, gradient = wave_kinematics(wave, pos[0], pos[2])
        if grid.top != TOP_WAVES:
            gradient = vec3(f64(0.0))
    return porosity, fluid, -volume * gradient, where


@wp.func
def in_bed_gives(view: InBedView, where: InBedStencil, g: wp.int32, c: f64, vg: vec3, fluid: vec3):
    """Inside the computed region, c_i and c_i u_p onto the faces with the weights that gave u_f."""
    if where.inside != 0:
        grid = view.grid
        share = c / (grid.dx * grid.dz * grid.slab)
        for corner in range(4):
            add_exactly(view.drag_u, where.fu[corner], share * where.cu[corner])
            add_exactly(view.source_u, where.fu[corner], share * where.cu[corner] * vg[0])
            add_exactly(view.drag_w, where.fw[corner], share * where.cw[corner])
            add_exactly(view.source_w, where.fw[corner], share * where.cw[corner] * vg[2])


in_bed_sampling = samplings.register("in_bed")(Sampling("in_bed", InBedView, in_bed_instant, in_bed_sees, in_bed_gives))
