"""Stream files (issue 12, items 4 and 11): validated before reading, bounded, CRC-checked, written atomically.

Each class of defect is tried on several small fixtures built here: foreign files, declared sizes beyond memory,
non-numeric dtypes, members that disagree with the header, a malformed header (the schema shared by ``.npz`` and
``.parquet``), bad time, bad Parquet columns, flipped bytes, and concurrent or failing writes.
"""

from __future__ import annotations

import errno
import io
import json
import multiprocessing
import os
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest

from inertia import Channel, Interval, SensorStream
from inertia.core import npz, npzsafe
from inertia.core.errors import FileFormatError, ValidationError

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")


def _stream(n: int = 10, seed: int = 0) -> SensorStream:
    rng = np.random.default_rng(seed)
    return SensorStream.regular(10.0, {
        "a.acc": Channel(rng.normal(size=(n, 3)), "m/s^2", kind="acc"),
        "a.phase": Channel(rng.integers(0, 3, n), kind="label", frame="none"),
    }, intervals=[Interval(0.1, 0.5, "walk")], metadata={"seed": seed})


def _npy(arr: np.ndarray, **kw) -> bytes:
    b = io.BytesIO()
    np.save(b, arr, **kw)
    return b.getvalue()


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {i.filename: zf.read(i) for i in zf.infolist()}


def _header(path: Path) -> dict:
    return json.loads(bytes(np.load(io.BytesIO(_members(path)["header.npy"]))).decode())


def _zip(path: Path, members: dict[str, bytes], compression: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def _npz_with(tmp_path: Path, header: dict | None = None, name: str = "m.npz", **members: bytes) -> Path:
    """A saved stream's npz with the header and/or some members (``ch0=...``; ``evil=...`` adds one) replaced."""
    src = _stream().save(tmp_path / "src.npz")
    ms = _members(src)
    if header is not None:
        ms["header.npy"] = _npy(np.frombuffer(json.dumps(header).encode(), np.uint8))
    for k, v in members.items():
        ms[f"{k}.npy"] = v
    return _zip(tmp_path / name, ms)


def _parquet_with(tmp_path: Path, header: dict | None = None, table=None, name: str = "m.parquet") -> Path:
    """A saved stream's Parquet with the inertia header and/or the table replaced (no checksum: as older files)."""
    src = _stream().save(tmp_path / "src.parquet")
    t = pq.read_table(src) if table is None else table
    meta = pq.read_schema(src).metadata[b"inertia"] if header is None else json.dumps(header).encode()
    out = tmp_path / name
    pq.write_table(t.replace_schema_metadata({b"inertia": meta}), out)
    return out


def _refused(path: Path, *words: str, field: str | None = None) -> FileFormatError:
    with pytest.raises(FileFormatError) as info:
        SensorStream.load(path)
    err = info.value
    msg = str(err)
    assert err.path == str(path) and str(path) in msg
    for w in words:
        assert w in msg, msg
    if field is not None:
        assert err.field == field, msg
    assert "allow_pickle" not in msg and "trust" not in msg
    return err


# ---- class: not a stream file at all --------------------------------------------------------------------------
@pytest.mark.parametrize(("make", "words"), [
    (lambda p: np.save(open(p, "wb"), np.arange(3.0)), ["not a readable .npz"]),  # np.save output renamed .npz
    (lambda p: p.write_bytes(b""), ["not a readable .npz"]),
    (lambda p: p.write_text("time,acc\n0,1\n"), ["not a readable .npz"]),
    (lambda p: np.savez(p, time=np.arange(3.0)), ["no header member", "time.npy"]),
    (lambda p: np.savez(p, header=np.array([{"x": 1}], dtype=object)), ["holds Python objects", "never loads"]),
    (lambda p: np.savez(p, header=np.zeros(3)), ["must be 1-D uint8 bytes or a string holding JSON"]),
    (lambda p: np.savez(p, header=np.frombuffer(b"{oops", np.uint8)), ["not valid UTF-8 JSON"]),
])
def test_foreign_npz_files_are_refused_naming_the_file(tmp_path, make, words):
    p = tmp_path / "x.npz"
    make(p)
    _refused(p, *words)


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_missing_file_folder_fifo_and_device_are_refused_without_blocking(tmp_path, suffix):
    _refused(tmp_path / f"none{suffix}", "no such file")
    d = tmp_path / f"dir{suffix}"
    d.mkdir()
    _refused(d, "it is a directory")
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)  # opening it for reading would block until a writer comes
    _refused(fifo, "not a regular file")
    dev = tmp_path / f"random{suffix}"
    dev.symlink_to("/dev/urandom")  # would never end
    _refused(dev, "not a regular file")


