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

Each sub-model owns its constants, as LAMMPS ``granular`` sub-models do (``num_coeffs``,
``coeffs_to_local`` in ``gran_sub_mod.h``): it declares the ``[contact]`` keys it reads with their
units, ranges and defaults (:class:`Parameter`), how it fills the kernel struct
:class:`ContactParameters` from them, and what it needs or keeps (another sub-model, a
per-contact history). The case file's ``[contact]`` section is made from these declarations, so a
new sub-model is one function, its declaration and one registration.

The analytic answers for one collision, which the sub-models' contact times and the verification
tests use, are in :mod:`wavebed.physics.collisions`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Annotated, Any, Callable

import warp as wp
from pydantic import Field

from wavebed import units
from wavebed.quantities import Damping, SIUnit, Stiffness, Velocity, quantity
from wavebed.physics.collisions import (
    contact_duration,
    damping_ratio,
    effective_moduli,
    hertz_contact_duration,
    hertz_damping_for_restitution,
    largest_overlap,
    restitution_coefficient,
    restitution_damping_ratio,
)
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
    effective_youngs_modulus: wp.float64  # E* of Hertz, Pa
    effective_shear_modulus: wp.float64  # G* of Mindlin, Pa
    hertz_damping: wp.float64  # α of the Hertzian dashpot (from the requested restitution)
    rolling_friction: wp.float64  # μ_r: the rolling torque is at most μ_r R* |F_n|
    rolling_stiffness_factor: wp.float64  # of the elastic–plastic rolling spring k_r = factor k_n μ_r² R*²
    rolling_damping: wp.float64  # η_r: the elastic–plastic rolling dashpot's fraction of critical damping
    normal_damping_ratio: wp.float64  # ζ of a pair's dashpot η_n = 2ζ √(k_n m*) (from the requested restitution)
    tangential_damping_fraction: wp.float64  # η_t = this × the pair's η_n (with normal_damping_ratio)


@dataclass(frozen=True)
class Parameter:
    """A ``[contact]`` key a sub-model reads: its type (with unit and range), default and meaning."""

    annotation: Any
    default: float
    description: str


@dataclass(frozen=True)
class SubModel:
    """A registered contact sub-model.

    ``function``: its Warp function; ``parameters``: the ``[contact]`` keys it reads;
    ``fill(p, law)``: how it sets its fields of :class:`ContactParameters` from a
    :class:`ContactLaw`; ``requires``: the sub-models of another slot it only works with
    (``{"normal": ("hertz",)}``); ``history``: whether it keeps a per-contact state (a rolling
    spring). A normal model gives the ``duration(law, m*, R*)`` of an impact, for the time step,
    and says whether that depends on the impact speed; a damping model its ``restitution(law, m*)``,
    the dashpot ``coefficient(law, m*)`` of a pair [kg/s] where it is linear, and a
    ``check(law, m*)`` of its constants for the lightest pair.

    ``derive(law, m, d)`` gives constants that follow from the others and the case's grains (a
    stiffness from a stated overlap): ``m`` [kg] and ``d`` [m] are the heaviest contact's, the
    largest mobile grain against a fixed body. The keys it gives are no longer the user's to set
    (``derives``)."""

    function: object  # a wp.Function, or (rolling) a factory of one for a motion's spin length
    description: str
    parameters: dict[str, Parameter] = field(default_factory=dict)
    fill: Callable[[ContactParameters, "ContactLaw"], None] | None = None
    requires: dict[str, tuple[str, ...]] = field(default_factory=dict)
    history: bool = False
    duration: Callable[["ContactLaw", float, float], float] | None = None
    speed_dependent: bool = False
    restitution: Callable[["ContactLaw", float], float] | None = None
    check: Callable[["ContactLaw", float], str | None] | None = None
    coefficient: Callable[["ContactLaw", float], float] | None = None
    derive: Callable[["ContactLaw", float, float], dict[str, float]] | None = None
    derives: tuple[str, ...] = ()


