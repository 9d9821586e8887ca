import math

import pytest

from wavebed import units


@pytest.mark.parametrize(
    "text, dimension, expected",
    [
        ("2 mm", units.LENGTH, 2e-3),
        ("5 cm", units.LENGTH, 0.05),
        ("1e-5 s", units.TIME, 1e-5),
        ("10 min", units.TIME, 600.0),
        ("2.65 g/cm^3", units.DENSITY, 2650.0),
        ("1.0e5 dyn/cm", units.STIFFNESS, 100.0),
        ("5 g/s", units.DAMPING, 5e-3),
        ("5e-3 N s/m", units.DAMPING, 5e-3),
        ("981 cm/s^2", units.ACCELERATION, 9.81),
        ("0.01 St", units.KINEMATIC_VISCOSITY, 1e-6),
        ("1/20", units.DIMENSIONLESS, 0.05),
        ("3/50", units.DIMENSIONLESS, 0.06),
        (0.2, units.LENGTH, 0.2),
    ],
)
def test_conversion_to_si(text, dimension, expected):
    assert math.isclose(units.to_si(text, dimension), expected, rel_tol=1e-12)


def test_paper_table_2_in_cgs_reads_as_the_si_values_of_model_md():
    # MODEL.md section 5: K_n = 1.0e5 dyn/cm = 100 N/m, eta_n = 5.0 g/s = 5.0e-3 kg/s
    assert units.to_si("1.0e5 dyn/cm", units.STIFFNESS) == pytest.approx(100.0)
    assert units.to_si("2.5 g/s", units.DAMPING) == pytest.approx(2.5e-3)


@pytest.mark.parametrize(
    "text, dimension, message",
    [
        ("2 s", units.LENGTH, "a length"),
        ("2 furlong", units.LENGTH, "unknown unit"),
        ("fast", units.VELOCITY, "cannot read"),
        (True, units.LENGTH, "boolean"),
    ],
)
def test_wrong_units_are_refused_with_the_expected_dimension(text, dimension, message):
    with pytest.raises(units.UnitError, match=message):
        units.to_si(text, dimension)