# ---- class: what a file declares is bounded and checked before any data is read ---------------------------------
@pytest.fixture
def data_reads(monkeypatch):
    """The fields whose data members were read."""
    seen: list[str] = []
    real = npzsafe.NpzArchive.read

    def spy(self, m):
        seen.append(m.field)
        return real(self, m)

    monkeypatch.setattr(npzsafe.NpzArchive, "read", spy)
    return seen


@pytest.mark.parametrize(("acc_shape", "phase_shape", "field", "words"), [
    ([10**11, 3], [10**11], "channels", ["refused before reading", "bytes"]),
    ([10, 10**12], [10], "channels", ["refused before reading", "bytes"]),
    ([2**62, 2**62], [2**62], "channels", ["refused before reading"]),
    ([10, 3], [10**11], "a.phase", ["declares 100000000000 samples, the channels before it 10"]),
])
def test_huge_shapes_in_the_header_are_refused_before_reading(tmp_path, data_reads, acc_shape, phase_shape, field,
                                                               words):
    h = _header(_stream().save(tmp_path / "s.npz"))
    h["channels"]["a.acc"].update(shape=acc_shape, components=[])
    h["channels"]["a.phase"]["shape"] = phase_shape
    _refused(_npz_with(tmp_path, h), *words, field=field)
    assert data_reads == ["header"]


@pytest.mark.parametrize(("member", "field"), [("ch0", "a.acc"), ("time", "time"), ("ch1", "a.phase")])
def test_huge_member_shapes_are_refused_before_reading(tmp_path, data_reads, member, field):
    src = _members(_stream().save(tmp_path / "s.npz"))[f"{member}.npy"]
    shape = b"(10, 3)" if member == "ch0" else b"(10,)"
    assert shape in src
    forged = src.replace(shape, shape.replace(b"10", b"100000000000"))  # same header length (numpy pads it)
    _refused(_npz_with(tmp_path, **{member: forged}), f"zip directory gives member {member}.npy", field=field)
    assert data_reads == ["header"]


def test_a_consistent_file_beyond_the_memory_limit_is_refused_unread(tmp_path, monkeypatch, data_reads):
    """2 MB of zeros, compressed to a few KB, with header and members agreeing: refused by the size bound alone."""
    s = SensorStream.regular(100.0, {"a.acc": Channel(np.zeros((87_000, 3)), "m/s^2", kind="acc")})
    p = s.save(tmp_path / "zeros.npz")
    assert p.stat().st_size < 250_000  # the zeros take ~2 KB, the time stamps the rest
    monkeypatch.setattr(npz, "memory_limit", lambda: 1 << 20)
    _refused(p, "refused before reading", "limit")
    assert data_reads == ["header"]
    monkeypatch.setattr(npz, "memory_limit", lambda: 1 << 30)
    assert SensorStream.load(p).equals(s)


@pytest.mark.parametrize("hlen", [2**31, 70_000])
def test_npy_header_lengths_are_bounded(tmp_path, hlen):
    forged = b"\x93NUMPY\x02\x00" + struct.pack("<I", hlen) + b" " * 16
    _refused(_npz_with(tmp_path, ch0=forged), "header declares", field="a.acc")


