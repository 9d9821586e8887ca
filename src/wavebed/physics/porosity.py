"""Porosity schemes: how much of one grain lies in one fluid cell.

A scheme is a Warp function ``measure(a0, a1, b0, b1, bottom, R, width) -> m``: the solid measure
of a grain of radius R centred at the origin inside the cell [a0, a1] × [b0, b1] (coordinates
relative to the grain centre; ``bottom`` is the domain floor z = 0 in the same frame, below which
nothing is solid). Its cell measure ``cell_measure(Δx, Δz, t)`` turns the sum over grains into
ε = 1 − Σ m / cell measure; ``reach(R, width)`` bounds the cells a grain can touch. Every scheme
gives the same cell-averaged grain velocity ū_p = Σ m u_p / Σ m.

* ``area`` — the paper's: the area fraction of the grains' discs in the x–z plane (a dense
  hexagonal layer has ε = 1 − π/(2√3) ≈ 0.093).
* ``sphere_in_slab`` — the spheres' volume fraction in a slab of thickness t = d (cell volume
  Δx Δz d), which gives a dense layer ε ≈ 0.4 as in real sand (MODEL.md §4).
* ``smoothed`` — the grain's volume spread over a cosine kernel of half-width ``width`` in x and z
  (cell volume Δx Δz d): ε varies smoothly as a grain crosses cell faces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import warp as wp

from wavebed.registry import Registry

f64 = wp.float64

# π/4 and 2π in double precision: inside a kernel, f64(0.25 * math.pi) would evaluate the product in
# float32 (Warp types a literal expression as float32), a name keeps the Python double
QUARTER_PI = 0.25 * math.pi
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class PorosityScheme:
    measure: wp.Function
    volumetric: bool  # cell measure Δx Δz t (True) or Δx Δz (False)
    smoothing: bool  # reach includes the smoothing width
    description: str
    slab_factor: float = 1.0
    """Fluid volume of a cell is Δx Δz × slab_factor × t: the slab in which the grains' volume
    fraction equals this scheme's solid fraction (2/3 for the area of discs of spheres), so that
    the drag per unit fluid volume is β(u_f − ū_p) and Ergun's law holds for every scheme."""

    def cell_measure(self, dx: float, dz: float, slab: float) -> float:
        return dx * dz * slab if self.volumetric else dx * dz

    def reach(self, radius: float, width: float) -> float:
        return radius + width if self.smoothing else radius


porosity_schemes: Registry[PorosityScheme] = Registry("porosity scheme")


@wp.func
def _half_chord_integral(x: f64, r: f64) -> f64:
    """∫₀ˣ √(r² − s²) ds, x clamped to [−r, r]."""
    if wp.abs(x) >= r:
        return wp.sign(x) * f64(QUARTER_PI) * r * r
    return f64(0.5) * (x * wp.sqrt(r * r - x * x) + r * r * wp.asin(x / r))


@wp.func
def _disc_below_left(x: f64, z: f64, r: f64) -> f64:
    """Area of the disc of radius r at the origin with X < x and Z < z (exact)."""
    if z <= -r or x <= -r:
        return f64(0.0)
    if x >= r:
        return _disc_strip(r, -r, z)
    if z >= r:
        return _disc_strip(r, -r, x)
    zc = wp.min(z, r)
    a = wp.sqrt(wp.max(r * r - zc * zc, f64(0.0)))  # the chord at height zc spans |X| ≤ a
    xc = wp.min(x, r)
    inner = wp.clamp(xc, -a, a)
    # for |X| ≤ a the column is cut at zc; outside it the disc column is whole (z > 0) or absent
    area = zc * (inner + a) + _half_chord_integral(inner, r) - _half_chord_integral(-a, r)
    if zc > f64(0.0):
        area += f64(2.0) * (_half_chord_integral(wp.min(xc, -a), r) - _half_chord_integral(-r, r))
        if xc > a:
            area += f64(2.0) * (_half_chord_integral(xc, r) - _half_chord_integral(a, r))
    return area


