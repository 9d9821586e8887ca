"""How grains move: in the x–z plane (the paper's quasi-2D bed) or freely in space.

The state is stored in 3-vectors whatever the motion (so output, the fluid and checkpoints have
one layout). A *motion* tells the kernels which local vector type to compute with and how to
convert between it and the stored 3-vectors:

* ``plane``: spheres whose centres stay in the plane y = 0 and which spin about the y axis only.
  Positions, velocities and forces are 2-vectors (x, z), the angular velocity and the torque the
  scalars ω_y and τ_y. Nothing is lost: for a planar state every y component of a force and every
  x, z component of a torque is exactly zero, and the plane kernels give the same numbers as the
  space ones to the last bit (tested); a step costs 0.75–0.9 of the space one (measured on the
  paper's bed and on 20,000 grains).
* ``space``: general 3-vectors, for out-of-plane motion.

A motion is a set of small Warp functions, registered under its name; the kernels in
:mod:`wavebed.dem.kernels` are written once against these functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from wavebed.registry import Registry

f64 = wp.float64
vec2 = wp.vec2d
vec3 = wp.vec3d


@dataclass(frozen=True)
class Motion:
    """The local types of one kind of motion and the conversions to the stored 3-vectors.

    ``local(a)``: stored 3-vector → local vector; ``stored(a)``: back. ``local_spin(ω)`` and
    ``stored_spin(s)``: the same for angular velocity and torque. ``spin_cross(s, n)`` = s × n,
    ``moment(n, f)`` = n × f, in local types. ``zero_vector()``/``zero_spin()``: local zeros.
    ``spin_length(s)``: |s|.
    ``leaves(vectors, spins)``: whether any of the host (N, 3) arrays of translational quantities
    (positions, velocities, forces, gravity, wall normals) or of spins would leave the motion;
    ``requirement`` says in words what the motion needs.
    """

    description: str
    local: object
    stored: object
    local_spin: object
    stored_spin: object
    spin_cross: object
    moment: object
    zero_vector: object
    zero_spin: object
    leaves: object
    requirement: str
    spin_length: object


motions: Registry[Motion] = Registry("grain motion")


# --- in the x–z plane --------------------------------------------------------------------------


@wp.func
def plane_local(a: vec3) -> vec2:
    return vec2(a[0], a[2])


@wp.func
def plane_stored(a: vec2) -> vec3:
    return vec3(a[0], f64(0.0), a[1])


@wp.func
def plane_local_spin(w: vec3) -> f64:
    return w[1]


@wp.func
def plane_stored_spin(s: f64) -> vec3:
    return vec3(f64(0.0), s, f64(0.0))


@wp.func
def plane_spin_cross(s: f64, n: vec2) -> vec2:
    """(0, s, 0) × (n_x, 0, n_z) = (s n_z, 0, −s n_x)."""
    return vec2(s * n[1], -s * n[0])


@wp.func
def plane_moment(n: vec2, f: vec2) -> f64:
    """y component of (n_x, 0, n_z) × (f_x, 0, f_z) = n_z f_x − n_x f_z."""
    return n[1] * f[0] - n[0] * f[1]


@wp.func
def plane_zero_vector() -> vec2:
    return vec2(f64(0.0))


@wp.func
def plane_zero_spin() -> f64:
    return f64(0.0)


@wp.func
def plane_spin_length(s: f64) -> f64:
    return wp.abs(s)


def plane_leaves(vectors, spins) -> bool:
    return any(np.asarray(v).reshape(-1, 3)[:, 1].any() for v in vectors) or any(
        np.asarray(w).reshape(-1, 3)[:, [0, 2]].any() for w in spins
    )


motions.register("plane")(
    Motion(
        "spheres in the x–z plane spinning about y (2-vector positions, scalar spin)",
        plane_local, plane_stored, plane_local_spin, plane_stored_spin,
        plane_spin_cross, plane_moment, plane_zero_vector, plane_zero_spin, plane_leaves,
        "every vector (positions, velocities, forces, gravity, wall normals) in the x–z plane, y = 0, "
        "with no part along y, and each grain's spin about y only",
        plane_spin_length,
    )
)


# --- in space ----------------------------------------------------------------------------------


@wp.func
def space_identity(a: vec3) -> vec3:
    return a


@wp.func
def space_cross(a: vec3, b: vec3) -> vec3:
    return wp.cross(a, b)


@wp.func
def space_zero() -> vec3:
    return vec3(f64(0.0))


@wp.func
def space_length(a: vec3) -> f64:
    return wp.length(a)


def space_leaves(vectors, spins) -> bool:
    return False


motions.register("space")(
    Motion(
        "spheres moving and spinning freely in 3D (3-vectors throughout)",
        space_identity, space_identity, space_identity, space_identity,
        space_cross, space_cross, space_zero, space_zero, space_leaves, "nothing", space_length,
    )
)