# ---- class: only plain numeric dtypes, matching the channel kind ------------------------------------------------
@pytest.mark.parametrize("arr", [
    np.array([{"a": 1}] * 10, dtype=object),
    np.array(["abc"] * 10),
    np.zeros(10, dtype=[("x", "<f8"), ("y", "<f8")]),
    np.zeros((10, 3), dtype=np.complex128),
    np.zeros((10, 3), dtype="V8"),
])
def test_non_numeric_members_are_refused_without_a_pickle_hint(tmp_path, arr):
    _refused(_npz_with(tmp_path, ch0=_npy(arr, allow_pickle=True)), "only plain numeric arrays", field="a.acc")


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
@pytest.mark.parametrize(("channel", "dtype", "words"), [
    ("a.acc", "|O", ["does not fit kind 'acc'"]),
    ("a.acc", "<U3", ["does not fit kind 'acc'"]),
    ("a.acc", "<f4", ["does not fit kind 'acc'", "float64"]),
    ("a.phase", "<f8", ["does not fit kind 'label'", "int64"]),
    ("a.acc", "foo", ["not a numpy type"]),
    ("a.acc", "[('x', '<f8')]", ["short numpy type string"]),
    ("a.acc", 8, ["short numpy type string"]),
])
def test_header_dtypes_must_be_the_kinds_numeric_type(tmp_path, suffix, channel, dtype, words):
    h = _header(_stream().save(tmp_path / "s.npz"))
    h["channels"][channel]["dtype"] = dtype
    p = _npz_with(tmp_path, h) if suffix == ".npz" else _parquet_with(tmp_path, h)
    _refused(p, *words, field=channel)


# ---- class: members must be exactly what the header declares ---------------------------------------------------
@pytest.mark.parametrize(("members", "field", "words"), [
    ({"ch0": _npy(np.zeros((10, 2)))}, "a.acc", ["shape (10, 2)", "declares"]),
    ({"ch0": _npy(np.zeros((10, 3), np.int64))}, "a.acc", ["int64"]),
    ({"ch1": _npy(np.zeros(10))}, "a.phase", ["float64"]),
    ({"time": _npy(np.arange(12.0))}, "time", ["12 samples"]),
    ({"time": _npy(np.arange(10))}, "time", ["float64"]),
    ({"time": _npy(np.zeros((10, 1)))}, "time", ["1-D"]),
    ({"ch0": _npy(np.zeros((10, 3))) + b"\0" * 8}, "a.acc",
     ["zip directory gives member ch0.npy 376 bytes", "declares 368"]),
    ({"evil": _npy(np.zeros(3))}, "evil.npy", ["unexpected member", "not read"]),
    ({"ch2": _npy(np.zeros(10))}, "ch2.npy", ["unexpected member"]),
])
def test_members_disagreeing_with_the_header_are_refused(tmp_path, data_reads, members, field, words):
    _refused(_npz_with(tmp_path, **members), *words, field=field)
    assert data_reads == ["header"]  # nothing but the header was read


def test_missing_and_repeated_members_are_refused(tmp_path):
    ms = _members(_stream().save(tmp_path / "s.npz"))
    for drop, field in (("ch1.npy", "ch1"), ("time.npy", "time")):
        _refused(_zip(tmp_path / "d.npz", {k: v for k, v in ms.items() if k != drop}), "member missing", field=field)
    with pytest.warns(UserWarning, match="Duplicate name"):
        _zip(tmp_path / "r.npz", {**ms, "dup": b""})
        with zipfile.ZipFile(tmp_path / "r.npz", "a") as zf:
            zf.writestr("ch0.npy", ms["ch0.npy"])
    _refused(tmp_path / "r.npz", "twice", field="ch0.npy")


# ---- class: the header schema (one validation for both formats) ------------------------------------------------
def _set(key, value):
    def edit(h):
        h[key] = value
    return edit


def _chan(key, value, channel="a.acc"):
    def edit(h):
        h["channels"][channel][key] = value
    return edit