# the constants the sub-models below read, each declared once
NORMAL_STIFFNESS = Parameter(Stiffness, 100.0, "Normal spring constant k_n (the paper's 1.0e5 dyn/cm).")
TANGENTIAL_STIFFNESS = Parameter(Stiffness, 25.0, "Tangential spring constant k_t (the paper's 2.5e4 dyn/cm).")
NORMAL_DAMPING = Parameter(Damping, 5.0e-3, "Normal dashpot η_n (the paper's 5.0 g/s).")
TANGENTIAL_DAMPING = Parameter(Damping, 2.5e-3, "Tangential dashpot η_t (the paper's 2.5 g/s).")
YOUNGS_MODULUS = Parameter(
    Annotated[float, quantity(units.PRESSURE), Field(ge=1.0e3, le=1.0e12), SIUnit("Pa")], 1.0e7,
    'Young\'s modulus E of the grains (and walls) for normal = "hertz" and tangential = "mindlin"; quartz is 7e10, DEM usually softens it to 1e7–1e8 (the time step scales as E^-2/5).',
)
POISSON_RATIO = Parameter(Annotated[float, Field(ge=0.0, lt=0.5)], 0.25, 'Poisson\'s ratio ν, for "hertz" and "mindlin".')
RESTITUTION = Parameter(
    Annotated[float, Field(gt=0.0, le=1.0)], 0.5,
    'Normal restitution coefficient e of every pair, whatever its masses, that damping = "hertz" or "coeff_restitution" gives (speed-independent).',
)
IMPACT_SPEED = Parameter(
    Annotated[Velocity, Field(gt=0, le=100)], 1.0,
    'For normal = "hertz": the fastest closing speed the time step must resolve (the Hertz contact time falls as v^-1/5); '
    'for normal = "hooke_overlap": the closing speed at which a contact reaches largest_overlap.',
)
LARGEST_OVERLAP = Parameter(
    Annotated[float, Field(ge=1.0e-4, le=0.1)], 0.01,
    'For normal = "hooke_overlap": the largest overlap of a contact closing at impact_speed, as a fraction of the grain diameter '
    '(0.5–1 % is usual); k_n follows for the heaviest contact, the largest grain against a fixed one, so no contact overlaps more.',
)
TANGENTIAL_STIFFNESS_RATIO = Parameter(
    Annotated[float, Field(gt=0.0, le=2.0)], 0.25,
    'For normal = "hooke_overlap": k_t / k_n (the paper\'s 0.25; Silbert et al. 2001 use 2/7).',
)
TANGENTIAL_DAMPING_FRACTION = Parameter(
    Annotated[float, Field(ge=0.0, le=1.0)], 0.5,
    'For damping = "coeff_restitution": a pair\'s tangential dashpot η_t as a fraction of its normal one (the paper\'s 0.5; LAMMPS\'s default for gamma_t).',
)
ROLLING_DAMPING = Parameter(
    Annotated[float, Field(ge=0, le=1)], 0.3,
    'For rolling = "epsd": the rolling dashpot\'s fraction η_r of critical damping (Ai et al. 2011 use 0.3).',
)
ROLLING_STIFFNESS_FACTOR = Parameter(
    Annotated[float, Field(gt=0, le=100)], 2.25,
    'For rolling = "epsd": the spring k_r = factor × k_n μ_r² R*² (2.25, Ai et al. 2011; LIGGGHTS epsd).',
)


normal_models: Registry[SubModel] = Registry("normal contact model")
damping_models: Registry[SubModel] = Registry("normal damping model")
tangential_models: Registry[SubModel] = Registry("tangential contact model")


# --- normal ----------------------------------------------------------------------------------


@wp.func
def normal_hooke(delta: f64, p: ContactParameters, r_eff: f64) -> f64:
    """Linear spring: F_n = k_n δ  [N]  (Cundall & Strack 1979)."""
    return p.normal_stiffness * delta


@wp.func
def normal_hertz(delta: f64, p: ContactParameters, r_eff: f64) -> f64:
    """Hertz's elastic spheres: F_n = (4/3) E* √R* δ^{3/2} [N], R* = R_i R_j/(R_i + R_j) and
    E* the effective modulus (Hertz 1882; Johnson 1985, Contact Mechanics, eq. 4.22)."""
    return (f64(4.0) / f64(3.0)) * p.effective_youngs_modulus * wp.sqrt(r_eff) * delta * wp.sqrt(delta)


def _fill_normal_stiffness(p: ContactParameters, law: "ContactLaw") -> None:
    p.normal_stiffness = law.normal_stiffness


def _fill_moduli(p: ContactParameters, law: "ContactLaw") -> None:
    p.effective_youngs_modulus, p.effective_shear_modulus = effective_moduli(law.youngs_modulus, law.poisson_ratio)


def _hooke_duration(law: "ContactLaw", effective_mass: float, effective_radius: float) -> float:
    return contact_duration(law.normal_stiffness, law.models()["damping"].coefficient(law, effective_mass), effective_mass)


