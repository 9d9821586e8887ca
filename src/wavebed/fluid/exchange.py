"""The grain–fluid exchange: one kernel for every fluid discretisation (MODEL.md §3–§4).

After each fluid step, every grain i samples the fluid where it is: the porosity ε, the fluid
velocity u_f and the pressure force F_p (−V_p ∇p' and the free stream's drive; the water column
adds the shear lift and the added mass's fluid part). From them, the same for all:

    β = β(ε, |u_f − u_p|, d, ρ_f, μ)          (the registered drag law, physics/drag.py)
    c_i = β V_p / (1 − ε)                      [kg/s], V_p = (4/3) π r³

and the grain's body forces until the next fluid step, c_i (u_f − u_p) + F_p
(``dem.kernels.set_body_force``, the drag implicit in the grain's own current velocity). The
grain then gives c_i and c_i u_p back to the fluid with the weights that made u_f, so that the
momentum the grains receive is what the fluid gives up.

What differs between discretisations is only where a grain reads and where it gives back: a
:class:`Sampling` names a ``wp.struct`` of what the fluid lends the exchange (its ``view``) and
three ``wp.func``:

* ``instant(view)``: what every grain shares at this time (the wave, the free stream's drive),
  evaluated once per thread;
* ``sees(view, instant, g, x, v, r, V) -> (ε, u_f, F_p, where)``: what grain g sees, and
  ``where`` (a struct of the discretisation's own) it read it;
* ``gives(view, where, g, c, v, u_f)``: its drag back onto the fluid.

A drag law that needs one more input changes this file and the law's (physics/drag.py).
"""

import functools
import math
from dataclasses import dataclass

import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS, BodyForces, set_body_force
from wavebed.physics.drag import drag_laws
from wavebed.registry import Registry

f64 = wp.float64
vec3 = wp.vec3d

FOUR_THIRDS_PI = 4.0 * math.pi / 3.0
"""In a kernel as f64(FOUR_THIRDS_PI): Warp evaluates a literal expression such as
f64(4.0 * math.pi / 3.0) in float32, a relative error of 3e-8; a name keeps the double."""

POROSITY_BELOW_ONE = 1.0e-9
"""ε is taken at most 1 − this in β/(1 − ε): a grain alone in clear water has a finite c."""


@wp.struct
class Exchanged:
    """What the exchange writes for every grain: read by the force kernel (through ``bodies``) and
    by the output."""

    drag_coefficient: wp.array(dtype=f64)  # c_i [kg/s]
    fluid_velocity: wp.array(dtype=vec3)  # u_f at the grain [m/s]
    pressure_force: wp.array(dtype=vec3)  # F_p [N]
    bodies: BodyForces


@wp.func
def sphere_volume(r: f64) -> f64:
    """V_p = (4/3) π r³ [m³]."""
    return f64(FOUR_THIRDS_PI) * r * r * r


@dataclass(frozen=True)
class Sampling:
    """How one discretisation lends itself to the exchange (see the module's docstring)."""

    name: str
    view: type
    instant: wp.Function
    sees: wp.Function
    gives: wp.Function


# no ``from __future__ import annotations`` here: the kernel's ``view`` is annotated with the
# sampling's struct, which Warp must see as a type, not as a string naming a local


def make_exchange_kernel(drag_law, sampling: Sampling):
    """The exchange kernel of a drag law (a registered ``wp.func``) on a discretisation."""
    view_type = sampling.view

    @wp.kernel(module="unique", module_options=MODULE_OPTIONS)
    def exchange(
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        radius: wp.array(dtype=f64),
        view: view_type,
        density: f64,
        dynamic_viscosity: f64,
        exchanged: Exchanged,
        per_thread: wp.int32,
    ):
        now = wp.static(sampling.instant)(view)
        first = wp.tid() * per_thread
        for g in range(first, wp.min(first + per_thread, x.shape[0])):
            r = radius[g]
            volume = sphere_volume(r)
            vg = v[g]
            eps, fluid, pressure, where = wp.static(sampling.sees)(view, now, g, x[g], vg, r, volume)
            eps = wp.min(eps, f64(1.0) - f64(POROSITY_BELOW_ONE))
            beta = wp.static(drag_law)(eps, wp.length(fluid - vg), f64(2.0) * r, density, dynamic_viscosity)
            c = beta * volume / (f64(1.0) - eps)
            exchanged.drag_coefficient[g] = c
            exchanged.fluid_velocity[g] = fluid
            exchanged.pressure_force[g] = pressure
            set_body_force(exchanged.bodies, g, pressure, c, fluid)
            wp.static(sampling.gives)(view, where, g, c, vg, fluid)

    return exchange


samplings: Registry[Sampling] = Registry("fluid sampling")
"""Each discretisation's sampling, registered by its kernel module under the discretisation's name."""


@functools.cache
def exchange_kernel(drag: str, sampling: Sampling):
    """The compiled exchange of a registered drag law on a discretisation (one per pair)."""
    return make_exchange_kernel(drag_laws[drag], sampling)


def exchanged(granular) -> Exchanged:
    """The grain model's arrays the exchange writes."""
    out = Exchanged()
    out.drag_coefficient = granular.drag_coefficient
    out.fluid_velocity = granular.fluid_velocity
    out.pressure_force = granular.external_force
    out.bodies = granular.body_forces
    return out