_HEADER_CASES = [
    (lambda h: h.pop("rate"), "header", ["no 'rate'"]),
    (lambda h: h.pop("channels"), "header", ["no 'channels'"]),
    (_set("extra", 1), "header", ["unexpected header key 'extra'"]),
    (_set("format", "other"), "format", ["not an inertia stream header"]),
    (_set("version", 2), "version", ["unsupported format version 2"]),
    (_set("version", "1"), "version", ["unsupported format version '1'"]),
    (_set("version", True), "version", ["unsupported format version True"]),
    (_set("rate", -10.0), "rate", ["positive number of Hz"]),
    (_set("rate", "10"), "rate", ["positive number of Hz"]),
    (_set("rate", True), "rate", ["positive number of Hz"]),
    (_set("rate", 10**400), "rate", ["positive number of Hz"]),
    (_set("rate", 20.0), "rate", ["not regular at rate 20"]),
    (_set("channels", []), "channels", ["JSON object"]),
    (lambda h: h["channels"].update({"bad name": h["channels"].pop("a.acc")}), "channels", ["'bad name'"]),
    (_chan("kind", "acceleration"), "a.acc", ["kind 'acceleration'"]),
    (_chan("unit", "furlong/fortnight"), "a.acc", ["unit"]),
    (_chan("unit", 3), "a.acc", ["unit must be a string"]),
    (_chan("frame", ""), "a.acc", ["frame"]),
    (_chan("components", ["x", "y"]), "a.acc", ["2 components for a channel of width 3"]),
    (_chan("components", "xyz"), "a.acc", ["list of strings"]),
    (_chan("shape", [10, 3, 1]), "a.acc", ["shape must be"]),
    (_chan("shape", [-10, 3]), "a.acc", ["shape must be"]),
    (_chan("shape", [10.0, 3]), "a.acc", ["shape must be"]),
    (_chan("shape", [9], "a.phase"), "a.phase", ["declares 9 samples"]),
    (lambda h: h["channels"]["a.acc"].pop("unit"), "a.acc", ["no 'unit'"]),
    (_set("intervals", {}), "intervals", ["JSON list"]),
    (_set("intervals", [{"start": "0", "stop": 1, "label": "x"}]), "intervals[0]", ["start must be a finite number"]),
    (_set("intervals", [{"start": 2.0, "stop": 1.0, "label": "x"}]), "intervals[0]", ["start <= stop"]),
    (_set("intervals", [{"start": 0, "stop": 10**400, "label": "x"}]), "intervals[0]", ["stop must be a finite"]),
    (_set("intervals", [{"start": 0, "stop": 1}]), "intervals[0]", ["needs a label"]),
    (_set("intervals", [{"start": 0, "stop": 1, "label": 5}]), "intervals[0]", ["label must be a string"]),
    (_set("metadata", [1, 2]), "metadata", ["metadata must be a JSON object"]),
]


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
@pytest.mark.parametrize(("edit", "field", "words"), _HEADER_CASES)
def test_malformed_headers_are_refused_naming_the_field(tmp_path, suffix, edit, field, words):
    h = _header(_stream().save(tmp_path / "s.npz"))
    edit(h)
    p = _npz_with(tmp_path, h) if suffix == ".npz" else _parquet_with(tmp_path, h)
    _refused(p, *words, field=field)


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_header_json_is_parsed_inside_the_error_handling(tmp_path, suffix):
    for k, raw in enumerate([b"{oops", b"\xff\xfe", b"[1, 2]", b"[" * 100_000 + b"]" * 100_000, b"null"]):
        if suffix == ".npz":
            p = _npz_with(tmp_path, name=f"j{k}.npz", header=None)
            ms = _members(p)
            ms["header.npy"] = _npy(np.frombuffer(raw, np.uint8))
            p = _zip(p, ms)
            field = "header"
        else:
            src = _stream().save(tmp_path / "s.parquet")
            p = tmp_path / f"j{k}.parquet"
            pq.write_table(pq.read_table(src).replace_schema_metadata({b"inertia": raw}), p)
            field = "inertia"
        err = _refused(p)
        assert err.field in (field, "header")


def test_a_header_is_refused_when_its_checksum_differs(tmp_path):
    src = _stream().save(tmp_path / "s.parquet")
    meta = pq.read_schema(src).metadata
    h = json.loads(meta[b"inertia"])
    h["intervals"][0]["label"] = "run"  # valid, but not what was written
    t = pq.read_table(src).replace_schema_metadata({b"inertia": json.dumps(h).encode(),
                                                    b"inertia.sha256": meta[b"inertia.sha256"]})
    pq.write_table(t, tmp_path / "x.parquet")
    _refused(tmp_path / "x.parquet", "SHA-256", field="inertia")


