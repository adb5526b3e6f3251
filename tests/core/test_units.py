import numpy as np
import pytest

from inertia.core import units
from inertia.core.errors import UnitError, ValidationError


def test_conversions():
    assert units.convert(1.0, "g", "m/s^2") == pytest.approx(9.80665)
    assert units.convert(1000.0, "mg", "g") == pytest.approx(1.0)
    assert units.convert(180.0, "deg/s", "rad/s") == pytest.approx(np.pi)
    assert units.convert(1.0, "G", "uT") == pytest.approx(100.0)
    assert units.convert(1013.25, "hPa", "Pa") == pytest.approx(101325.0)
    assert units.normalize_unit("m/s²") == "m/s^2"
    assert units.si_unit_of("a.u.") == "a.u."


def test_unknown_and_incompatible_units():
    with pytest.raises(UnitError, match="unknown unit"):
        units.normalize_unit("furlong")
    with pytest.raises(UnitError, match="different dimensions"):
        units.convert(1.0, "g", "rad/s")


def test_plausibility_catches_factor_errors(rng):
    acc_g = rng.normal(0, 0.1, (100, 3)) + [0, 0, 1]
    with pytest.raises(UnitError, match="declared 'g'"):
        units.check_plausible(acc_g, "m/s^2", name="acc")
    units.check_plausible(acc_g, "g")
    gyr_deg = rng.normal(0, 100, (100, 3))
    with pytest.raises(UnitError, match="deg/s"):
        units.check_plausible(gyr_deg, "rad/s")
    units.check_plausible(gyr_deg, "deg/s")


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((4, 2)), np.zeros((2, 3, 1))])
def test_as_vectors_names_the_input_and_the_layout(bad):
    from inertia.core.units import as_vectors

    expected = r"thigh\.acc must be \(n, 3\) \(time first, x/y/z in m/s\^2\), got shape"
    with pytest.raises(ValidationError, match=expected):
        as_vectors(bad, "thigh.acc", "m/s^2")
    assert as_vectors([[1, 2, 3]], "x").dtype == np.float64
