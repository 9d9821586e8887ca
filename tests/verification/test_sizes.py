"""Grain-size distributions: a bed drawn from a lognormal sand or a sieve curve has that curve by mass.

Expected values, by construction of each distribution:
- lognormal by mass (d50, σ_g): d16 = d50/σ_g, d50, d84 = d50 σ_g (σ_g = √(d84/d16), the
  sedimentologist's sorting, e.g. Soulsby 1997 §2.3). Tolerance 2 % on 20,000 grains.
- sieve curve: the mass share finer than each sieve diameter is its percent finer, within 1.5 points
  on 200,000 grains.
- uniform: d (1 ± p) by number, as before.
"""

import math

import numpy as np
import pytest

from conftest import small_case
from wavebed.bed import initial_grains, make_bed, load_bed
from wavebed.config import case_from_dict
from wavebed.errors import CaseFileError
from wavebed.physics.sizes import mass_percentiles, size_distributions


def grains(**keys):
    # the paper's soft springs need a shorter step for grains under 1 mm
    return case_from_dict({"grains": {"layers": 6, **keys}, "time": {"dt": 2e-6}}).grains


def test_a_lognormal_sand_has_its_d16_d50_d84_by_mass():
    g = grains(distribution="lognormal", diameter=2e-3, geometric_std=1.3)
    d = g.sample(20000, np.random.default_rng(3))
    d16, d50, d84 = mass_percentiles(d, (16.0, 50.0, 84.0))
    # the cut at ±2.5 σ moves the 16th and 84th percentiles by under 0.1 %
    assert d50 == pytest.approx(2e-3, rel=0.02)
    assert d16 == pytest.approx(2e-3 / 1.3, rel=0.02) and d84 == pytest.approx(2e-3 * 1.3, rel=0.02)
    assert d.max() <= g.largest() == pytest.approx(2e-3 * 1.3**2.5)


SIEVE = [[0.5e-3, 0.0], [1.0e-3, 20.0], [2.0e-3, 60.0], [4.0e-3, 100.0]]


def test_a_sieve_curve_is_drawn_by_mass():
    g = grains(distribution="sieve", sieve_curve=SIEVE)
    d = g.sample(200000, np.random.default_rng(4))  # the few coarse grains hold much of the mass
    mass = d**3
    for diameter, finer in SIEVE[1:-1]:
        assert 100 * mass[d < diameter].sum() / mass.sum() == pytest.approx(finer, abs=1.5)
    # grains.diameter becomes the curve's d50, interpolated in log d between 1 and 2 mm
    assert g.diameter == pytest.approx(math.exp(math.log(1e-3) + 0.75 * math.log(2.0)), rel=1e-9)


@pytest.mark.parametrize("keys, message", [
    ({"distribution": "sieve", "sieve_curve": [[2e-3, 0.0], [1e-3, 100.0]]}, "diameters must increase"),
    ({"distribution": "sieve", "sieve_curve": [[1e-3, 10.0], [2e-3, 100.0]]}, "from 0 to 100"),
    ({"distribution": "sieve", "sieve_curve": SIEVE, "diameter": 5e-3}, "is not the sieve curve's d50"),
    ({"distribution": "lognormal", "polydispersity": 0.2}, "grains.polydispersity = 0.2 is not read by grains.distribution = 'lognormal'"),
    ({"distribution": "weibull"}, "unknown grain-size distribution"),
])
def test_bad_distributions_are_refused_naming_the_key(keys, message):
    with pytest.raises(CaseFileError, match=message):
        grains(**keys)


def test_a_bed_of_a_sieve_curve_is_made_and_kept(tmp_path):
    case = small_case(tmp_path, grains={"distribution": "sieve", "sieve_curve": SIEVE, "count": 60},
                      bed={"kinetic_energy_tolerance": 1e-2, "settling_damping": 0.0}, domain={"length": 0.06, "height": 0.08},
                      time={"dt": 2e-6})
    particles = initial_grains(case)
    mobile = particles.diameter[~particles.fixed]
    assert mobile.min() >= 0.5e-3 and mobile.max() <= 4e-3 and mobile.std() > 0
    make_bed(case)
    assert np.array_equal(load_bed(case.bed_path(), case).particles.diameter[~particles.fixed], mobile)


@pytest.mark.parametrize("name", size_distributions.names())
def test_every_distribution_draws_within_its_largest(name):
    keys = {"uniform": {"polydispersity": 0.3}, "lognormal": {"geometric_std": 1.5}, "sieve": {"sieve_curve": SIEVE}}[name]
    g = grains(distribution=name, **keys)
    d = g.sample(5000, np.random.default_rng(5))
    assert np.all(d > 0) and d.max() <= g.largest() * (1 + 1e-12)