# ---- class: time must be float64, 1-D, finite and strictly increasing ------------------------------------------
@pytest.mark.parametrize(("time", "words"), [
    (np.r_[0.0, 0.1, np.nan, *np.arange(3, 10) / 10], ["finite", "sample 2"]),
    (np.r_[0.0, 0.1, np.inf, *np.arange(3, 10) / 10], ["finite", "sample 2"]),
    (np.r_[0.0, 0.2, 0.1, *np.arange(3, 10) / 10], ["strictly increasing", "sample 2"]),
    (np.r_[0.0, 0.1, 0.1, *np.arange(3, 10) / 10], ["strictly increasing", "sample 2"]),
])
@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_bad_time_is_refused(tmp_path, suffix, time, words):
    if suffix == ".npz":
        p = _npz_with(tmp_path, time=_npy(time))
    else:
        src = _stream().save(tmp_path / "s.parquet")
        p = _parquet_with(tmp_path, table=pq.read_table(src).set_column(0, "time", pa.array(time)))
    _refused(p, *words, field="time")


# ---- class: Parquet columns are typed and complete ------------------------------------------------------------
def _table(tmp_path: Path):
    return pq.read_table(_stream().save(tmp_path / "s.parquet"))


@pytest.mark.parametrize(("change", "field", "words"), [
    (lambda t: t.set_column(0, "time", pa.array([str(x) for x in t["time"].to_pylist()])), "time",
     ["Arrow type string", "expected double"]),
    (lambda t: t.set_column(0, "time", pa.array(np.arange(10))), "time", ["Arrow type int64"]),
    (lambda t: t.set_column(1, "a.acc[x]", pa.array([str(x) for x in t["a.acc[x]"].to_pylist()])), "a.acc[x]",
     ["channel 'a.acc'", "string"]),
    (lambda t: t.set_column(4, "a.phase", pa.array(np.zeros(10))), "a.phase", ["double", "expected int64"]),
    (lambda t: t.drop_columns(["a.acc[y]"]), "a.acc[y]", ["missing column"]),
    (lambda t: t.append_column("extra", pa.array(np.zeros(10))), "extra", ["unexpected column"]),
    (lambda t: t.append_column("__index_level_0__", pa.array(np.arange(10))), "__index_level_0__",
     ["unexpected column"]),
    (lambda t: t.set_column(1, "a.acc[x]", pa.array([None] + t["a.acc[x]"].to_pylist()[1:], pa.float64())),
     "a.acc[x]", ["1 null values"]),
    (lambda t: t.set_column(0, "time", pa.array([None] + t["time"].to_pylist()[1:], pa.float64())),
     "time", ["1 null values"]),
    (lambda t: t.slice(0, 8), "channels", ["8 rows", "10 samples"]),
])
def test_parquet_columns_must_match_the_header(tmp_path, change, field, words):
    _refused(_parquet_with(tmp_path, table=change(_table(tmp_path))), *words, field=field)


def test_parquet_without_an_inertia_header_is_refused(tmp_path):
    pq.write_table(pa.table({"time": np.arange(3.0)}), tmp_path / "g.parquet")
    _refused(tmp_path / "g.parquet", "no inertia header", field="schema metadata")
    (tmp_path / "h.parquet").write_bytes(b"PAR1 not really PAR1")
    _refused(tmp_path / "h.parquet", "not a readable Parquet file")


# ---- class: a flipped data byte is refused (CRC), never read as other data ---------------------------------------
@pytest.mark.parametrize(("member", "field"), [("time.npy", "time"), ("ch0.npy", "a.acc"), ("ch1.npy", "a.phase")])
def test_a_flipped_byte_in_a_stored_member_fails_its_crc(tmp_path, member, field):
    """Stored (uncompressed) members: only the CRC-32 can tell, and it is checked."""
    ms = _members(_stream().save(tmp_path / "s.npz"))
    p = _zip(tmp_path / "stored.npz", ms, zipfile.ZIP_STORED)
    assert SensorStream.load(p).equals(_stream())
    raw = bytearray(p.read_bytes())
    with zipfile.ZipFile(p) as zf:
        info = zf.getinfo(member)
    data_start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw[data_start + info.file_size - 3] ^= 0x01  # inside the array data, past the .npy header
    p.write_bytes(bytes(raw))
    _refused(p, "CRC", field=field)


