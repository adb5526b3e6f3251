"""Corrupted stream files are refused with a FileFormatError naming the file, or read back exactly: never as other data.

Compressed members and Parquet data pages carry CRCs and the Parquet header a SHA-256, so a flipped byte must not
load silently as different data. Deterministic (``derandomize=True``) and modest in examples.
"""

import io
import json
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inertia import Channel, Interval, SensorStream
from inertia.core.errors import FileFormatError

pytest.importorskip("pyarrow")

_SETTINGS = settings(max_examples=100, derandomize=True, deadline=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture])


def _stream() -> SensorStream:
    rng = np.random.default_rng(3)
    return SensorStream.regular(10.0, {
        "a.acc": Channel(rng.normal(size=(40, 3)), "m/s^2", kind="acc"),
        "a.phase": Channel(rng.integers(0, 4, 40), kind="label", frame="none"),
        "a.still": Channel(rng.random(40) > 0.5, kind="mask", frame="none"),
    }, t0=1.5, intervals=[Interval(1.6, 2.5, "walk"), Interval(3.0, 3.0, "tap", track="event")],
        metadata={"subject": 7, "source": "fuzz"})


@pytest.fixture(scope="module")
def original():
    return _stream()


@pytest.fixture(scope="module", params=[".npz", ".parquet"])
def valid(request, tmp_path_factory, original):
    p = tmp_path_factory.mktemp("f") / f"s{request.param}"
    original.save(p)
    return request.param, p.read_bytes()


def _corrupt(raw: bytearray, data) -> bytearray:
    op = data.draw(st.sampled_from(["truncate", "flip", "flip_one", "garbage", "append"]))
    if op == "truncate":
        return raw[: data.draw(st.integers(0, len(raw) - 1))]
    if op in ("flip", "flip_one"):
        for _ in range(1 if op == "flip_one" else data.draw(st.integers(2, 20))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] ^= data.draw(st.integers(1, 255))
        return raw
    if op == "append":
        return raw + bytearray(data.draw(st.binary(min_size=1, max_size=64)))
    return bytearray(data.draw(st.binary(max_size=200)))


def _refused_or_equal(p, original) -> str:
    try:
        back = SensorStream.load(p)
    except FileFormatError as exc:
        assert str(p) in str(exc)
        assert "allow_pickle" not in str(exc)
        return "refused"
    assert back.equals(original), "a corrupted file loaded as different data"
    assert back.intervals == original.intervals
    return "equal"


@given(data=st.data())
@_SETTINGS
def test_corrupted_file_is_refused_or_read_exactly(tmp_path, valid, original, data):
    suffix, valid_bytes = valid
    raw = _corrupt(bytearray(valid_bytes), data)
    p = tmp_path / f"c{suffix}"
    p.write_bytes(bytes(raw))
    _refused_or_equal(p, original)


def test_a_flipped_byte_anywhere_in_a_small_file_is_refused_or_harmless(tmp_path, valid, original):
    """Every byte of the file flipped in turn (stride 7 keeps it quick): refused or read exactly, both seen."""
    suffix, valid_bytes = valid
    outcomes = set()
    for i in range(0, len(valid_bytes), 7):
        raw = bytearray(valid_bytes)
        raw[i] ^= 0x5A
        p = tmp_path / f"b{suffix}"
        p.write_bytes(bytes(raw))
        outcomes.add(_refused_or_equal(p, original))
    assert "refused" in outcomes


@given(header=st.dictionaries(st.sampled_from(["format", "version", "rate", "channels", "intervals", "metadata"]),
                              st.one_of(st.none(), st.integers(), st.text(max_size=5),
                                        st.lists(st.integers(), max_size=3),
                                        st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))))
@_SETTINGS
def test_malformed_headers_are_refused_naming_the_field(tmp_path_factory, header):
    header = {"format": "inertia.SensorStream", **header}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, arr in {"header": np.frombuffer(json.dumps(header).encode(), np.uint8),
                          "time": np.arange(3.0), "ch0": np.zeros((3, 3))}.items():
            b = io.BytesIO()
            np.save(b, arr)
            zf.writestr(name + ".npy", b.getvalue())
    p = tmp_path_factory.mktemp("h") / "h.npz"
    p.write_bytes(buf.getvalue())
    # no header drawn here names channel 'ch0' with shape [3, 3]: every one must be refused, naming what is wrong
    with pytest.raises(FileFormatError) as info:
        SensorStream.load(p)
    assert info.value.path == str(p)
    assert info.value.field is not None
