"""SensorStream <-> pandas.DataFrame (core.pandas): the layout, exact round trips, and a user's own tables.

Classes checked, each with several instances:
1. lossless round trip (dtype, NaN, inf, int labels, bool masks, intervals, metadata, rate, irregular time);
2. a frame cut by the user (rows, whole channels) reads back as what is left; a cut channel is refused;
3. a user's table without attrs: read with units=, else a ValidationError naming the column;
4. an index that is no time (sample numbers, text, MultiIndex) is refused saying how to give the time.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inertia import Channel, Interval, SensorStream, ValidationError
from inertia.core import rotations
from inertia.core.pandas import ATTRS_KEY, column_units


def _stream(n: int = 50, rate: float | None = 100.0) -> SensorStream:
    rng = np.random.default_rng(1)
    acc = rng.normal(size=(n, 3))
    acc[[3, 4, 17]] = np.nan
    gyr = rng.normal(size=(n, 3))
    gyr[5, 1] = np.inf
    chans = {
        "thigh.acc": Channel(acc, "g", kind="acc"),
        "thigh.gyr": Channel(gyr, "deg/s", kind="gyr"),
        "thigh.quat": Channel(rotations.normalize(rng.normal(size=(n, 4))), frame="world", kind="quat"),
        "trial.phase": Channel(rng.integers(-5, 2**40, n), frame="none", kind="label"),
        "trial.moving": Channel(rng.random(n) > 0.5, frame="none", kind="mask"),
        "env.baro": Channel(rng.normal(1e5, 10, n), "Pa", frame="none", kind="baro"),
    }
    ivs = [Interval(0.05, 0.2, "walk"), Interval(0.1, 0.1, "heel strike", track="event", attrs={"code": 7})]
    meta = {"subject": 3, "quirks": ["a quirk"], "nested": {"a": [1, 2.5, None]}}
    if rate is None:
        t = np.cumsum(rng.uniform(0.001, 0.02, n))
        return SensorStream(t, chans, intervals=ivs, metadata=meta)
    return SensorStream.regular(rate, chans, t0=-1.25, intervals=ivs, metadata=meta)


# ---- 1. layout and lossless round trip ------------------------------------------------------------------------
def test_layout_index_columns_dtypes_and_attrs():
    s = _stream()
    df = s.to_pandas()
    assert df.index.name == "time_s" and df.index.dtype == np.float64
    np.testing.assert_array_equal(df.index.to_numpy(), s.time)
    assert list(df.columns[:4]) == ["thigh.acc[x]", "thigh.acc[y]", "thigh.acc[z]", "thigh.gyr[x]"]
    assert "thigh.quat[w]" in df.columns and "trial.phase" in df.columns and "env.baro" in df.columns
    assert df["trial.phase"].dtype == np.int64 and df["trial.moving"].dtype == np.bool_
    assert df["thigh.acc[y]"].dtype == np.float64 and np.isnan(df["thigh.acc[y]"].iloc[3])
    header = df.attrs[ATTRS_KEY]
    assert header["rate"] == 100.0 and header["channels"]["thigh.gyr"]["unit"] == "deg/s"
    assert header["channels"]["thigh.quat"]["frame"] == "world"
    assert column_units(df)["thigh.acc[z]"] == "g" and column_units(df)["env.baro"] == "Pa"


@pytest.mark.parametrize("rate", [100.0, 285.7142857142857, None])
def test_round_trip_is_exact(rate):
    s = _stream(rate=rate)
    back = SensorStream.from_pandas(s.to_pandas())
    assert back.equals(s)
    assert back.rate == s.rate
    assert back["trial.phase"].dtype == np.int64 and back["trial.phase"][0] == s["trial.phase"][0]
    assert np.isinf(back["thigh.gyr"][5, 1])
    assert [i.attrs for i in back.intervals] == [i.attrs for i in s.intervals]


def test_round_trip_survives_pandas_parquet(tmp_path):
    pytest.importorskip("pyarrow")
    s = _stream()
    path = tmp_path / "s.parquet"
    s.to_pandas().to_parquet(path)
    assert SensorStream.from_pandas(pd.read_parquet(path)).equals(s)


def test_an_empty_stream_round_trips():
    s = SensorStream.regular(10.0, {"a.acc": Channel(np.zeros((0, 3)), "m/s^2", kind="acc")})
    assert SensorStream.from_pandas(s.to_pandas()).equals(s)


@st.composite
def streams(draw):
    n = draw(st.integers(0, 40))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    chans = {}
    for k in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["acc", "quat", "label", "mask", "other", "angle"]))
        width = draw(st.sampled_from([None, 1, 3, 4, 5]))
        shape = (n,) if width is None else (n, width)
        if kind == "label":
            data = rng.integers(-(2**62), 2**62, shape)
        elif kind == "mask":
            data = rng.random(shape) > 0.5
        else:
            data = rng.normal(size=shape) * 10.0 ** draw(st.integers(-300, 300))
            data[rng.random(shape) < 0.2] = np.nan
        comps = draw(st.sampled_from([(), ("a", "b c", "é", "0", "w1")])) if width else ()
        comps = comps[:width] if comps and width and len(comps) >= width else ()
        unit = draw(st.sampled_from(["1", "m/s^2", "g", "a.u.", "rad"])) if kind not in ("label", "mask") else "1"
        frame = draw(st.sampled_from(["sensor", "world", "none", "ENU"]))
        chans[f"s{k}.{kind}-{k}"] = Channel(data, unit, frame, comps, kind)
    meta = draw(st.dictionaries(st.text(max_size=5), st.one_of(st.integers(), st.text(max_size=5),
                                                              st.floats(allow_nan=False)), max_size=3))
    if draw(st.booleans()):
        return SensorStream.regular(draw(st.sampled_from([1.0, 60.0, 285.7, 1e4])), chans,
                                    t0=draw(st.floats(-1e6, 1e6)), metadata=meta)
    t = np.cumsum(rng.uniform(1e-6, 5.0, n)) + draw(st.floats(-1e6, 1e6))
    return SensorStream(t, chans, metadata=meta)


@given(streams())
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_round_trip_is_exact_on_random_streams(s):
    df = s.to_pandas()
    assert df.shape == (s.n, sum(ch.width for ch in s.channels.values()))
    assert SensorStream.from_pandas(df).equals(s)


# ---- 2. frames the user cut -----------------------------------------------------------------------------------
def test_whole_channels_dropped_read_as_the_rest():
    s = _stream()
    df = s.to_pandas().drop(columns=["thigh.quat[w]", "thigh.quat[x]", "thigh.quat[y]", "thigh.quat[z]",
                                     "trial.moving"])
    back = SensorStream.from_pandas(df)
    assert back.equals(s.without("thigh.quat", "trial.moving"))


def test_contiguous_rows_keep_the_rate_thinned_rows_read_as_irregular():
    s = _stream()
    df = s.to_pandas()
    part = SensorStream.from_pandas(df.iloc[10:30])
    assert part.rate == 100.0 and part.n == 20
    np.testing.assert_array_equal(part["thigh.acc"], s["thigh.acc"][10:30])
    thinned = SensorStream.from_pandas(df.iloc[[0, 1, 5, 6]])
    assert thinned.rate is None
    np.testing.assert_array_equal(thinned.time, s.time[[0, 1, 5, 6]])
    every_other = SensorStream.from_pandas(df.iloc[::2], rate=50.0)
    assert every_other.rate == 50.0


@pytest.mark.parametrize("dropped", ["thigh.acc[y]", "thigh.quat[w]"])
def test_a_channel_with_some_columns_gone_is_refused_naming_the_column(dropped):
    df = _stream().to_pandas().drop(columns=[dropped])
    with pytest.raises(ValidationError, match=rf"column '{dropped[:-3]}\[{dropped[-2]}\]' of channel .* is missing"):
        SensorStream.from_pandas(df)


@pytest.mark.parametrize("extra", ["thigh.acc[q]", "trial.phase[x]"])
def test_a_column_that_is_no_component_of_a_described_channel_is_refused(extra):
    df = _stream().to_pandas()
    df[extra] = 1.0
    with pytest.raises(ValidationError, match=r"is not a component of channel"):
        SensorStream.from_pandas(df)


@pytest.mark.parametrize(("column", "value", "match"), [
    ("trial.phase", 1.5, r"column 'trial.phase' \(a label channel\) has 1.5 at row 2; expected integer codes"),
    ("trial.moving", 2, r"column 'trial.moving' \(a mask channel\) has 2 at row 2"),
    ("thigh.acc[x]", "text", r"column 'thigh.acc\[x\]' holds .* values"),
])
def test_values_a_channel_cannot_hold_are_refused_naming_the_column(column, value, match):
    df = _stream().to_pandas()
    df[column] = df[column].astype(object)
    df.loc[df.index[2], column] = value
    if column != "thigh.acc[x]":
        df[column] = pd.to_numeric(df[column])
    with pytest.raises(ValidationError, match=match):
        SensorStream.from_pandas(df)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda h: h.update(format="other"), r"attrs\['inertia'\] \(field 'format'\)"),
    (lambda h: h["channels"]["thigh.acc"].update(unit="furlong"), r"attrs\['inertia'\] \(field 'thigh.acc'\)"),
    (lambda h: h.update(rate=-1), r"attrs\['inertia'\] \(field 'rate'\)"),
])
def test_a_damaged_header_is_a_validation_error_naming_its_field(edit, match):
    df = _stream().to_pandas()
    edit(df.attrs[ATTRS_KEY])
    with pytest.raises(ValidationError, match=match):
        SensorStream.from_pandas(df)


# ---- 3. a user's own table ------------------------------------------------------------------------------------
def _user_table(n: int = 20) -> pd.DataFrame:
    rng = np.random.default_rng(2)
    t = np.arange(n) / 50.0
    return pd.DataFrame({"wrist.acc[x]": rng.normal(size=n), "wrist.acc[y]": rng.normal(size=n),
                         "wrist.acc[z]": rng.normal(size=n), "wrist.temp": rng.normal(30, 1, n),
                         "wrist.step": np.arange(n) % 2}, index=pd.Index(t, name="t"))


def test_a_users_table_reads_with_units():
    df = _user_table()
    s = SensorStream.from_pandas(df, units={"wrist.acc": "g", "wrist.temp": "1", "wrist.step": "1"},
                                 kinds={"wrist.step": "label"}, rate=50.0)
    acc = s.channel("wrist.acc")
    assert (acc.unit, acc.kind, acc.frame, acc.components) == ("g", "acc", "sensor", ("x", "y", "z"))
    np.testing.assert_array_equal(acc.data[:, 1], df["wrist.acc[y]"].to_numpy())
    temp = s.channel("wrist.temp")
    assert (temp.kind, temp.frame, temp.data.ndim) == ("other", "none", 1)
    assert s.channel("wrist.step").data.dtype == np.int64 and s.rate == 50.0
    assert SensorStream.from_pandas(df, units={"wrist.acc": "g", "wrist.temp": "1", "wrist.step": "1"}).rate is None


@pytest.mark.parametrize("column", ["acc_x", "Time", "wrist acc", "wrist.acc[x", 3])
def test_an_unmappable_column_is_named(column):
    df = _user_table()
    df[column] = 0.0
    with pytest.raises(ValidationError, match=re.escape(f"column {column!r} cannot be mapped to a channel")):
        SensorStream.from_pandas(df, units={"wrist.acc": "g", "wrist.temp": "1", "wrist.step": "1"})


@pytest.mark.parametrize(("units", "match"), [
    ({}, r"column 'wrist.acc\[x\]': no unit for channel 'wrist.acc'"),
    ({"wrist.acc": "g"}, r"column 'wrist.temp': no unit for channel 'wrist.temp'"),
    ({"wrist.acc": "parsec", "wrist.temp": "1", "wrist.step": "1"}, r"column 'wrist.acc\[x\]': .*parsec"),
])
def test_a_column_without_a_unit_is_named(units, match):
    with pytest.raises(ValidationError, match=match):
        SensorStream.from_pandas(_user_table(), units=units)


def test_units_that_contradict_the_header_are_refused():
    df = _stream().to_pandas()
    with pytest.raises(ValidationError, match=r"units=\{'thigh.acc': 'm/s\^2'\} contradicts"):
        SensorStream.from_pandas(df, units={"thigh.acc": "m/s^2"})


def test_a_users_column_beside_described_ones_needs_only_its_own_unit():
    s = _stream()
    df = s.to_pandas()
    df["thigh.temp"] = 21.5
    back = SensorStream.from_pandas(df, units={"thigh.temp": "1"})
    assert back.without("thigh.temp").equals(s)
    assert back.channel("thigh.temp").kind == "other"


# ---- 4. the index -----------------------------------------------------------------------------------------------
def test_time_from_timedelta_datetime_range_and_time_column():
    df = _user_table()[["wrist.temp"]]
    units = {"wrist.temp": "1"}
    td = df.set_axis(pd.to_timedelta(np.arange(20) * 20, unit="ms"))
    np.testing.assert_allclose(SensorStream.from_pandas(td, units=units).time, np.arange(20) * 0.02)
    dt = df.set_axis(pd.date_range("2024-05-01 10:00", periods=20, freq="20ms"))
    s = SensorStream.from_pandas(dt, units=units, rate=50.0)
    assert s.metadata["start_time"] == "2024-05-01T10:00:00" and s.time[0] == 0.0 and s.rate == 50.0
    rng_idx = df.reset_index(drop=True)
    np.testing.assert_allclose(SensorStream.from_pandas(rng_idx, units=units, rate=25.0).time, np.arange(20) / 25)
    col = df.reset_index(drop=True).assign(time_s=np.arange(20) * 0.5)
    np.testing.assert_array_equal(SensorStream.from_pandas(col, units=units).time, np.arange(20) * 0.5)


@pytest.mark.parametrize(("index", "match"), [
    (pd.RangeIndex(20), r"RangeIndex \(sample numbers"),
    (pd.Index([f"t{k}" for k in range(20)]), r"must hold times in s"),
    (pd.MultiIndex.from_arrays([np.arange(20), np.arange(20)]), r"MultiIndex"),
    (pd.Index(np.r_[0.0, 0.0, np.arange(2, 20)]), r"strictly increasing; at sample 1 it repeats"),
])
def test_an_index_that_is_no_time_is_refused(index, match):
    df = _user_table()[["wrist.temp"]].set_axis(index)
    with pytest.raises(ValidationError, match=match):
        SensorStream.from_pandas(df, units={"wrist.temp": "1"})


def test_not_a_dataframe_and_duplicate_columns_are_refused():
    with pytest.raises(ValidationError, match="needs a pandas.DataFrame, got dict"):
        SensorStream.from_pandas({"a.b": [1.0]})
    df = pd.DataFrame(np.zeros((3, 2)), columns=["a.b", "a.b"], index=[0.0, 1.0, 2.0])
    with pytest.raises(ValidationError, match="column 'a.b' appears twice"):
        SensorStream.from_pandas(df, units={"a.b": "1"})