@wp.func
def area_measure(a0: f64, a1: f64, b0: f64, b1: f64, bottom: f64, r: f64, width: f64) -> f64:
    """Disc area in the rectangle [m²]."""
    b0 = wp.max(b0, bottom)
    if a1 <= a0 or b1 <= b0:
        return f64(0.0)
    # most cells hold a grain whole or cut it by one line: those need no corner, or one strip
    whole_x = a0 <= -r and a1 >= r
    whole_z = b0 <= -r and b1 >= r
    if whole_x and whole_z:
        return f64(math.pi) * r * r
    if whole_x:
        return _disc_strip(r, b0, b1)
    if whole_z:
        return _disc_strip(r, a0, a1)
    return (
        _disc_below_left(a1, b1, r) - _disc_below_left(a0, b1, r)
        - _disc_below_left(a1, b0, r) + _disc_below_left(a0, b0, r)
    )


@wp.func
def _disc_strip(r: f64, a0: f64, a1: f64) -> f64:
    """Area of the disc of radius r with a0 < X < a1 (its Y extent complete)."""
    if r <= f64(0.0):
        return f64(0.0)
    return f64(2.0) * (_half_chord_integral(wp.clamp(a1, -r, r), r) - _half_chord_integral(wp.clamp(a0, -r, r), r))


@wp.func
def sphere_measure(a0: f64, a1: f64, b0: f64, b1: f64, bottom: f64, r: f64, width: f64) -> f64:
    """Sphere volume in the column [a0, a1] × [b0, b1] × (all y) [m³]: ∫ strip area of the circle
    of radius √(r² − Z²) dZ, by 8-point Gauss–Legendre (relative error ~1e-4)."""
    lo = wp.max(wp.max(b0, bottom), -r)
    hi = wp.min(b1, r)
    if hi <= lo or a1 <= a0:
        return f64(0.0)
    if a0 <= -r and a1 >= r:
        # the column holds the whole x extent: a spherical zone, exactly
        return f64(math.pi) * (r * r * (hi - lo) - (hi * hi * hi - lo * lo * lo) / f64(3.0))
    half = f64(0.5) * (hi - lo)
    mid = f64(0.5) * (hi + lo)
    nodes = wp.vector(
        f64(0.1834346424956498), f64(0.5255324099163290), f64(0.7966664774136267), f64(0.9602898564975363), dtype=f64
    )
    weights = wp.vector(
        f64(0.3626837833783620), f64(0.3137066458778873), f64(0.2223810344533745), f64(0.1012285362903763), dtype=f64
    )
    total = f64(0.0)
    for q in range(4):
        for sign in range(2):
            z = mid + half * nodes[q] * (f64(2.0) * f64(float(sign)) - f64(1.0))
            total += weights[q] * _disc_strip(wp.sqrt(wp.max(r * r - z * z, f64(0.0))), a0, a1)
    return total * half


@wp.func
def _cosine_cdf(s: f64, h: f64) -> f64:
    """Cumulative of the kernel (1 + cos(πs/h))/(2h) on |s| < h."""
    if s <= -h:
        return f64(0.0)
    if s >= h:
        return f64(1.0)
    return f64(0.5) + s / (f64(2.0) * h) + wp.sin(f64(math.pi) * s / h) / (f64(TWO_PI))


@wp.func
def smoothed_measure(a0: f64, a1: f64, b0: f64, b1: f64, bottom: f64, r: f64, width: f64) -> f64:
    """The grain's volume above the floor times separable cosine-kernel weights [m³]; the weight
    that would fall below the floor is folded into the bottom row, so nothing is lost."""
    h = width
    if b1 <= bottom:
        return f64(0.0)
    above = wp.clamp(-bottom, -r, r)  # height of the sphere centre above the floor, clipped
    volume = f64(math.pi) * (f64(2.0) * r * r * r / f64(3.0) + r * r * above - above * above * above / f64(3.0))
    wx = _cosine_cdf(a1, h) - _cosine_cdf(a0, h)
    lower = _cosine_cdf(b0, h)
    if b0 <= bottom:
        lower = f64(0.0)
    return volume * wx * (_cosine_cdf(b1, h) - lower)


porosity_schemes.register("area")(
    PorosityScheme(area_measure, False, False, "area fraction of the discs (the paper's)", slab_factor=2.0 / 3.0)
)
porosity_schemes.register("sphere_in_slab")(
    PorosityScheme(sphere_measure, True, False, "volume fraction of the spheres in a slab of thickness d")
)
porosity_schemes.register("smoothed")(
    PorosityScheme(smoothed_measure, True, True, "sphere volume spread over a cosine kernel")
)
