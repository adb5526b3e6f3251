"""Issue 12 item 2: a bad rate is named as such, before any message about the time axis it would produce."""

from __future__ import annotations

import re

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.core.stream import Channel, SensorStream


def chans(n=5):
    return {"imu.acc": Channel(np.zeros((n, 3)), "m/s^2", kind="acc")}


@pytest.mark.parametrize("rate", [0.0, -100, -1e-9, float("inf"), float("-inf"), float("nan"), "100", None, True,
                                  np.float64("nan")])
def test_regular_refuses_a_bad_rate_first(rate):
    with pytest.raises(ValidationError) as e:
        SensorStream.regular(rate, chans())
    msg = str(e.value)
    assert msg.startswith("rate must be a finite positive number of Hz, got ")
    assert "sample 0" not in msg and "goes back" not in msg and "repeats" not in msg


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan"), "x"])
def test_constructor_checks_the_rate_before_the_time(rate):
    with pytest.raises(ValidationError, match="rate must be a finite positive number of Hz"):
        SensorStream(np.array([0.0, 0.0, 1.0]), chans(3), rate=rate)  # the time is bad too: the rate is named first


@pytest.mark.parametrize("rate,t0,n", [(1e300, 1000.0, 5), (1e17, 1.0, 3), (1e20, 7e3, 2)])
def test_a_rate_too_high_to_time_the_samples(rate, t0, n):
    expected = f"rate {rate:g} Hz is too high to time {n} samples from t0 = {t0} s"
    with pytest.raises(ValidationError, match=re.escape(expected)):
        SensorStream.regular(rate, chans(n), t0=t0)


@pytest.mark.parametrize("rate,n", [(1e-306, 1000), (1e-307, 30)])
def test_a_rate_too_low_overflows_the_times(rate, n):
    with pytest.raises(ValidationError, match=re.escape(f"rate {rate:g} Hz is too low for {n} samples")):
        SensorStream.regular(rate, chans(n))


@pytest.mark.parametrize("t0", [float("nan"), float("inf"), "0", None])
def test_t0_must_be_finite(t0):
    with pytest.raises(ValidationError, match="t0 must be a finite number of seconds"):
        SensorStream.regular(100.0, chans(), t0=t0)


@pytest.mark.parametrize("rate,t0", [(1e300, 0.0), (1e-300, 0.0), (np.float32(50), 2.0), (np.int64(8), -3.0)])
def test_extreme_but_valid_rates_are_kept(rate, t0):
    s = SensorStream.regular(rate, chans(4), t0=t0)
    assert s.rate == float(rate)
    assert np.allclose(s.time, t0 + np.arange(4) / float(rate), rtol=1e-12, atol=0)


def test_time_messages_show_plain_numbers():
    with pytest.raises(ValidationError, match=r"at sample 2 it goes back \(2.0 -> 1.5\)") as e:
        SensorStream(np.array([0.0, 2.0, 1.5]), chans(3))
    assert "np.float64" not in str(e.value)
    with pytest.raises(ValidationError, match=r"at sample 1 it repeats \(0.25 -> 0.25\)"):
        SensorStream(np.array([0.25, 0.25, 1.0]), chans(3))
    with pytest.raises(ValidationError, match="time must be finite; sample 1 is nan$"):
        SensorStream(np.array([0.0, np.nan, 1.0]), chans(3))
