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


def test_a_bare_number_in_a_string_is_si_and_a_colon_ratio_is_a_ratio():
    assert units.to_si("0.01", units.TIME) == 0.01 and units.to_si("1/20", units.TIME) == 0.05  # --end-time 0.01, as in a case file
    assert units.to_si("1:20", units.DIMENSIONLESS) == 0.05 and units.to_si(" 3 : 4 ", units.DIMENSIONLESS) == 0.75
    with pytest.raises(units.UnitError, match="zero denominator"):
        units.to_si("1:0", units.DIMENSIONLESS)
    with pytest.raises(units.UnitError):
        units.to_si("1:20", units.TIME)


def test_a_bare_number_too_large_for_a_length_says_it_is_metres():
    from wavebed.config import case_from_dict
    from wavebed.errors import CaseFileError

    with pytest.raises(CaseFileError, match=r"grains.diameter = 2: .*\(a bare number is in m: did you mean '2 mm'\?\)"):
        case_from_dict({"grains": {"diameter": 2, "layers": 3}})
    with pytest.raises(CaseFileError) as error:
        case_from_dict({"grain": {"diameter": 0.002, "layers": 3}})
    assert str(error.value).startswith("case: unknown section [grain]; allowed in [top level]: ") and "0.002" not in str(error.value)