def _stiffness_for_overlap(law: "ContactLaw", heaviest_mass: float, largest_diameter: float) -> dict[str, float]:
    """k_n = m (v g(ζ) / (f d))², the spring under which the heaviest contact (mass m, diameter d)
    closing at v = ``impact_speed`` overlaps at most f d (f = ``largest_overlap``), ζ the damping
    ratio of the requested restitution (:func:`~wavebed.physics.collisions.largest_overlap`);
    k_t = ``tangential_stiffness_ratio`` k_n."""
    zeta = restitution_damping_ratio(law.restitution)
    unit_overlap = largest_overlap(1.0, 1.0, zeta, law.impact_speed)  # at k = m = 1
    k_n = heaviest_mass * (unit_overlap / (law.largest_overlap * largest_diameter)) ** 2
    return {"normal_stiffness": k_n, "tangential_stiffness": law.tangential_stiffness_ratio * k_n}


def _hertz_duration(law: "ContactLaw", effective_mass: float, effective_radius: float) -> float:
    """The elastic impact's at ``impact_speed`` (shorter than the damped one)."""
    e_star, _ = effective_moduli(law.youngs_modulus, law.poisson_ratio)
    return hertz_contact_duration(effective_mass, effective_radius, e_star, law.impact_speed)


normal_models.register("hooke")(SubModel(
    normal_hooke, "linear spring F = k_n δ", {"normal_stiffness": NORMAL_STIFFNESS}, _fill_normal_stiffness, duration=_hooke_duration,
))
normal_models.register("hooke_overlap")(SubModel(
    normal_hooke, "linear spring F = k_n δ, k_n from contact.largest_overlap at contact.impact_speed (with damping = coeff_restitution)",
    {"largest_overlap": LARGEST_OVERLAP, "impact_speed": IMPACT_SPEED, "tangential_stiffness_ratio": TANGENTIAL_STIFFNESS_RATIO},
    _fill_normal_stiffness, requires={"damping": ("coeff_restitution",)}, duration=_hooke_duration,
    derive=_stiffness_for_overlap, derives=("normal_stiffness", "tangential_stiffness"),
))
normal_models.register("hertz")(SubModel(
    normal_hertz, "Hertz F = (4/3) E* √R* δ^3/2 (contact.youngs_modulus, poisson_ratio)",
    {"youngs_modulus": YOUNGS_MODULUS, "poisson_ratio": POISSON_RATIO, "impact_speed": IMPACT_SPEED}, _fill_moduli,
    duration=_hertz_duration, speed_dependent=True,
))


# --- damping ---------------------------------------------------------------------------------


@wp.func
def damping_viscous(elastic: f64, delta: f64, closing_speed: f64, p: ContactParameters, r_eff: f64, m_eff: f64) -> f64:
    """Linear dashpot: F_n = k_n δ + η_n v_n  [N]. May turn attractive just before separation,
    which is what gives the textbook restitution e = exp(−πζ/√(1−ζ²))."""
    return elastic + p.normal_damping * closing_speed


@wp.func
def damping_viscous_repulsive(elastic: f64, delta: f64, closing_speed: f64, p: ContactParameters, r_eff: f64, m_eff: f64) -> f64:
    """Linear dashpot clipped at zero, F_n = max(k_n δ + η_n v_n, 0)  [N]: contacts never pull
    (LAMMPS ``limit_damping``)."""
    return wp.max(elastic + p.normal_damping * closing_speed, f64(0.0))


@wp.func
def damping_hertz(elastic: f64, delta: f64, closing_speed: f64, p: ContactParameters, r_eff: f64, m_eff: f64) -> f64:
    """Hertzian dashpot η = α √(m* k_h) δ^{1/4}, k_h = (4/3) E* √R* (Tsuji, Tanaka & Ishida 1992,
    Powder Technol. 71, 239): F_n = F_el + η v_n [N]. The restitution it gives depends on α alone,
    not on the impact speed; α is found from the requested restitution by
    :func:`hertz_damping_for_restitution`."""
    k_h = (f64(4.0) / f64(3.0)) * p.effective_youngs_modulus * wp.sqrt(r_eff)
    return elastic + p.hertz_damping * wp.sqrt(m_eff * k_h) * wp.sqrt(wp.sqrt(delta)) * closing_speed


