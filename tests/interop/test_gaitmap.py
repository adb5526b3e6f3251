"""gaitmap's sensor-data layout (interop.gaitmap), written against its documented layout without gaitmap."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from inertia import Channel, SensorStream, ValidationError
from inertia.interop.gaitmap import SF_COLS, from_gaitmap, to_gaitmap


def _stream(n: int = 60, acc_unit: str = "m/s^2", gyr_unit: str = "rad/s") -> SensorStream:
    rng = np.random.default_rng(3)
    chans = {}
    for s in ("left_sensor", "right_sensor"):
        acc = rng.normal(0, 9.81, (n, 3))
        acc[7] = np.nan
        chans[f"{s}.acc"] = Channel(acc, acc_unit, kind="acc")
        chans[f"{s}.gyr"] = Channel(rng.normal(0, 2, (n, 3)), gyr_unit, kind="gyr")
    chans["left_sensor.mag"] = Channel(rng.normal(size=(n, 3)), "uT", kind="mag")  # not in gaitmap's layout
    return SensorStream.regular(204.8, chans)


def test_layout_columns_units_index_and_rate():
    s = _stream()
    data, rate = to_gaitmap(s)
    assert rate == 204.8 and list(data) == ["left_sensor", "right_sensor"]
    df = data["right_sensor"]
    assert tuple(df.columns) == SF_COLS and df.index.equals(pd.RangeIndex(60, name="sample"))
    np.testing.assert_array_equal(df[["acc_x", "acc_y", "acc_z"]].to_numpy(), s["right_sensor.acc"])
    np.testing.assert_allclose(df["gyr_y"].to_numpy(), np.degrees(s["right_sensor.gyr"][:, 1]), rtol=1e-15)
    assert data["left_sensor"]["acc_z"].isna().sum() == 1


@pytest.mark.parametrize(("acc_unit", "gyr_unit", "acc_factor", "gyr_factor"), [
    ("g", "deg/s", 9.80665, 1.0),
    ("mg", "rad/s", 9.80665e-3, 180 / np.pi),
])
def test_other_units_convert_to_gaitmaps(acc_unit, gyr_unit, acc_factor, gyr_factor):
    s = _stream(acc_unit=acc_unit, gyr_unit=gyr_unit)
    df = to_gaitmap(s, ["left_sensor"])[0]["left_sensor"]
    np.testing.assert_allclose(df["acc_x"].to_numpy(), s["left_sensor.acc"][:, 0] * acc_factor, rtol=1e-12)
    np.testing.assert_allclose(df["gyr_z"].to_numpy(), s["left_sensor.gyr"][:, 2] * gyr_factor, rtol=1e-12)


@pytest.mark.parametrize("multiindex", [False, True])
def test_round_trip(multiindex):
    s = _stream()
    data, rate = to_gaitmap(s, multiindex=multiindex)
    if multiindex:
        assert list(data.columns.names) == ["sensor", "axis"] and data.shape == (60, 12)
        assert tuple(data["left_sensor"].columns) == SF_COLS
    back = from_gaitmap(data, rate)
    assert back.rate == 204.8 and back.channel_names == [c for c in s.channel_names if not c.endswith(".mag")]
    for nm in back.channel_names:
        a, b = back.channel(nm), s.channel(nm)
        assert (a.unit, a.frame, a.kind, a.components) == (b.unit, b.frame, b.kind, b.components)
        np.testing.assert_allclose(a.data, b.data, rtol=1e-15, atol=0, equal_nan=True)
    again, _ = to_gaitmap(back, multiindex=multiindex)
    if multiindex:
        pd.testing.assert_frame_equal(again, data, check_exact=False, rtol=1e-15)
    else:
        for k in data:
            pd.testing.assert_frame_equal(again[k], data[k], check_exact=False, rtol=1e-15)


def test_single_sensor_data_and_t0():
    df = to_gaitmap(_stream(), ["left_sensor"])[0]["left_sensor"]
    s = from_gaitmap(df.assign(extra=1.0), 100.0, t0=5.0, sensor="foot")
    assert s.channel_names == ["foot.acc", "foot.gyr"] and s.time[0] == 5.0 and s.metadata["format"] == "gaitmap"
    np.testing.assert_allclose(s["foot.gyr"][:, 0], np.radians(df["gyr_x"].to_numpy()))


@pytest.mark.parametrize(("make", "match"), [
    (lambda s: s.resample(100.0).replace(rate=None), "gaitmap needs a regular stream"),
    (lambda s: s.without("left_sensor.acc", "right_sensor.acc"), "no sensor has both"),
    (lambda s: s.with_channels({"left_sensor.acc": s.channel("left_sensor.acc").replace(frame="world")}),
     r"channel 'left_sensor.acc' has components \['x', 'y', 'z'\] in frame 'world'"),
])
def test_to_gaitmap_refuses_what_its_layout_cannot_hold(make, match):
    with pytest.raises(ValidationError, match=match):
        to_gaitmap(make(_stream()))


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d["left_sensor"].drop(columns="gyr_y"), r"sensor 'left_sensor': column 'gyr_y' is missing"),
    (lambda d: d["left_sensor"].assign(acc_x="a"), r"sensor 'left_sensor': column 'acc_x' holds .* values"),
    (lambda d: d["left_sensor"].iloc[:10], r"sensor 'right_sensor' has 60 samples, the sensors before it 10"),
    (lambda d: d["left_sensor"].to_numpy(), r"sensor 'left_sensor': expected a DataFrame"),
])
def test_from_gaitmap_names_the_sensor_and_column(edit, match):
    data = dict(to_gaitmap(_stream())[0])
    data["left_sensor"] = edit(data)
    with pytest.raises(ValidationError, match=match):
        from_gaitmap(data, 204.8)
