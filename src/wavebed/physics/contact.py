"""Contact laws, built from sub-models chosen by name (in the manner of LAMMPS ``granular``).

A contact law is three sub-models:

* **normal**: the elastic normal force as a function of the overlap δ;
* **damping**: the dissipative part, combined with the elastic force;
* **tangential**: the tangential force and the update of the tangential history ξ.

Each sub-model is a small Warp function registered under a public name. :func:`make_contact_law`
composes one of each into a single ``wp.func`` used by every contact: grain–grain, grain–fixed
hemisphere and grain–wall all go through it (a fixed body simply has zero inverse mass, which enters
only through the effective mass used by the analytic helpers below).

The vector arguments are generic (``typing.Any``): the same sub-model serves grains moving in the
x–z plane (2-vectors, see :mod:`wavebed.dem.motion`) and in space (3-vectors).

Sign conventions used by every sub-model:
``n`` is the unit normal from grain *i* towards the other body, ``δ > 0`` the overlap,
``v`` the velocity of *i*'s contact point relative to the other body's contact point,
``v_n = v·n`` the closing speed (positive while approaching). The law returns the force on *i*.

The module also holds the analytic answers for a single linear spring–dashpot collision, used to
check the time step and by the verification tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import warp as wp

from wavebed.registry import Registry

f64 = wp.float64


@wp.struct
class ContactParameters:
    """Material constants of one kind of contact, SI units."""

    normal_stiffness: wp.float64  # k_n, N/m
    tangential_stiffness: wp.float64  # k_t, N/m
    normal_damping: wp.float64  # η_n, kg/s
    tangential_damping: wp.float64  # η_t, kg/s
    friction: wp.float64  # μ, Coulomb coefficient


@dataclass(frozen=True)
class SubModel:
    """A registered contact sub-model: its Warp function and a one-line description."""

    function: object
    description: str


normal_models: Registry[SubModel] = Registry("normal contact model")
damping_models: Registry[SubModel] = Registry("normal damping model")
tangential_models: Registry[SubModel] = Registry("tangential contact model")


# --- normal ----------------------------------------------------------------------------------


@wp.func
def normal_hooke(delta: f64, p: ContactParameters) -> f64:
    """Linear spring: F_n = k_n δ  [N]  (Cundall & Strack 1979)."""
    return p.normal_stiffness * delta


normal_models.register("hooke")(SubModel(normal_hooke, "linear spring F = k_n δ"))


# --- damping ---------------------------------------------------------------------------------


@wp.func
def damping_viscous(elastic: f64, closing_speed: f64, p: ContactParameters) -> f64:
    """Linear dashpot: F_n = k_n δ + η_n v_n  [N]. May turn attractive just before separation,
    which is what gives the textbook restitution e = exp(−πζ/√(1−ζ²))."""
    return elastic + p.normal_damping * closing_speed


@wp.func
def damping_viscous_repulsive(elastic: f64, closing_speed: f64, p: ContactParameters) -> f64:
    """Linear dashpot clipped at zero, F_n = max(k_n δ + η_n v_n, 0)  [N]: contacts never pull
    (LAMMPS ``limit_damping``)."""
    return wp.max(elastic + p.normal_damping * closing_speed, f64(0.0))


damping_models.register("viscous")(SubModel(damping_viscous, "F = k_n δ + η_n v_n"))
damping_models.register("viscous_repulsive")(
    SubModel(damping_viscous_repulsive, "F = max(k_n δ + η_n v_n, 0), never attractive")
)


# --- tangential ------------------------------------------------------------------------------


@wp.func
def coulomb_limit(xi_new: Any, v_t: Any, normal_force: f64, p: ContactParameters):
    """Spring–dashpot force F_t = −k_t ξ − η_t v_t [N], cut to the Coulomb limit μ|F_n|.

    When the contact slides, F_t keeps its direction at length μ|F_n| and the spring is reset
    to ξ = −(F_t + η_t v_t)/k_t, so that it holds exactly the Coulomb force (as LAMMPS
    ``gran/hooke/history``). Returns (F_t on grain i, new ξ).
    """
    force = -p.tangential_stiffness * xi_new - p.tangential_damping * v_t
    limit = p.friction * wp.abs(normal_force)
    magnitude_squared = wp.dot(force, force)
    # compared squared: the square root is only needed when the contact slides
    if magnitude_squared > limit * limit:
        force = force * (limit / wp.sqrt(magnitude_squared))
        xi_new = -(force + p.tangential_damping * v_t) / p.tangential_stiffness
    return force, xi_new


@wp.func
def tangential_history(xi: Any, v_t: Any, n: Any, normal_force: f64, p: ContactParameters, dt: f64):
    """Cundall–Strack spring–dashpot with Coulomb friction (Cundall & Strack 1979), as LAMMPS
    ``gran/hooke/history``: the spring ξ is projected onto the current tangent plane and
    stretched by the slip, ξ ← ξ − (ξ·n) n + v_t Δt, then :func:`coulomb_limit`. The projection
    shortens ξ by a factor cos θ per step of contact rotation θ, an O(θ²) loss; in the quasi-2D
    slice, where ξ turns with the tangent, that is the only difference from an exact rotation."""
    return coulomb_limit(xi - wp.dot(xi, n) * n + v_t * dt, v_t, normal_force, p)


@wp.func
def tangential_history_rescaled(xi: Any, v_t: Any, n: Any, normal_force: f64, p: ContactParameters, dt: f64):
    """As ``history``, but the projected spring is rescaled to its former length, so that a
    rotating contact keeps its stored force (Luding 2008, Granular Matter 10, 235)."""
    xi_plane = xi - wp.dot(xi, n) * n
    plane_squared = wp.dot(xi_plane, xi_plane)
    if plane_squared > f64(0.0):
        xi_plane = xi_plane * wp.sqrt(wp.dot(xi, xi) / plane_squared)
    return coulomb_limit(xi_plane + v_t * dt, v_t, normal_force, p)


@wp.func
def tangential_frictionless(xi: Any, v_t: Any, n: Any, normal_force: f64, p: ContactParameters, dt: f64):
    """No tangential force and no history: smooth spheres."""
    return type(v_t)(f64(0.0)), type(xi)(f64(0.0))


tangential_models.register("history")(
    SubModel(tangential_history, "Cundall–Strack spring–dashpot with Coulomb limit μ|F_n|, spring projected")
)
tangential_models.register("history_rescaled")(
    SubModel(tangential_history_rescaled, "as history, spring rescaled to keep its length")
)
tangential_models.register("frictionless")(SubModel(tangential_frictionless, "F_t = 0"))


def make_contact_law(normal: str, damping: str, tangential: str):
    """Compose three registered sub-models into one contact ``wp.func``.

    ``contact(delta, n, v, xi, p, dt) -> (force on i, new ξ)``, generic in the vector type.
    """
    normal_fn = normal_models[normal].function
    damping_fn = damping_models[damping].function
    tangential_fn = tangential_models[tangential].function

    @wp.func
    def contact(delta: f64, n: Any, v: Any, xi: Any, p: ContactParameters, dt: f64):
        closing_speed = wp.dot(v, n)
        normal_force = wp.static(damping_fn)(wp.static(normal_fn)(delta, p), closing_speed, p)
        v_t = v - closing_speed * n
        tangential_force, xi_new = wp.static(tangential_fn)(xi, v_t, n, normal_force, p, dt)
        return -normal_force * n + tangential_force, xi_new

    return contact


# --- analytic answers for one linear spring–dashpot collision ----------------------------------


def effective_mass(mass_a: float, mass_b: float = math.inf) -> float:
    """m_eff = m_a m_b / (m_a + m_b) [kg]; a fixed body or a wall has m_b = ∞, so m_eff = m_a."""
    if math.isinf(mass_b):
        return mass_a
    return mass_a * mass_b / (mass_a + mass_b)


def damping_ratio(stiffness: float, damping: float, mass: float) -> float:
    """ζ = η / (2 √(k m_eff)), dimensionless."""
    return damping / (2.0 * math.sqrt(stiffness * mass))


def restitution_coefficient(stiffness: float, damping: float, mass: float) -> float:
    """Normal restitution of a linear spring–dashpot, e = exp(−πζ/√(1−ζ²)).

    Standard result for an underdamped oscillator whose contact ends when the overlap returns to
    zero (e.g. Schäfer, Dippel & Wolf 1996, J. Phys. I France 6, 5). ``mass`` is m_eff.
    """
    zeta = damping_ratio(stiffness, damping, mass)
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))


def contact_duration(stiffness: float, damping: float, mass: float) -> float:
    """Contact time t_c = π / √(k/m_eff − (η/2m_eff)²) [s] (same source); ∞ if overdamped."""
    omega_squared = stiffness / mass - (damping / (2.0 * mass)) ** 2
    if omega_squared <= 0.0:
        return math.inf
    return math.pi / math.sqrt(omega_squared)