@wp.func
def damping_coeff_restitution(elastic: f64, delta: f64, closing_speed: f64, p: ContactParameters, r_eff: f64, m_eff: f64) -> f64:
    """Linear dashpot of each pair's own critical damping: F_n = k_n δ + 2ζ √(k_n m*) v_n [N], ζ =
    −ln e / √(π² + ln² e), so that every pair rebounds with the requested e whatever its masses
    (as LAMMPS ``damping coeff_restitution`` with ``hooke``)."""
    return elastic + f64(2.0) * p.normal_damping_ratio * wp.sqrt(p.normal_stiffness * m_eff) * closing_speed


def _fill_normal_damping(p: ContactParameters, law: "ContactLaw") -> None:
    p.normal_damping = law.normal_damping


def _fill_hertz_damping(p: ContactParameters, law: "ContactLaw") -> None:
    p.hertz_damping = hertz_damping_for_restitution(law.restitution)


def _fill_pair_damping(p: ContactParameters, law: "ContactLaw") -> None:
    p.normal_damping_ratio = restitution_damping_ratio(law.restitution)
    p.tangential_damping_fraction = law.tangential_damping_fraction


def _dashpot_restitution(law: "ContactLaw", effective_mass: float) -> float:
    return restitution_coefficient(law.normal_stiffness, law.normal_damping, effective_mass)


def _dashpot_coefficient(law: "ContactLaw", effective_mass: float) -> float:
    return law.normal_damping


def _pair_dashpot_coefficient(law: "ContactLaw", effective_mass: float) -> float:
    return 2.0 * restitution_damping_ratio(law.restitution) * math.sqrt(law.normal_stiffness * effective_mass)


def _requested_restitution(law: "ContactLaw", effective_mass: float) -> float:
    return law.restitution


def _underdamped(law: "ContactLaw", effective_mass: float) -> str | None:
    """A linear dashpot at or above critical damping for the pair never rebounds, and no contact
    time bounds the time step."""
    zeta = damping_ratio(law.normal_stiffness, law.normal_damping, effective_mass)
    if zeta < 1.0:
        return None
    critical = 2.0 * math.sqrt(law.normal_stiffness * effective_mass)
    return (f"contact.normal_damping = {law.normal_damping:g} kg/s with contact.normal_stiffness = {law.normal_stiffness:g} N/m overdamps "
            f"the contact of the lightest grains (damping ratio {zeta:.3g}): they would never rebound, and no contact time would bound dt; "
            f"allowed: below 2 sqrt(k_n m_eff) = {critical:.4g} kg/s")


_DASHPOT = dict(parameters={"normal_damping": NORMAL_DAMPING}, fill=_fill_normal_damping, restitution=_dashpot_restitution, check=_underdamped,
                coefficient=_dashpot_coefficient)
damping_models.register("viscous")(SubModel(damping_viscous, "F = k_n δ + η_n v_n", **_DASHPOT))
damping_models.register("hertz")(SubModel(
    damping_hertz, "Tsuji's η = α √(m* k_h) δ^1/4, α from contact.restitution (with normal = hertz)",
    {"restitution": RESTITUTION}, _fill_hertz_damping, requires={"normal": ("hertz",)}, restitution=_requested_restitution,
))
damping_models.register("coeff_restitution")(SubModel(
    damping_coeff_restitution, "F = k_n δ + 2ζ √(k_n m*) v_n, each pair rebounding with contact.restitution; η_t = contact.tangential_damping_fraction η_n",
    {"restitution": RESTITUTION, "tangential_damping_fraction": TANGENTIAL_DAMPING_FRACTION}, _fill_pair_damping,
    requires={"normal": ("hooke", "hooke_overlap"), "tangential": ("history", "history_rescaled", "frictionless")},
    restitution=_requested_restitution, coefficient=_pair_dashpot_coefficient, derives=("normal_damping", "tangential_damping"),
))
damping_models.register("viscous_repulsive")(SubModel(damping_viscous_repulsive, "F = max(k_n δ + η_n v_n, 0), never attractive", **_DASHPOT))


# --- tangential ------------------------------------------------------------------------------


@wp.func
def coulomb_limit(xi_new: Any, v_t: Any, normal_force: f64, k_t: f64, eta_t: f64, p: ContactParameters):
    """Spring–dashpot force F_t = −k_t ξ − η_t v_t [N], cut to the Coulomb limit μ|F_n|.

    When the contact slides, F_t keeps its direction at length μ|F_n| and the spring is reset
    to ξ = −(F_t + η_t v_t)/k_t, so that it holds exactly the Coulomb force (as LAMMPS
    ``gran/hooke/history``). Returns (F_t on grain i, new ξ).
    """
    force = -k_t * xi_new - eta_t * v_t
    limit = p.friction * wp.abs(normal_force)
    magnitude_squared = wp.dot(force, force)
    # compared squared: the square root is only needed when the contact slides
    if magnitude_squared > limit * limit:
        force = force * (limit / wp.sqrt(magnitude_squared))
        xi_new = -(force + eta_t * v_t) / k_t
    return force, xi_new


