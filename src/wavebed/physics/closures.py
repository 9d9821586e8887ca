"""Turbulence closures of a horizontally averaged water column: the eddy viscosity ν_t(z).

Each closure is a Warp function ``update(column, parameters, dt)`` registered by name. It reads
the column's velocity u (cell centres, the previous step) and solid fraction φ, advances its own
state where it has one, and writes ν_t on the cell faces. The column solver composes it with the
momentum equation (:mod:`wavebed.fluid.column`); nothing here knows about grains or devices.

* ``laminar``: ν_t = 0.
* ``mixing_length``: Prandtl, ν_t = l_m² |∂u/∂z|. Above a rough floor l_m = κ (z + z₀), z₀ = k_s/30
  (Nikuradse), which gives the log law u = (u*/κ) ln(1 + z/z₀); the floor's stress is that law
  between the floor and the first cell centre (a rough-wall function). Through a bed of grains l_m is
  damped by the solid fraction, l_m = κ ∫₀^z (φ_max − φ)/φ_max dζ (Li & Sawamoto 1995, J. Hydraul.
  Eng. 121, 297; as used by Revil-Baudard & Chauchat 2013 and Maurin et al. 2015 for DEM–RANS
  bedload), so l_m ≈ 0 inside the bed and κ times the height above it. At a smooth floor
  (k_s = 0) van Driest's (1956) damping 1 − exp(−z u*/(A⁺ν)), A⁺ = 26, with u* from the floor's
  shear stress of the previous step.
* ``k_omega``: Wilcox (2006), *Turbulence Modeling for CFD*, 3rd ed., §4.3: ν_t = k/ω̃,
  ω̃ = max(ω, C_lim |∂u/∂z|/√β*), with α = 13/25, β = 0.0708, β* = 0.09, σ = 1/2, σ* = 3/5,
  σ_d = 1/8 (cross diffusion), C_lim = 7/8. Rough floor: k = 0 and ω = u*² S_R/ν with
  S_R = (200/k_s⁺)² for k_s⁺ ≤ 5, 100/k_s⁺ + [(200/k_s⁺)² − 100/k_s⁺] e^{5 − k_s⁺} above
  (Wilcox 2006, eq. 7.185; k_s⁺ = u* k_s/ν); a smooth floor takes k_s⁺ = 0.1 (nearly the
  smooth-wall limit ω → 6ν/(β y²)). In a bed of grains the equations are weighted by the
  porosity ε, and the drag removes fluctuation energy at the rate 2K/ρ (grains that do not follow
  the turbulent eddies; the t_mf = 0 limit of Chauchat's two-fluid closure, Chauchat et al. 2017,
  Geosci. Model Dev. 10, 4367).

Units: ν_t [m²/s], k [m²/s²], ω [1/s], κ and all constants dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass

import warp as wp

from wavebed.registry import Registry

f64 = wp.float64

KAPPA = 0.41
VAN_DRIEST_A_PLUS = 26.0

# Wilcox (2006) k–ω constants
ALPHA = 13.0 / 25.0
BETA = 0.0708
BETA_STAR = 0.09
SIGMA = 0.5
SIGMA_STAR = 0.6
SIGMA_D = 0.125
C_LIM = 7.0 / 8.0
SMOOTH_ROUGHNESS_PLUS = 0.1


@wp.struct
class Column:
    """The arrays of a column of nz cells (faces 0..nz, face 0 the floor z = 0)."""

    nz: wp.int32
    z_face: wp.array(dtype=f64)
    z_centre: wp.array(dtype=f64)
    u: wp.array(dtype=f64)  # interstitial velocity along x at the centres [m/s]
    eps: wp.array(dtype=f64)  # porosity
    drag: wp.array(dtype=f64)  # K [kg m⁻³ s⁻¹] of the grains on the fluid
    nu_t: wp.array(dtype=f64)  # on the faces [m²/s]
    k: wp.array(dtype=f64)  # turbulent kinetic energy at the centres (k_omega)
    omega: wp.array(dtype=f64)  # specific dissipation rate at the centres (k_omega)
    status: wp.array(dtype=f64)  # [0]: floor shear stress τ_0 [Pa] of the last step; [1]: floor coefficient C_0 (τ_0/ρ = C_0 u_0) [m/s]
    lower: wp.array(dtype=f64)  # tridiagonal work arrays
    diagonal: wp.array(dtype=f64)
    upper: wp.array(dtype=f64)
    right: wp.array(dtype=f64)


@wp.struct
class ClosureParameters:
    viscosity: f64  # ν [m²/s]
    density: f64  # ρ_f [kg/m³]
    kappa: f64
    floor_roughness: f64  # Nikuradse k_s of the floor [m]; 0 is a smooth floor
    max_solid_fraction: f64  # φ_max of Li & Sawamoto; ≤ 0: the largest φ of the column


@dataclass(frozen=True)
class Closure:
    """A registered closure: its ``update`` (a ``wp.func`` that sets ν_t on the faces, and the
    floor's stress, from the column's state) and what it is.

    ``turbulent``: it makes an eddy viscosity (a laminar column's wave boundary layer is Stokes');
    ``needs_k_omega``: it evolves k and ω, which are then part of the flow's health."""

    update: wp.Function  # update(column, parameters, dt): ν_t on the faces, the floor's C_0
    description: str
    turbulent: bool = True
    needs_k_omega: bool = False


