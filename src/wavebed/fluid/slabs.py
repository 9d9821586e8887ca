"""The geometry the water column and the extended grid share, and their one porosity deposit.

Both discretise z into the same stretched slabs (faces z_0 = 0 < … < z_nz) and x–y into
nx × ny columns, periodic (the water column is the case nx = ny = 1). A grain's volume goes into
every slab it crosses by the exact sphere–slab volume, and among the columns around it linearly in
x and y (cloud-in-cell), so that ε conserves the grains' volume to round-off."""

from __future__ import annotations

import math

import warp as wp

from wavebed.dem.kernels import MODULE_OPTIONS
from wavebed.fluid.exact_sums import add_exactly

f64 = wp.float64
vec3 = wp.vec3d

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class GridShape:
    nx: wp.int32
    ny: wp.int32
    nz: wp.int32
    dx: f64
    dy: f64
    delay: f64  # T/L [s/m]: a progressive wave reaches x this much later per metre (0 in a tunnel)


@wp.func
def wrap(i: wp.int32, n: wp.int32) -> wp.int32:
    return (i % n + n) % n


@wp.func
def horizontal_weights(position: f64, spacing: f64, n: wp.int32) -> wp.vec3d:
    """(lower node, upper node, weight of the upper) of linear weights between the cell centres
    around a coordinate, periodic; a single cell takes it whole."""
    if n == 1:
        return wp.vec3d(f64(0.0), f64(0.0), f64(0.0))
    s = position / spacing - f64(0.5)
    lo = wp.floor(s)
    return wp.vec3d(f64(float(wrap(int(lo), n))), f64(float(wrap(int(lo) + 1, n))), s - lo)


@wp.func
def locate(z_face: wp.array(dtype=f64), nz: wp.int32, z: f64) -> wp.int32:
    """The cell k with z_face[k] ≤ z < z_face[k+1], clamped to 0..nz−1: first the guess of
    cells as tall as the lowest (where the faces are uniform, as they are through a bed, it is
    the cell, checked against the faces: the same k), else bisection. The exchange with the lift
    on locates a grain three times a fluid step, the deposit once; on Frey's flume's 88 faces,
    heights through the bed take 6.6 ns each this way against 37 ns by bisection (this machine)."""
    cells = (z - z_face[0]) / (z_face[1] - z_face[0])
    # compared before it is converted: a height far off (or NaN) never becomes an int
    if cells >= f64(0.0) and cells < f64(float(nz)):
        guess = int(cells)
        if z_face[guess] <= z and z < z_face[guess + 1]:
            return guess
    lo = int(0)
    hi = nz
    while hi - lo > 1:
        mid = (lo + hi) / 2
        if z_face[mid] <= z:
            lo = mid
        else:
            hi = mid
    return lo


@wp.func
def volume_below(h: f64, r: f64) -> f64:
    """Volume [m³] of a sphere of radius r below the plane h above its centre (h clamped to ±r)."""
    s = wp.clamp(h, -r, r)
    return f64(math.pi) * (r * r * (s + r) - (s * s * s + r * r * r) / f64(3.0))


DEPOSIT_MOBILE, DEPOSIT_FIXED = 1, 2

MOMENTUM_ALL, MOMENTUM_VERTICAL = 0, 1
"""Which components of V u_p a deposit sums: the grid's solid flux needs all three; the water
column reads only w̄_p, and summing the vertical alone saves a third of its deposit."""


@wp.kernel
def deposit_solid(
    x: wp.array(dtype=vec3),
    v: wp.array(dtype=vec3),
    radius: wp.array(dtype=f64),
    fixed: wp.array(dtype=wp.int32),
    z_face: wp.array(dtype=f64),
    shape: GridShape,
    which: wp.int32,
    momentum: wp.int32,
    per_thread: wp.int32,
    solid: wp.array2d(dtype=wp.int64),
    solid_momentum: wp.array2d(dtype=wp.int64),
):
    """Each grain's volume V and V u_p: the exact sphere–slab volume of each cell it crosses in z,
    shared among the four columns around it linearly in x and y; the mobile grains (every fluid
    step) or the fixed ones (once: they never move); all of V u_p or its vertical component alone
    (``momentum``: ``MOMENTUM_ALL`` or ``MOMENTUM_VERTICAL``). Summed exactly (``exact_sums``: cell c of
    column col in row col nz + k, and V u_p's components in rows 3 row + 0, 1, 2), so that the
    cells do not depend on the grains' order, their ranks or GPU atomics."""
    nz = shape.nz
    first = wp.tid() * per_thread
    for g in range(first, wp.min(first + per_thread, x.shape[0])):
        if (which == DEPOSIT_MOBILE and fixed[g] != 0) or (which == DEPOSIT_FIXED and fixed[g] == 0):
            continue
        p = x[g]
        r = radius[g]
        hx = horizontal_weights(p[0], shape.dx, shape.nx)
        hy = horizontal_weights(p[1], shape.dy, shape.ny)
        k = locate(z_face, nz, p[2] - r)
        below = volume_below(z_face[k] - p[2], r)
        while k < nz and z_face[k] < p[2] + r:
            above = volume_below(z_face[k + 1] - p[2], r)
            m = above - below
            if m > f64(0.0):
                for corner in range(4):
                    a = corner % 2
                    b = corner / 2
                    i = int(hx[a])
                    j = int(hy[b])
                    weight = wp.where(a == 1, hx[2], f64(1.0) - hx[2]) * wp.where(b == 1, hy[2], f64(1.0) - hy[2])
                    if weight > f64(0.0):
                        row = (i + shape.nx * j) * nz + k
                        add_exactly(solid, row, weight * m)
                        carried = weight * m * v[g]
                        if momentum == MOMENTUM_ALL:
                            add_exactly(solid_momentum, 3 * row, carried[0])
                            add_exactly(solid_momentum, 3 * row + 1, carried[1])
                        add_exactly(solid_momentum, 3 * row + 2, carried[2])
            below = above
            k += 1