@wp.func
def pair_tangential_damping(p: ContactParameters, m_eff: f64) -> f64:
    """η_t [kg/s]: the law's own, or, when the damping follows each pair (``coeff_restitution``,
    ζ > 0), a fraction of the pair's normal dashpot 2ζ √(k_n m*)."""
    eta_t = p.tangential_damping
    if p.normal_damping_ratio > f64(0.0):
        eta_t = p.tangential_damping_fraction * f64(2.0) * p.normal_damping_ratio * wp.sqrt(p.normal_stiffness * m_eff)
    return eta_t


@wp.func
def tangential_history(xi: Any, v_t: Any, n: Any, normal_force: f64, delta: f64, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
    """Cundall–Strack spring–dashpot with Coulomb friction (Cundall & Strack 1979), as LAMMPS
    ``gran/hooke/history``: the spring ξ is projected onto the current tangent plane and
    stretched by the slip, ξ ← ξ − (ξ·n) n + v_t Δt, then :func:`coulomb_limit`. The projection
    shortens ξ by a factor cos θ per step of contact rotation θ, an O(θ²) loss; in the quasi-2D
    slice, where ξ turns with the tangent, that is the only difference from an exact rotation."""
    return coulomb_limit(xi - wp.dot(xi, n) * n + v_t * dt, v_t, normal_force, p.tangential_stiffness, pair_tangential_damping(p, m_eff), p)


@wp.func
def tangential_history_rescaled(xi: Any, v_t: Any, n: Any, normal_force: f64, delta: f64, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
    """As ``history``, but the projected spring is rescaled to its former length, so that a
    rotating contact keeps its stored force (Luding 2008, Granular Matter 10, 235)."""
    xi_plane = xi - wp.dot(xi, n) * n
    plane_squared = wp.dot(xi_plane, xi_plane)
    if plane_squared > f64(0.0):
        xi_plane = xi_plane * wp.sqrt(wp.dot(xi, xi) / plane_squared)
    return coulomb_limit(xi_plane + v_t * dt, v_t, normal_force, p.tangential_stiffness, pair_tangential_damping(p, m_eff), p)


@wp.func
def tangential_mindlin(xi: Any, v_t: Any, n: Any, normal_force: f64, delta: f64, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
    """Mindlin's no-slip tangential stiffness k_t = 8 G* √(R* δ) (Mindlin 1949; Johnson 1985,
    eq. 7.33; as LAMMPS ``tangential mindlin``) on the Cundall–Strack history spring, with the
    dashpot η_t = α √(m* k_t) of the same α as the normal one, cut to μ|F_n|."""
    k_t = f64(8.0) * p.effective_shear_modulus * wp.sqrt(r_eff * delta)
    eta_t = p.hertz_damping * wp.sqrt(m_eff * k_t)
    return coulomb_limit(xi - wp.dot(xi, n) * n + v_t * dt, v_t, normal_force, k_t, eta_t, p)


@wp.func
def tangential_frictionless(xi: Any, v_t: Any, n: Any, normal_force: f64, delta: f64, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
    """No tangential force and no history: smooth spheres."""
    return type(v_t)(f64(0.0)), type(xi)(f64(0.0))


def _fill_tangential_spring(p: ContactParameters, law: "ContactLaw") -> None:
    p.tangential_stiffness = law.tangential_stiffness
    p.tangential_damping = law.tangential_damping


_SPRING = dict(parameters={"tangential_stiffness": TANGENTIAL_STIFFNESS, "tangential_damping": TANGENTIAL_DAMPING}, fill=_fill_tangential_spring)
tangential_models.register("history")(
    SubModel(tangential_history, "Cundall–Strack spring–dashpot with Coulomb limit μ|F_n|, spring projected", **_SPRING)
)
tangential_models.register("history_rescaled")(
    SubModel(tangential_history_rescaled, "as history, spring rescaled to keep its length", **_SPRING)
)
tangential_models.register("mindlin")(SubModel(
    tangential_mindlin, "Mindlin k_t = 8 G* √(R* δ) with history and Coulomb limit (contact.poisson_ratio)",
    {"youngs_modulus": YOUNGS_MODULUS, "poisson_ratio": POISSON_RATIO}, _fill_moduli,
))
tangential_models.register("frictionless")(SubModel(tangential_frictionless, "F_t = 0"))


# --- rolling resistance ------------------------------------------------------------------------
#
# A rolling model is a factory of the motion's spin length |s| (a scalar spin in the x–z plane, a
# 3-vector in space): rolling(w_rel, spring, normal_force, normal_stiffness, r_eff, inertia_eff, p,
# dt) -> (torque on i, new spring), w_rel = ω_i − ω_j, k_n the normal spring's secant F_el/δ.


def rolling_constant(spin_length):
    @wp.func
    def rolling(w_rel: Any, spring: Any, normal_force: f64, normal_stiffness: f64, r_eff: f64, inertia_eff: f64,
                p: ContactParameters, dt: f64):
        """Constant torque (Ai, Chen, Rotter & Ooi 2011, Powder Technol. 206, 269, model A):
        M_r = −μ_r R* |F_n| ω̂_rel on i [N m], at most I* |ω_rel|/Δt, what stops the relative
        rotation in one step, so that a grain at rest does not chatter. No spring."""
        magnitude = spin_length(w_rel)
        torque = w_rel * f64(0.0)
        if magnitude > f64(0.0):
            limit = wp.min(p.rolling_friction * r_eff * wp.abs(normal_force), inertia_eff * magnitude / dt)
            torque = w_rel * (-limit / magnitude)
        return torque, spring

    return rolling


def rolling_elastic_plastic(spin_length):
    @wp.func
    def rolling(w_rel: Any, spring: Any, normal_force: f64, normal_stiffness: f64, r_eff: f64, inertia_eff: f64,
                p: ContactParameters, dt: f64):
        """Elastic–plastic spring–dashpot (Ai et al. 2011, model C, eqs. 13–20, after Iwashita & Oda
        1998; LIGGGHTS ``epsd``): a spring M_k ← M_k − k_r ω_rel Δt with k_r = 2.25 k_n μ_r² R*²
        (the factor is ``rolling_stiffness_factor``), cut to the full mobilisation torque
        M_m = μ_r R* |F_n|, plus a dashpot −η_r 2√(I* k_r) ω_rel while the spring holds (none once
        it is fully mobilised, as model C with f = 0) [N m]. A grain at rest under a torque below
        M_m turns by M/k_r and stays."""
        k_r = p.rolling_stiffness_factor * normal_stiffness * p.rolling_friction * p.rolling_friction * r_eff * r_eff
        spring = spring - k_r * dt * w_rel
        limit = p.rolling_friction * r_eff * wp.abs(normal_force)
        magnitude = spin_length(spring)
        torque = spring
        if magnitude > limit:
            spring = spring * (limit / magnitude)
            torque = spring
        else:
            torque = spring - (p.rolling_damping * f64(2.0) * wp.sqrt(inertia_eff * k_r)) * w_rel
        return torque, spring

    return rolling


def _fill_rolling_spring(p: ContactParameters, law: "ContactLaw") -> None:
    p.rolling_stiffness_factor = law.rolling_stiffness_factor
    p.rolling_damping = law.rolling_damping


rolling_models: Registry[SubModel] = Registry("rolling resistance model")
rolling_models.register("constant")(SubModel(rolling_constant, "constant torque μ_r R* |F_n| against the relative rotation (Ai et al. 2011, model A)"))
rolling_models.register("epsd")(SubModel(
    rolling_elastic_plastic, "elastic–plastic spring–dashpot k_r = 2.25 k_n μ_r² R*², cut to μ_r R* |F_n| (Ai et al. 2011, model C)",
    {"rolling_damping": ROLLING_DAMPING, "rolling_stiffness_factor": ROLLING_STIFFNESS_FACTOR}, _fill_rolling_spring, history=True,
))

SLOTS = {"normal": normal_models, "damping": damping_models, "tangential": tangential_models, "rolling": rolling_models}
"""The four sub-models of a contact law, by the ``[contact]`` key that names each."""


def incompatibility(normal: str, damping: str, tangential: str) -> str | None:
    """Why three sub-models do not make a law, or None: what one of them ``requires`` of another
    (the Hertzian dashpot's restitution holds for Hertz's spring only)."""
    chosen = {"normal": normal, "damping": damping, "tangential": tangential}
    for slot, name in chosen.items():
        for other, needed in SLOTS[slot][name].requires.items():
            if chosen[other] not in needed:
                return f"{slot} {name!r} needs {other} {' or '.join(repr(n) for n in needed)} (not {chosen[other]!r})"
    return None


def parameters_of_every_model() -> dict[str, Parameter]:
    """Every constant some registered sub-model reads, by key (a key two models share is declared once)."""
    declared: dict[str, Parameter] = {}
    for registry in SLOTS.values():
        for name in registry.names():
            for key, parameter in registry[name].parameters.items():
                if declared.setdefault(key, parameter) is not parameter:
                    raise RuntimeError(f"contact key {key!r} is declared twice, differently ({registry.kind} {name!r})")
    return declared


def contact_laws() -> list[tuple[str, str, str]]:
    """Every (normal, damping, tangential) the registries compose into a valid law."""
    combinations = itertools.product(normal_models.names(), damping_models.names(), tangential_models.names())
    return [c for c in combinations if incompatibility(*c) is None]


def make_contact_law(normal: str, damping: str, tangential: str):
    """Compose three registered sub-models into one contact ``wp.func``.

    ``contact(delta, n, v, xi, p, r_eff, m_eff, dt) -> (force on i, new ξ)``, generic in the
    vector type; R* and m* are the pair's effective radius and mass (a wall: the grain's).
    """
    normal_fn = normal_models[normal].function
    damping_fn = damping_models[damping].function
    tangential_fn = tangential_models[tangential].function

    @wp.func
    def contact(delta: f64, n: Any, v: Any, xi: Any, p: ContactParameters, r_eff: f64, m_eff: f64, dt: f64):
        closing_speed = wp.dot(v, n)
        elastic = wp.static(normal_fn)(delta, p, r_eff)
        normal_force = wp.static(damping_fn)(elastic, delta, closing_speed, p, r_eff, m_eff)
        v_t = v - closing_speed * n
        tangential_force, xi_new = wp.static(tangential_fn)(xi, v_t, n, normal_force, delta, p, r_eff, m_eff, dt)
        return -normal_force * n + tangential_force, xi_new

    return contact


LAW_KEYS = {"friction": math.tan(math.radians(30.0)), "rolling_friction": 0.0}
"""The constants of the law itself, read whatever its sub-models: Coulomb's μ (the paper's
tan 30°) and the rolling resistance μ_r (0: none)."""


class ContactLaw:
    """A contact law: its four sub-models by name (:data:`SLOTS`) and the constants they read (SI).

    ``ContactLaw(k_n, k_t, η_n, η_t, μ)`` is the paper's linear spring–dashpot; any other constant
    is given by its ``[contact]`` key (``youngs_modulus=1e7``). A constant not given takes its
    declared default; a name no sub-model declares is an error.

    A sub-model that derives constants from the grains (``hooke_overlap``'s stiffness) needs
    ``heaviest = (m, d)``: the mass [kg] and diameter [m] of the largest mobile grain; until it is
    given the law can say what it reads but not act."""

    LINEAR = ("normal_stiffness", "tangential_stiffness", "normal_damping", "tangential_damping", "friction")

    def __init__(self, *linear: float, normal: str = "hooke", damping: str = "viscous", tangential: str = "history",
                 rolling: str = "constant", heaviest: tuple[float, float] | None = None, **constants: float):
        if len(linear) > len(self.LINEAR):
            raise TypeError(f"ContactLaw takes at most {len(self.LINEAR)} positional constants ({', '.join(self.LINEAR)})")
        given = dict(zip(self.LINEAR, linear))
        twice = set(given) & set(constants)
        if twice:
            raise TypeError(f"ContactLaw got {', '.join(sorted(twice))} twice")
        given.update(constants)
        declared = parameters_of_every_model()
        unknown = set(given) - set(declared) - set(LAW_KEYS)
        if unknown:
            raise TypeError(f"unknown contact constant {', '.join(sorted(unknown))}; known: {', '.join(sorted(set(declared) | set(LAW_KEYS)))}")
        clash = [key for key in declared if hasattr(ContactLaw, key)]
        if clash:
            raise RuntimeError(f"contact constants {clash} are named like ContactLaw's methods")
        names = {"normal": normal, "damping": damping, "tangential": tangential, "rolling": rolling}
        for slot, name in names.items():
            SLOTS[slot][name]  # an unknown name fails here, listing the known ones
        problem = incompatibility(normal, damping, tangential)
        if problem:
            raise ValueError(problem)
        values = {**LAW_KEYS, **{key: p.default for key, p in declared.items()}, **given}
        object.__setattr__(self, "_names", names)
        object.__setattr__(self, "_values", {key: float(value) for key, value in values.items()})
        derivations = [model.derive for model in self.models().values() if model.derive is not None]
        object.__setattr__(self, "_heaviest", heaviest)
        object.__setattr__(self, "_from_grains", [])
        for derive in derivations if heaviest is not None else ():
            values = derive(self, *heaviest)
            self._values.update(values)
            self._from_grains.extend(values)

    @classmethod
    def of(cls, section, heaviest: tuple[float, float] | None = None) -> "ContactLaw":
        """The law of a ``[contact]`` section (anything with the sub-model names and constants as
        attributes), for grains whose heaviest is ``heaviest`` = (mass, diameter) where the law
        derives constants from them."""
        declared = set(parameters_of_every_model()) | set(LAW_KEYS)
        return cls(**{slot: getattr(section, slot) for slot in SLOTS}, heaviest=heaviest, **{key: getattr(section, key) for key in declared})

    @property
    def derived(self) -> list[str]:
        """The constants the sub-models set from the others (and the grains): not the user's."""
        return [key for model in self.models().values() for key in model.derives]

    @property
    def from_grains(self) -> dict[str, float]:
        """The constants derived from the grains (``heaviest``), by key: {} for a law of absolute constants."""
        return {key: self._values[key] for key in self._from_grains}

    def _ready(self) -> None:
        if self._heaviest is None and any(model.derive is not None for model in self.models().values()):
            raise RuntimeError(f"the contact law {self!r} derives its constants from the grains: build it with heaviest = (mass, diameter)")

    def __getattr__(self, name: str):
        names, values = self.__dict__.get("_names", {}), self.__dict__.get("_values", {})
        if name in names:
            return names[name]
        if name in values:
            return values[name]
        raise AttributeError(name)

    def __setattr__(self, name: str, value) -> None:
        raise AttributeError("a ContactLaw is immutable; use replace()")

    def replace(self, **changes) -> "ContactLaw":
        """The same law with some sub-models or constants changed (the derived ones derived again)."""
        names = {slot: changes.pop(slot, name) for slot, name in self._names.items()}
        heaviest = changes.pop("heaviest", self._heaviest)
        return ContactLaw(**names, heaviest=heaviest, **{**self._values, **changes})

    def _key(self) -> tuple:
        return tuple(self._names.values()), tuple(sorted(self._values.items()))

    def __eq__(self, other) -> bool:
        return isinstance(other, ContactLaw) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        reads = ", ".join(f"{key}={self._values[key]:g}" for key in self.reads())
        derived = "".join(f", {key} -> {value:g}" for key, value in self.from_grains.items())
        return f"ContactLaw({', '.join(f'{slot}={name!r}' for slot, name in self._names.items())}, {reads}{derived})"

    def models(self) -> dict[str, SubModel]:
        return {slot: SLOTS[slot][name] for slot, name in self._names.items()}

    def reads(self) -> list[str]:
        """The constants this law reads: the law's own and its sub-models' (the rolling model's only
        with rolling resistance)."""
        keys = list(LAW_KEYS)
        for slot, model in self.models().items():
            if slot != "rolling" or self.rolling_friction > 0.0:
                keys += [key for key in model.parameters if key not in keys]
        derived = self.derived
        return [key for key in keys if key not in derived]

    @property
    def rolling_spring(self) -> bool:
        """Whether contacts keep a rolling spring (the elastic–plastic rolling model)."""
        return self.models()["rolling"].history

    def parameters(self) -> ContactParameters:
        """The kernel's constants, each sub-model filling its own."""
        self._ready()
        p = ContactParameters()
        p.friction = self.friction
        p.rolling_friction = self.rolling_friction
        for model in self.models().values():
            if model.fill is not None:
                model.fill(p, self)
        return p

    def duration(self, effective_mass: float, effective_radius: float) -> float:
        """The contact time of a head-on impact [s], as the normal sub-model gives it."""
        self._ready()
        return self.models()["normal"].duration(self, effective_mass, effective_radius)

    def normal_restitution(self, effective_mass: float) -> float:
        """The normal restitution coefficient of a pair of effective mass m* [kg], as the damping sub-model gives it."""
        self._ready()
        return self.models()["damping"].restitution(self, effective_mass)

    def problem(self, lightest_pair_mass: float) -> str | None:
        """What is wrong with the constants for the lightest pair of grains, or None."""
        self._ready()
        check = self.models()["damping"].check
        return check(self, lightest_pair_mass) if check is not None else None
