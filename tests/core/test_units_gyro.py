"""Issue 12 items 2 and 10: norms that overflow, samples beyond any sensor, a deg/s gyroscope declared rad/s."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from inertia.core.errors import InertiaWarning, UnitError, ValidationError
from inertia.core.units import (
    PHYSICAL_MAX,
    STILL_GYRO_MAX,
    beyond_physical_range,
    check_gyro_still,
    check_plausible,
    row_norms,
)

RATE = 100.0


def recording(n=2000, still_s=5.0, bias=(0.004, -0.003, 0.002), noise=0.003, motion=0.2, seed=0, tilt=0.0):
    """Rest for ``still_s`` s, then slow rotation (about x: it tilts the accelerometer) of ``motion`` rad/s peak."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    moving = t >= still_s
    w = np.zeros((n, 3))
    w[:, 0] = np.where(moving, motion * np.sin(2 * np.pi * 0.2 * (t - still_s)), 0.0)
    angle = tilt + np.cumsum(w[:, 0]) / RATE
    acc = 9.81 * np.stack([np.zeros(n), np.sin(angle), np.cos(angle)], axis=1) + rng.normal(0, 0.03, (n, 3))
    gyr = w + np.asarray(bias) + rng.normal(0, noise, (n, 3))
    return gyr, acc, ~moving


def test_row_norms_do_not_overflow():
    x = np.array([[1e200, 1e200, 0.0], [3.0, 4.0, 0.0], [np.inf, 0, 0], [np.nan, 1, 1], [0.0, 0.0, 0.0]])
    n = row_norms(x)
    assert n[0] == pytest.approx(np.sqrt(2) * 1e200) and n[1] == 5.0 and n[2] == np.inf and np.isnan(n[3])
    assert n[4] == 0.0
    assert np.array_equal(row_norms(np.array([-2.0, 3.0])), [2.0, 3.0])


@pytest.mark.parametrize("value", [1e200, 1e155, -1e300])
def test_check_plausible_sees_overflowing_norms(value):
    """Before: the norm overflowed to inf, was dropped as non-finite, and the check passed on nothing."""
    with pytest.raises(UnitError, match="median norm .* rad/s is outside the plausible range"):
        check_plausible(np.full((50, 3), value), "rad/s", name="g")


@pytest.mark.parametrize("unit,value,flag", [("rad/s", 999.0, False), ("rad/s", 1001.0, True), ("deg/s", 5e4, False),
                                             ("deg/s", 6e4, True), ("m/s^2", 1e200, True), ("g", 2000.0, True),
                                             ("uT", 5e3, False), ("G", 200.0, True), ("a.u.", 1e200, True),
                                             ("a.u.", 1e3, False)])
def test_beyond_physical_range(unit, value, flag):
    x = np.zeros((4, 3))
    x[2, 1] = value
    x[3] = np.inf  # missing, not implausible
    assert beyond_physical_range(x, unit).tolist() == [False, False, flag, False]


def test_physical_limits_are_far_above_real_sensors():
    assert PHYSICAL_MAX["rad/s"] > 10 * np.deg2rad(4000) and PHYSICAL_MAX["m/s^2"] > 2 * 400 * 9.81


@pytest.mark.parametrize("bias", [(0.004, -0.003, 0.002), (0.0, 0.02, -0.02), (0.01, 0.0, 0.0), (0.03, 0.01, 0.0)])
def test_rad_s_gyroscope_at_rest_passes(bias):
    gyr, acc, still = recording(bias=bias)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        r = check_gyro_still(gyr, "rad/s", rate=RATE, acc=acc, name="thigh.gyr")
        r2 = check_gyro_still(gyr, "rad/s", rate=RATE, still=still)
    assert r is not None and not r.looks_like_deg_s and r.message is None
    assert r.level < STILL_GYRO_MAX and r.still_s >= 4.0  # the rest, and the quiet turning points of the swing
    assert r2.level == pytest.approx(np.linalg.norm(bias), abs=0.003)


@pytest.mark.parametrize("bias", [(0.004, -0.003, 0.002), (0.0, 0.02, -0.02), (0.002, 0.0, 0.0015)])
@pytest.mark.parametrize("how", ["acc", "still"])
def test_deg_s_declared_rad_s_warns_at_rest(bias, how):
    """Slow motion: the median check of check_plausible passes, the rest phase does not."""
    gyr, acc, still = recording(bias=bias)
    deg = np.rad2deg(gyr)
    check_plausible(deg, "rad/s")  # slow motion in deg/s passes the old check: that is the gap
    kw = {"acc": acc} if how == "acc" else {"still": still}
    with pytest.warns(InertiaWarning, match=r"thigh.gyr: at rest \(.* s\) it reads .* rad/s as declared \('rad/s'; "
                                            r".*It looks like deg/s"):
        r = check_gyro_still(deg, "rad/s", rate=RATE, name="thigh.gyr", **kw)
    assert r.looks_like_deg_s and r.level > STILL_GYRO_MAX and "thigh.gyr" in r.message
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        ok = check_gyro_still(deg, "deg/s", rate=RATE, **kw)  # declared right: converted, no warning
    assert not ok.looks_like_deg_s and ok.level == pytest.approx(r.level * np.pi / 180)


def test_a_turn_in_place_is_not_mistaken_for_bias():
    """Rotation about the vertical keeps the accelerometer still: only the rate across gravity counts."""
    gyr, acc, _ = recording(motion=0.0)
    gyr[:, 2] += 0.3  # 0.3 rad/s about z (vertical for a flat sensor) the whole time
    with warnings.catch_warnings():
        warnings.simplefilter("error", InertiaWarning)
        r = check_gyro_still(gyr, "rad/s", rate=RATE, acc=acc)
    assert r.level < STILL_GYRO_MAX


@pytest.mark.parametrize("still_s", [0.0, 1.0])
def test_too_little_rest_is_not_judged(still_s):
    gyr, acc, still = recording(still_s=still_s, motion=2.0)
    assert check_gyro_still(np.rad2deg(gyr), "rad/s", rate=RATE, acc=acc) is None
    assert check_gyro_still(np.rad2deg(gyr), "rad/s", rate=RATE, still=still) is None


def test_bad_arguments():
    gyr, acc, still = recording(200, still_s=1.0)
    with pytest.raises(ValidationError, match="needs still= .* or acc="):
        check_gyro_still(gyr, rate=RATE)
    with pytest.raises(ValidationError, match="still has 10 samples, gyr has 200"):
        check_gyro_still(gyr, rate=RATE, still=still[:10])
    with pytest.raises(ValidationError, match="rate must be a finite positive number"):
        check_gyro_still(gyr, rate=0.0, acc=acc)
    assert check_gyro_still(gyr, "m/s^2", rate=RATE, acc=acc) is None  # not an angular rate: nothing to say
