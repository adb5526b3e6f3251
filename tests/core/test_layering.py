"""core's modules import one way (issue 13): the stream files and converters below ``core.stream`` work on plain
parts, ``SensorStream`` assembles them, and every name the stream's users import is still where it was."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from inertia.core import npz, parquet
from inertia.core._pandas import parts_from_pandas, stream_to_pandas
from inertia.core._xarray import parts_from_xarray, stream_to_xarray
from inertia.core.channels import Channel
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.intervals import Interval
from inertia.core.parts import StreamParts, check_regular, fits_rate
from inertia.core.stream import SensorStream

BELOW_STREAM = ["inertia.core.channels", "inertia.core.intervals", "inertia.core.parts", "inertia.core.npz",
                "inertia.core.parquet", "inertia.core._pandas", "inertia.core._xarray", "inertia.core.plot"]


@pytest.mark.parametrize("module", BELOW_STREAM)
def test_the_modules_below_the_stream_do_not_load_it(module):
    code = f"import sys, {module}; print('inertia.core.stream' in sys.modules, 'inertia.core.windows' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False"], f"importing {module} loads core.stream/core.windows: {out}"


def _parts() -> StreamParts:
    t = 10.0 + np.arange(6) / 50.0
    acc = np.column_stack([np.linspace(0, 1, 6), np.full(6, np.nan), np.arange(6.0)])
    chans = {"thigh.acc": Channel(acc, "m/s^2", kind="acc"),
             "trial.label": Channel(np.array([0, 0, 1, 1, 2, 2]), kind="label", frame="none")}
    return StreamParts(t, chans, 50.0, (Interval(10.0, 10.04, "walk"), Interval(10.06, 10.1, "sit")),
                       {"subject": "s1", "quirks": ["x"]})


def _same(a: StreamParts | SensorStream, b: StreamParts | SensorStream) -> None:
    assert np.array_equal(a.time, b.time)
    assert a.rate == b.rate and list(a.intervals) == list(b.intervals) and dict(a.metadata) == dict(b.metadata)
    assert list(a.channels) == list(b.channels)
    for nm, ch in a.channels.items():
        other = b.channels[nm]
        assert (ch.unit, ch.frame, ch.components, ch.kind) == (other.unit, other.frame, other.components, other.kind)
        assert ch.data.dtype == other.data.dtype and np.array_equal(ch.data, other.data, equal_nan=True)


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_the_file_modules_write_parts_and_read_parts(tmp_path, suffix):
    mod = npz if suffix == ".npz" else parquet
    parts = _parts()
    mod.write(parts, tmp_path / f"p{suffix}")
    back = mod.read(tmp_path / f"p{suffix}")
    assert isinstance(back, StreamParts)
    _same(parts, back)
    # and the stream's own save/load through them gives the same stream
    s = SensorStream.from_parts(parts)
    assert SensorStream.load(s.save(tmp_path / f"s{suffix}")).equals(s)


def test_the_converters_take_parts_and_return_parts():
    pytest.importorskip("xarray")
    parts = _parts()
    _same(parts, parts_from_pandas(stream_to_pandas(parts)))
    _same(parts, parts_from_xarray(stream_to_xarray(parts)))


def test_public_names_stay_where_they_were():
    from inertia.core import pandas as core_pandas
    from inertia.core import xarray as core_xarray
    from inertia.core.stream import KINDS
    from inertia.core.stream import Channel as StreamChannel
    from inertia.core.stream import Interval as StreamInterval

    assert StreamChannel is Channel and StreamInterval is Interval and "quat" in KINDS
    pytest.importorskip("xarray")
    s = SensorStream.from_parts(_parts())
    assert isinstance(core_pandas.stream_from_pandas(s.to_pandas()), SensorStream)
    assert core_pandas.stream_from_pandas(s.to_pandas()).equals(SensorStream.from_pandas(s.to_pandas()))
    assert core_xarray.stream_from_xarray(s.to_xarray()).equals(s)


@pytest.mark.parametrize("jitter", [2e-4, 1e-3, -5e-4])
def test_one_regularity_rule_for_the_stream_and_its_files(tmp_path, jitter):
    """The stream's constructor and a file's reader refuse the same off-grid times, with the same message."""
    t = np.arange(5) / 100.0
    t[3] += jitter
    assert not fits_rate(t, 100.0)
    with pytest.raises(ValidationError, match="time is not regular at rate 100.0 Hz") as direct:
        check_regular(t, 100.0)
    with pytest.raises(ValidationError, match="not regular") as ctor:
        SensorStream(t, {"a.acc": Channel(np.zeros((5, 3)), "m/s^2", kind="acc")}, rate=100.0)
    assert str(ctor.value) == str(direct.value)
    parts = StreamParts(t, {"a.acc": Channel(np.zeros((5, 3)), "m/s^2", kind="acc")}, 100.0)
    npz.write(parts, tmp_path / "j.npz")  # a file written by another tool could claim any rate
    with pytest.raises(FileFormatError) as exc:
        SensorStream.load(tmp_path / "j.npz")
    assert exc.value.field == "rate" and "j.npz" in str(exc.value) and str(direct.value) in str(exc.value)


def test_a_regular_grid_fits_its_rate():
    for rate in (50.0, 100.0, 1000.0 / 3):
        t = 5.0 + np.arange(1000) / rate
        assert fits_rate(t, rate)
        check_regular(t, rate)