closures: Registry[Closure] = Registry("turbulence closure")


@wp.func
def solve_tridiagonal(column: Column, x: wp.array(dtype=f64)):
    """Thomas algorithm on column.lower/diagonal/upper/right (overwritten) into x."""
    n = column.nz
    for i in range(1, n):
        m = column.lower[i] / column.diagonal[i - 1]
        column.diagonal[i] = column.diagonal[i] - m * column.upper[i - 1]
        column.right[i] = column.right[i] - m * column.right[i - 1]
    x[n - 1] = column.right[n - 1] / column.diagonal[n - 1]
    for j in range(n - 1):
        i = n - 2 - j
        x[i] = (column.right[i] - column.upper[i] * x[i + 1]) / column.diagonal[i]


@wp.func
def shear_at_face(column: Column, f: wp.int32) -> f64:
    """∂u/∂z on face f (no slip at the floor, free slip at the top)."""
    if f == 0:
        return column.u[0] / column.z_centre[0]
    if f >= column.nz:
        return f64(0.0)
    return (column.u[f] - column.u[f - 1]) / (column.z_centre[f] - column.z_centre[f - 1])


@wp.func
def friction_velocity(column: Column, parameters: ClosureParameters) -> f64:
    """u* = √(|τ_0|/ρ) from the floor shear stress of the previous step."""
    return wp.sqrt(wp.abs(column.status[0]) / parameters.density)


@wp.func
def laminar(column: Column, parameters: ClosureParameters, dt: f64):
    for f in range(column.nz + 1):
        column.nu_t[f] = f64(0.0)
    column.status[1] = viscous_floor(column, parameters)


@wp.func
def viscous_floor(column: Column, parameters: ClosureParameters) -> f64:
    """C_0 = ε_0 (ν + ν_t,0)/z_c0: the floor's no-slip stress resolved by the first cell."""
    return column.eps[0] * (parameters.viscosity + column.nu_t[0]) / column.z_centre[0]


@wp.func
def rough_floor(column: Column, parameters: ClosureParameters) -> f64:
    """C_0 = ε_0 κ² |u_0| / ln²(1 + z_c0/z₀): the log law between a fully rough floor and the first
    centre (Nikuradse: the roughness elements carry the stress by form drag, so ν does not
    enter); exact for u = (u*/κ) ln(1 + z/z₀) whatever the first cell's size."""
    z0 = parameters.floor_roughness / f64(30.0)
    log = wp.log(f64(1.0) + column.z_centre[0] / z0)
    return column.eps[0] * parameters.kappa * parameters.kappa * wp.abs(column.u[0]) / (log * log)


@wp.func
def mixing_length(column: Column, parameters: ClosureParameters, dt: f64):
    phi_max = parameters.max_solid_fraction
    if phi_max <= f64(0.0):
        phi_max = f64(0.0)
        for c in range(column.nz):
            phi_max = wp.max(phi_max, f64(1.0) - column.eps[c])
    z0 = parameters.floor_roughness / f64(30.0)
    u_star = friction_velocity(column, parameters)
    free_height = f64(0.0)  # ∫₀^z (φ_max − φ)/φ_max dζ
    for f in range(column.nz + 1):
        if f > 0:
            c = f - 1
            fraction = f64(1.0)
            if phi_max > f64(0.0):
                fraction = wp.max(f64(1.0) - (f64(1.0) - column.eps[c]) / phi_max, f64(0.0))
            free_height += fraction * (column.z_face[f] - column.z_face[f - 1])
        length = parameters.kappa * (free_height + z0)
        if parameters.floor_roughness <= f64(0.0):
            length = length * (f64(1.0) - wp.exp(-free_height * u_star / (f64(VAN_DRIEST_A_PLUS) * parameters.viscosity)))
        column.nu_t[f] = length * length * wp.abs(shear_at_face(column, f))
    if parameters.floor_roughness > f64(0.0):
        column.status[1] = rough_floor(column, parameters)
    else:
        column.status[1] = viscous_floor(column, parameters)


