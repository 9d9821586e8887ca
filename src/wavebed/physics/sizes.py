"""Grain-size distributions: how a bed's diameters are drawn, and the percentiles of a set of grains.

A sand's distribution is given by mass, as a sieve gives it: "percent finer" is the share of the
sample's mass in grains smaller than d. A bed is made of a number of grains, so each distribution
is turned into the number distribution with the same mass distribution (number density ∝ mass
density / d³) and sampled from that. Percentiles d10, d50, d90 are by mass too.

Distributions (registered): ``uniform`` (d50 (1 ± p), by number, the paper's kind), ``lognormal``
(d50 and the geometric standard deviation σ_g, by mass, cut at ±2.5 σ: 0.6 % of the mass in each
tail is left out) and ``sieve`` (a table of diameters and percent finer, interpolated in log d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wavebed.registry import Registry

LOGNORMAL_CUT = 2.5
"""A lognormal sand is cut at d50 σ_g^(±2.5): beyond, 0.6 % of its mass in each tail."""


@dataclass(frozen=True)
class MassCurve:
    """A grain-size distribution by mass: percent finer (0–100) at increasing diameters [m]."""

    diameters: np.ndarray
    percent_finer: np.ndarray

    def percentile(self, percent: float) -> float:
        """d_percent [m]: the diameter below which ``percent`` % of the mass lies (log-interpolated)."""
        return float(np.exp(np.interp(percent, self.percent_finer, np.log(self.diameters))))

    @property
    def largest(self) -> float:
        return float(self.diameters[-1])

    @property
    def smallest(self) -> float:
        return float(self.diameters[0])

    def sample(self, count: int, rng: np.random.Generator, points: int = 2000) -> np.ndarray:
        """``count`` diameters whose mass distribution is this curve: inverse sampling of the number
        CDF, built on ``points`` log-spaced diameters from the mass curve (number ∝ mass / d³)."""
        grid = np.exp(np.linspace(np.log(self.smallest), np.log(self.largest), points))
        mass_cdf = np.interp(np.log(grid), np.log(self.diameters), self.percent_finer) / 100.0
        centres = np.sqrt(grid[1:] * grid[:-1])
        number = np.diff(mass_cdf) / centres**3
        number_cdf = np.concatenate([[0.0], np.cumsum(number)])
        number_cdf /= number_cdf[-1]
        u = rng.uniform(0.0, 1.0, count)
        return np.exp(np.interp(u, number_cdf, np.log(grid)))


def lognormal_curve(d50: float, geometric_std: float, points: int = 201) -> MassCurve:
    """The mass curve of a lognormal sand, cut at ±:data:`LOGNORMAL_CUT` σ (renormalised)."""
    sigma = math.log(geometric_std)
    z = np.linspace(-LOGNORMAL_CUT, LOGNORMAL_CUT, points)
    cdf = 0.5 * (1.0 + np.array([math.erf(v / math.sqrt(2.0)) for v in z]))
    cdf = (cdf - cdf[0]) / (cdf[-1] - cdf[0])
    return MassCurve(d50 * np.exp(sigma * z), 100.0 * cdf)


def mass_percentiles(diameters: np.ndarray, percents=(10.0, 50.0, 90.0)) -> tuple[float, ...]:
    """d10, d50, d90 [m] (or other ``percents``) by mass of a set of grains."""
    diameters = np.sort(np.asarray(diameters, float))
    if len(diameters) == 0:
        return tuple(float("nan") for _ in percents)
    mass = diameters**3
    cdf = 100.0 * (np.cumsum(mass) - 0.5 * mass) / mass.sum()
    return tuple(float(np.interp(p, cdf, diameters)) for p in percents)


@dataclass(frozen=True)
class SizeDistribution:
    """How diameters are drawn: ``sample(d50, spread, curve, count, rng)`` and the largest diameter."""

    sample: object
    largest: object
    description: str


size_distributions: Registry[SizeDistribution] = Registry("grain-size distribution")


def _uniform_sample(d50, polydispersity, geometric_std, curve, count, rng):
    return d50 * (1.0 + polydispersity * rng.uniform(-1.0, 1.0, count))


def _uniform_largest(d50, polydispersity, geometric_std, curve):
    return d50 * (1.0 + polydispersity)


size_distributions.register("uniform")(SizeDistribution(_uniform_sample, _uniform_largest, "d50 (1 ± polydispersity), uniform by number"))
size_distributions.register("lognormal")(
    SizeDistribution(
        lambda d50, p, s, curve, count, rng: lognormal_curve(d50, s).sample(count, rng),
        lambda d50, p, s, curve: d50 * s**LOGNORMAL_CUT,
        "lognormal by mass: d50 = grains.diameter, geometric_std σ_g, cut at ±2.5 σ",
    )
)
size_distributions.register("sieve")(
    SizeDistribution(
        lambda d50, p, s, curve, count, rng: curve.sample(count, rng),
        lambda d50, p, s, curve: curve.largest,
        "a sieve curve, grains.sieve_curve = [[diameter, percent finer], ...], by mass",
    )
)
