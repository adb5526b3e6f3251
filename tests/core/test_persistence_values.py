"""Stream files are lossless: values no measurement can be are kept as saved, and the load says so."""

import warnings

import numpy as np
import pytest

from inertia import Channel, SensorStream
from inertia.core.errors import InertiaWarning


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
@pytest.mark.parametrize(("value", "unit"), [(np.inf, "m/s^2"), (-np.inf, "rad/s"), (1e34, "m/s^2"), (2e16, "a.u.")])
def test_impossible_values_kept_and_warned(tmp_path, suffix, value, unit):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    data = np.ones((6, 3))
    data[4, 1] = value
    s = SensorStream.regular(50.0, {"thigh.acc": Channel(data, unit, kind="acc"),
                                    "thigh.ok": Channel(np.zeros((6, 3)), unit, kind="acc")})
    p = s.save(tmp_path / f"s{suffix}")
    with pytest.warns(InertiaWarning, match=r"kept as saved in 1 channel\(s\): thigh\.acc sample 4"):
        back = SensorStream.load(p)
    assert back.equals(s)  # lossless: the load returns exactly what was saved, metadata included


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_plausible_values_and_nan_load_silently(tmp_path, suffix):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    data = np.full((5, 3), 9.81)
    data[2] = np.nan
    s = SensorStream.regular(50.0, {"thigh.acc": Channel(data, "m/s^2", kind="acc")})
    p = s.save(tmp_path / f"s{suffix}")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert SensorStream.load(p).equals(s)