@wp.func
def rough_wall_omega(column: Column, parameters: ClosureParameters) -> f64:
    """ω at the floor, Wilcox (2006) eq. 7.185 (see the module docstring)."""
    u_star = wp.max(friction_velocity(column, parameters), f64(1.0e-6))
    ks_plus = f64(SMOOTH_ROUGHNESS_PLUS)
    if parameters.floor_roughness > f64(0.0):
        ks_plus = wp.max(u_star * parameters.floor_roughness / parameters.viscosity, f64(SMOOTH_ROUGHNESS_PLUS))
    low = (f64(200.0) / ks_plus) * (f64(200.0) / ks_plus)
    s_r = low
    if ks_plus > f64(5.0):
        s_r = f64(100.0) / ks_plus + (low - f64(100.0) / ks_plus) * wp.exp(f64(5.0) - ks_plus)
    return u_star * u_star * s_r / parameters.viscosity


@wp.func
def limited_omega(column: Column, c: wp.int32) -> f64:
    """ω̃ = max(ω, C_lim |∂u/∂z|/√β*) at a centre (Wilcox's stress limiter)."""
    shear = f64(0.5) * (wp.abs(shear_at_face(column, c)) + wp.abs(shear_at_face(column, c + 1)))
    return wp.max(column.omega[c], f64(C_LIM) * shear / wp.sqrt(f64(BETA_STAR)))


@wp.func
def k_omega(column: Column, parameters: ClosureParameters, dt: f64):
    """One implicit step of k and ω (production and cross diffusion explicit, destruction
    linearised), then ν_t = k/ω̃ on the faces."""
    n = column.nz
    nu = parameters.viscosity
    omega_wall = rough_wall_omega(column, parameters)
    # eddy viscosity of the previous state at the centres
    for equation in range(2):
        for c in range(n):
            eps = column.eps[c]
            nu_c = column.k[c] / limited_omega(column, c)
            shear = f64(0.5) * (shear_at_face(column, c) + shear_at_face(column, c + 1))
            production = nu_c * shear * shear
            sigma = wp.where(equation == 0, f64(SIGMA_STAR), f64(SIGMA))
            # face diffusivities ε (ν + σ k/ω) below and above the centre
            below = f64(0.0)
            above = f64(0.0)
            dz = column.z_face[c + 1] - column.z_face[c]
            if c > 0:
                nu_b = f64(0.5) * (nu_c + column.k[c - 1] / limited_omega(column, c - 1))
                eps_b = f64(0.5) * (eps + column.eps[c - 1])
                below = dt * eps_b * (nu + sigma * nu_b) / ((column.z_centre[c] - column.z_centre[c - 1]) * dz)
            else:
                below = dt * eps * (nu + sigma * nu_c) / (column.z_centre[0] * dz)
            if c < n - 1:
                nu_a = f64(0.5) * (nu_c + column.k[c + 1] / limited_omega(column, c + 1))
                eps_a = f64(0.5) * (eps + column.eps[c + 1])
                above = dt * eps_a * (nu + sigma * nu_a) / ((column.z_centre[c + 1] - column.z_centre[c]) * dz)
            if equation == 0:
                sink = dt * (eps * f64(BETA_STAR) * column.omega[c] + f64(2.0) * column.drag[c] / parameters.density)
                column.right[c] = eps * column.k[c] + dt * eps * production
            else:
                sink = dt * eps * f64(BETA) * column.omega[c]
                cross = f64(0.0)
                if c > 0 and c < n - 1:
                    dk = (column.k[c + 1] - column.k[c - 1]) / (column.z_centre[c + 1] - column.z_centre[c - 1])
                    dw = (column.omega[c + 1] - column.omega[c - 1]) / (column.z_centre[c + 1] - column.z_centre[c - 1])
                    if dk * dw > f64(0.0):
                        cross = f64(SIGMA_D) / column.omega[c] * dk * dw
                gain = f64(ALPHA) * column.omega[c] / wp.max(column.k[c], f64(1.0e-20)) * production
                column.right[c] = eps * column.omega[c] + dt * eps * (gain + cross)
                if c == 0:
                    column.right[c] = column.right[c] + below * omega_wall
            column.lower[c] = -below
            column.upper[c] = -above
            column.diagonal[c] = eps + below + above + sink
        if equation == 0:
            solve_tridiagonal(column, column.k)
        else:
            solve_tridiagonal(column, column.omega)
    for c in range(n):
        column.k[c] = wp.max(column.k[c], f64(1.0e-14))
        column.omega[c] = wp.max(column.omega[c], f64(1.0e-8))
    column.nu_t[0] = f64(0.0)
    column.nu_t[n] = column.k[n - 1] / limited_omega(column, n - 1)
    for f in range(1, n):
        column.nu_t[f] = f64(0.5) * (column.k[f - 1] / limited_omega(column, f - 1) + column.k[f] / limited_omega(column, f))
    column.status[1] = viscous_floor(column, parameters)


closures.register("laminar")(Closure(laminar, "no eddy viscosity", turbulent=False))
closures.register("mixing_length")(
    Closure(mixing_length, "Prandtl mixing length κz, damped in the bed (Li & Sawamoto 1995), van Driest at a smooth floor")
)
closures.register("k_omega")(Closure(k_omega, "Wilcox (2006) k–ω with the rough-wall ω condition", needs_k_omega=True))