@pytest.mark.parametrize("column", ["time", "a.acc[y]"])
def test_a_flipped_byte_in_a_parquet_data_page_is_refused(tmp_path, column):
    s = SensorStream.regular(10.0, {"a.acc": Channel(np.arange(3000.0).reshape(1000, 3), "m/s^2", kind="acc")})
    p = s.save(tmp_path / "s.parquet")
    md = pq.ParquetFile(p).metadata.row_group(0)
    col = next(md.column(i) for i in range(md.num_columns) if md.column(i).path_in_schema == column)
    raw = bytearray(p.read_bytes())
    start = col.data_page_offset
    raw[start + col.total_compressed_size - 5] ^= 0x10
    p.write_bytes(bytes(raw))
    _refused(p)


# ---- writes: atomic, concurrent-safe, nothing left behind ------------------------------------------------------
def _save_loop(path: str, seed: int, rounds: int) -> None:
    s = _stream(n=3000, seed=seed)
    for _ in range(rounds):
        s.save(path)


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_concurrent_saves_leave_one_complete_file(tmp_path, suffix):
    path = tmp_path / f"c{suffix}"
    candidates = [_stream(n=3000, seed=seed) for seed in (1, 2)]
    ctx = multiprocessing.get_context("spawn")  # no fork of a process holding pyarrow's threads
    procs = [ctx.Process(target=_save_loop, args=(str(path), seed, 15)) for seed in (1, 2)]
    for pr in procs:
        pr.start()
    reads = 0
    while any(pr.is_alive() for pr in procs):
        if path.exists():  # a reader during the writes always sees one whole file
            back = SensorStream.load(path)
            assert any(back.equals(c) for c in candidates)
            reads += 1
    for pr in procs:
        pr.join(60)
        assert pr.exitcode == 0
    back = SensorStream.load(path)
    assert any(back.equals(c) for c in candidates)
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary file left


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_enospc_leaves_the_old_file_and_no_temp_file(tmp_path, monkeypatch, suffix):
    old = _stream(seed=1)
    path = old.save(tmp_path / f"s{suffix}")

    def full_disk(*args, **kwargs):
        next(a for a in args if hasattr(a, "write")).write(b"partial bytes ...")
        raise OSError(errno.ENOSPC, "No space left on device")

    if suffix == ".npz":
        monkeypatch.setattr(np, "savez_compressed", full_disk)
    else:
        monkeypatch.setattr(pq, "write_table", full_disk)
    with pytest.raises(OSError, match="no space left") as info:
        _stream(seed=2).save(path)
    assert info.value.errno == errno.ENOSPC and str(path) in str(info.value)
    monkeypatch.undo()
    assert SensorStream.load(path).equals(old)
    assert sorted(os.listdir(tmp_path)) == [path.name]


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_saving_into_a_missing_or_wrong_place_names_the_path(tmp_path, suffix):
    s = _stream()
    target = tmp_path / "nodir" / f"x{suffix}"
    with pytest.raises(ValidationError, match="does not exist") as info:
        s.save(target)
    assert str(target) in str(info.value)
    (tmp_path / f"d{suffix}").mkdir()
    with pytest.raises(ValidationError, match="is a folder"):
        s.save(tmp_path / f"d{suffix}")
    with pytest.raises(ValidationError, match=r"\.npz or \.parquet"):
        s.save(tmp_path / "x.csv")
    assert sorted(os.listdir(tmp_path)) == [f"d{suffix}"]


@pytest.mark.parametrize("suffix", [".npz", ".parquet"])
def test_round_trip_of_edge_shapes(tmp_path, suffix):
    """Empty, one-sample, Fortran-ordered, irregular and channel-less streams read back equal."""
    f = np.asfortranarray(np.arange(12.0).reshape(4, 3))
    cases = [
        SensorStream(np.zeros(0), {"a.acc": Channel(np.zeros((0, 3)), "m/s^2", kind="acc")}),
        SensorStream(np.array([2.5]), {"a.x": Channel(np.array([np.nan]), "m")}),
        SensorStream(np.array([0.0, 0.3, 0.4, 1.0]), {"a.acc": Channel(f, "g", kind="acc")}),
        SensorStream(np.arange(5.0), {}, metadata={"note": "no channels"}),
        SensorStream.regular(50.0, {"a.still": Channel(np.array([True, False, True]), kind="mask", frame="none")}),
    ]
    for k, s in enumerate(cases):
        back = SensorStream.load(s.save(tmp_path / f"e{k}{suffix}"))
        assert back.equals(s), k
