"""The shared safe-npz reader (issue 12, items 4 and 11): bounded, header-first, CRC-checked, never unpickling.

Each class is tried on several small archives built here, first on :mod:`inertia.core.npzsafe` itself, then on
both readers built on it (``SensorStream.load``, ``Motion.load``), which must give the same guarantees.
"""

from __future__ import annotations

import io
import json
import os
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest

from inertia import Channel, SensorStream
from inertia.body.motion import Motion, example_motion
from inertia.core import npzsafe
from inertia.core.errors import FileFormatError
from inertia.core.npzsafe import open_npz, parse_json


def _npy(arr: np.ndarray, version: tuple[int, int] | None = None) -> bytes:
    b = io.BytesIO()
    np.lib.format.write_array(b, arr, version=version, allow_pickle=True)
    return b.getvalue()


def _lying_npy(shape: tuple[int, ...], n_data: int, descr: str = "<f8") -> bytes:
    b = io.BytesIO()
    np.lib.format.write_array_header_1_0(b, {"descr": descr, "fortran_order": False, "shape": shape})
    return b.getvalue() + b"\0" * n_data


def _zip(path: Path, members: dict[str, bytes], compression: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def _central(raw: bytes, member: str) -> int:
    """Offset of ``member``'s 46-byte entry in the zip's central directory."""
    return raw.find(member.encode(), raw.find(b"PK\x01\x02")) - 46


def _patch(path: Path, member: str, offset: int, value: int, size: int = 4) -> Path:
    """Set a little-endian field of ``member``'s central directory entry (flags at 8, sizes at 20 and 24)."""
    raw = bytearray(path.read_bytes())
    at = _central(bytes(raw), member) + offset
    raw[at : at + size] = value.to_bytes(size, "little")
    path.write_bytes(bytes(raw))
    return path


def _refused(path: Path, call, *words: str, field: str | None = None, **kw) -> FileFormatError:
    with pytest.raises(FileFormatError) as info:
        with open_npz(path, **kw) as z:
            call(z)
    err = info.value
    assert err.path == str(path), err
    for w in words:
        assert w in str(err), str(err)
    if field is not None:
        assert err.field == field, str(err)
    assert "allow_pickle" not in str(err) and "trust" not in str(err)
    return err


# ---- class: what is opened at all -----------------------------------------------------------------------------
def test_only_regular_zip_files_are_opened(tmp_path):
    (tmp_path / "d.npz").mkdir()
    os.mkfifo(tmp_path / "f.npz")  # opening it would block until a writer comes
    (tmp_path / "r.npz").symlink_to("/dev/urandom")  # would never end
    (tmp_path / "g.npz").write_bytes(b"garbage with the right extension")
    np.save(tmp_path / "s.npy", np.arange(3.0))
    (tmp_path / "s.npy").rename(tmp_path / "s.npz")
    cases = {"none.npz": "no such file", "d.npz": "it is a directory", "f.npz": "not a regular file",
             "r.npz": "not a regular file", "g.npz": "not a thing I want: not a readable .npz (zip) archive",
             "s.npz": "not a thing I want: not a readable .npz"}
    for name, words in cases.items():
        _refused(tmp_path / name, lambda z: None, words, what="a thing I want")


# ---- class: the zip directory is checked before any member is opened ---------------------------------------------
def test_a_member_listed_twice_is_refused(tmp_path):
    p = _zip(tmp_path / "a.npz", {"x.npy": _npy(np.zeros(3)), "y.npy": _npy(np.ones(2))})
    for name in ("x.npy", "y.npy"):
        with pytest.warns(UserWarning, match="Duplicate name"), zipfile.ZipFile(p, "a") as zf:
            zf.writestr(name, _npy(np.arange(3.0)))
        _refused(p, lambda z: None, "twice", field=name)
        p = _zip(tmp_path / "b.npz", {"x.npy": _npy(np.zeros(3)), "y.npy": _npy(np.ones(2))})


@pytest.mark.parametrize(("compression", "patch", "words"), [
    (zipfile.ZIP_DEFLATED, (8, 0x1, 2), ["is encrypted"]),
    (zipfile.ZIP_STORED, (8, 0x1, 2), ["is encrypted"]),
    (zipfile.ZIP_BZIP2, None, ["compression method 12", "stored or deflated"]),
    (zipfile.ZIP_LZMA, None, ["compression method 14"]),
])
def test_encrypted_or_foreign_compression_is_refused(tmp_path, compression, patch, words):
    p = _zip(tmp_path / "e.npz", {"x.npy": _npy(np.arange(4.0))}, compression)
    if patch:
        _patch(p, "x.npy", *patch)
    _refused(p, lambda z: z.member("x"), *words, field="x")


@pytest.mark.parametrize(("n", "compression"), [(10**8, zipfile.ZIP_DEFLATED), (4 * 10**8, zipfile.ZIP_DEFLATED),
                                                (10**5, zipfile.ZIP_STORED)])
def test_a_directory_claiming_more_than_the_compression_can_give_is_refused(tmp_path, n, compression):
    """npy header and zip directory agree on a huge size, the compressed data is tiny: refused unread."""
    head = _lying_npy((n,), 0)
    p = _zip(tmp_path / "bomb.npz", {"x.npy": head + b"\0" * 4096}, compression)
    _patch(p, "x.npy", 24, len(head) + 8 * n)
    _refused(p, lambda z: z.member("x", field="the x"), "more than its compression can give", field="the x")


# ---- class: the .npy header is bounded, never unpickled, and agrees with the zip -------------------------------
@pytest.mark.parametrize(("data", "words"), [
    (b"not numpy at all", ["no NUMPY magic"]),
    (b"\x93NUMPY", ["no NUMPY magic"]),
    (b"\x93NUMPY\x03\x00" + b"\0" * 20, ["version (3, 0)"]),
    (b"\x93NUMPY\x01\x00\x10", [".npy header is truncated"]),
    (b"\x93NUMPY\x01\x00" + struct.pack("<H", 100) + b"{", [".npy header is truncated"]),
    (b"\x93NUMPY\x02\x00" + struct.pack("<I", 2**31) + b" " * 16, ["declares 2147483648 bytes"]),
    (b"\x93NUMPY\x02\x00" + struct.pack("<I", 70_000) + b" " * 16, ["declares 70000 bytes"]),
    (_lying_npy((3,), 24).replace(b"'<f8'", b"'<f9'"), ["malformed"]),
    (_lying_npy((3,), 24).replace(b"(3,)", b"(-3,)"), ["malformed"]),
    (b"\x93NUMPY\x01\x00" + struct.pack("<H", 16) + b"__import__('os')", ["malformed"]),
])
def test_malformed_npy_headers_are_refused(tmp_path, data, words):
    _refused(_zip(tmp_path / "h.npz", {"x.npy": data}), lambda z: z.member("x"), *words, field="x")


@pytest.mark.parametrize(("arr", "words"), [
    (np.array([{"a": 1}, None], dtype=object), ["holds Python objects", "never loads"]),
    (np.array([[1, "a"]], dtype=object), ["holds Python objects"]),
    (np.zeros(3, dtype=[("x", "<f8"), ("y", "<i4")]), ["only plain numeric arrays"]),
    (np.zeros(3, dtype=[("x", "<f8", (2,))]), ["only plain numeric arrays"]),
    (np.zeros(3, dtype=np.complex128), ["complex128", "only plain numeric arrays"]),
    (np.array(["ab", "c"]), ["<U2", "only plain numeric arrays"]),
    (np.zeros(3, dtype="V8"), ["only plain numeric arrays"]),
    (np.zeros(3, dtype="M8[s]"), ["datetime64"]),
])
def test_non_numeric_dtypes_are_refused_without_numpys_pickle_hint(tmp_path, arr, words):
    _refused(_zip(tmp_path / "o.npz", {"x.npy": _npy(arr)}), lambda z: z.member("x"), *words, field="x")


def test_kinds_narrow_what_is_accepted(tmp_path):
    p = _zip(tmp_path / "k.npz", {"f.npy": _npy(np.zeros(3)), "i.npy": _npy(np.arange(3))})
    _refused(p, lambda z: z.member("f", kinds="iu"), "holds dtype float64", "only int or uint arrays", field="f")
    with open_npz(p) as z:
        assert z.member("i", kinds="iu").dtype == np.dtype(np.int64)
        assert z.member("f", kinds="f").shape == (3,)


@pytest.mark.parametrize(("data", "words"), [
    (_npy(np.zeros((10, 3))) + b"\0" * 8, ["gives member x.npy 376 bytes", "declares 368"]),
    (_npy(np.zeros((10, 3)))[:-8], ["gives member x.npy 360 bytes", "declares 368"]),
    (_lying_npy((10**11,), 64), ["declares 800000000128", "shape (100000000000,)"]),
    (_lying_npy((2**62, 2**62), 64), ["shape (4611686018427387904, 4611686018427387904)"]),
])
def test_a_member_must_be_the_size_its_header_declares(tmp_path, data, words):
    _refused(_zip(tmp_path / "s.npz", {"x.npy": data}), lambda z: z.member("x"), *words, field="x")


def test_a_missing_member_names_the_members_there(tmp_path):
    p = _zip(tmp_path / "m.npz", {"a.npy": _npy(np.zeros(1)), "b.npy": _npy(np.zeros(1))})
    _refused(p, lambda z: z.member("c"), "member c.npy is missing (members: a.npy, b.npy)", field="c")
    _refused(p, lambda z: z.member("c", field="chan"), "c.npy is missing", field="chan")


# ---- class: a budget bounds what all members together may declare, before anything is read ----------------------
def test_max_bytes_bounds_the_total_declared_across_members(tmp_path, monkeypatch):
    reads: list[str] = []
    real = npzsafe.NpzArchive.read
    monkeypatch.setattr(npzsafe.NpzArchive, "read", lambda self, m: reads.append(m.name) or real(self, m))
    p = _zip(tmp_path / "b.npz", {"a.npy": _npy(np.zeros(100)), "b.npy": _npy(np.zeros(100)),
                                  "c.npy": _npy(np.zeros(100))})
    with open_npz(p, max_bytes=2000) as z:
        assert [z.member(n).nbytes for n in ("a", "b", "a", "b")] == [800] * 4  # a member counts once
        err = _refused(p, lambda z: [z.member(n) for n in ("a", "b", "c")], "declare 2400 bytes",
                       "more than max_bytes=2000", "refused before reading", field="c", max_bytes=2000)
    assert "pass a larger max_bytes" in str(err)
    _refused(p, lambda z: z.member("b"), "more than max_bytes=799", field="b", max_bytes=799)
    assert reads == []


@pytest.mark.parametrize("max_bytes", [-1, 2.5, True, "10"])
def test_max_bytes_must_be_a_count(tmp_path, max_bytes):
    from inertia.core.errors import ValidationError

    p = _zip(tmp_path / "b.npz", {"a.npy": _npy(np.zeros(1))})
    with pytest.raises(ValidationError, match=f"max_bytes must be a whole number of bytes >= 0, got {max_bytes!r}"):
        with open_npz(p, max_bytes=max_bytes):
            pass


def test_the_machine_memory_limit_caps_any_max_bytes(tmp_path, monkeypatch):
    p = _zip(tmp_path / "b.npz", {"a.npy": _npy(np.zeros(1000))})
    monkeypatch.setattr(npzsafe, "memory_limit", lambda: 4000)
    for max_bytes in (None, 10**12):
        _refused(p, lambda z: z.member("a"), "more than this machine's limit of 4000 bytes", field="a",
                 max_bytes=max_bytes)
    with open_npz(p, max_bytes=10**12) as z:  # opening declares nothing yet
        assert "a" in z and "a.npy" not in z and z.names == ("a",) and z.entries == ("a.npy",)


# ---- class: data is read exactly, to the end (CRC), as a writable array -----------------------------------------
@pytest.mark.parametrize("arr", [
    np.arange(12.0).reshape(4, 3),
    np.asfortranarray(np.arange(12.0).reshape(4, 3)),
    np.arange(6, dtype=">i4"),
    np.array([True, False, True]),
    np.zeros((0, 3)),
    np.arange(3 * 10**5, dtype=np.uint8),  # more than one read chunk
    np.float64(2.5),
])
@pytest.mark.parametrize("version", [(1, 0), (2, 0)])
def test_arrays_read_back_exactly_and_writable(tmp_path, arr, version):
    p = _zip(tmp_path / "r.npz", {"x.npy": _npy(arr, version)})
    with open_npz(p) as z:
        back = z.read(z.member("x"))
    assert back.dtype == arr.dtype and back.shape == arr.shape
    np.testing.assert_array_equal(back, arr)
    assert back.flags.writeable and np.isfortran(back) == np.isfortran(arr)


@pytest.mark.parametrize("where", [0.2, 0.6, 0.99])
def test_a_flipped_data_byte_fails_the_crc(tmp_path, where):
    arr = np.arange(500.0)
    p = _zip(tmp_path / "c.npz", {"x.npy": _npy(arr)}, zipfile.ZIP_STORED)
    with zipfile.ZipFile(p) as zf:
        info = zf.getinfo("x.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    raw = bytearray(p.read_bytes())
    raw[start + 128 + int(where * 4000)] ^= 0x04  # inside the data, past the .npy header
    p.write_bytes(bytes(raw))
    _refused(p, lambda z: z.read(z.member("x", field="xs")), "member x.npy is damaged", "CRC", field="xs")


# ---- class: JSON members ----------------------------------------------------------------------------------------
def test_json_members_as_bytes_or_a_string(tmp_path):
    obj = {"format": "x", "n": [1, 2.5, None], "s": "é"}
    text = json.dumps(obj, ensure_ascii=False)
    p = _zip(tmp_path / "j.npz", {"b.npy": _npy(np.frombuffer(text.encode(), np.uint8)),
                                  "s.npy": _npy(np.array(text))})
    with open_npz(p) as z:
        assert z.read_json("b") == obj and z.read_json("s") == obj


@pytest.mark.parametrize(("arr", "words"), [
    (np.frombuffer(b"{oops", np.uint8), ["member h.npy is not valid UTF-8 JSON"]),
    (np.frombuffer(b"\xff\xfe", np.uint8), ["not valid UTF-8 JSON"]),
    (np.frombuffer(b"[" * 100_000 + b"]" * 100_000, np.uint8), ["not valid UTF-8 JSON"]),
    (np.array("{oops"), ["not valid UTF-8 JSON"]),
    (np.zeros(4), ["must be 1-D uint8 bytes or a string holding JSON", "float64"]),
    (np.zeros((2, 2), np.uint8), ["must be 1-D uint8 bytes", "shape (2, 2)"]),
    (np.array(["{}", "{}"]), ["must be 1-D uint8 bytes or a string", "shape (2,)"]),
    (np.array([{"a": 1}], dtype=object), ["holds Python objects"]),
    (np.frombuffer(b" " * 300_000 + b"{}", np.uint8), ["declares 300002 bytes of JSON (at most 300000)"]),
])
def test_bad_json_members_are_refused(tmp_path, arr, words):
    p = _zip(tmp_path / "j.npz", {"h.npy": _npy(arr)})
    _refused(p, lambda z: z.read_json("h", field="header", max_bytes=300_000), *words, field="header")


def test_parse_json_names_the_field():
    assert parse_json("f.json", b'{"a": 1}', field="x") == {"a": 1}
    assert parse_json(None, "[1]", field="x") == [1]
    for raw in (b"{", b"\x80", "nan?", b"[" * 50_000):
        with pytest.raises(FileFormatError, match="the meta is not valid UTF-8 JSON") as ei:
            parse_json("f.json", raw, field="meta", what="the meta")
        assert (ei.value.path, ei.value.field) == ("f.json", "meta")


# ---- both readers stand on it: the same guarantees for stream and motion files ------------------------------------
def _stream_file(tmp_path: Path) -> Path:
    s = SensorStream.regular(10.0, {"a.acc": Channel(np.arange(30.0).reshape(10, 3), "m/s^2", kind="acc")})
    return s.save(tmp_path / "s.npz")


def _motion_file(tmp_path: Path) -> Path:
    return example_motion(6).save(tmp_path / "m.npz")


_READERS = {"stream": (_stream_file, SensorStream.load, "ch0", "a.acc"),
            "motion": (_motion_file, Motion.load, "positions", "positions")}


@pytest.fixture(params=list(_READERS))
def reader(request):
    return _READERS[request.param]


def _rewrite(path: Path, member: str, data: bytes, compression: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    members[f"{member}.npy"] = data
    return _zip(path.with_name("x.npz"), members, compression)


def _load_refused(load, path: Path, *words: str, field: str | None = None) -> None:
    with pytest.raises(FileFormatError) as ei:
        load(path)
    assert ei.value.path == str(path), str(ei.value)
    for w in words:
        assert w in str(ei.value), str(ei.value)
    if field is not None:
        assert ei.value.field == field, str(ei.value)


def test_both_readers_refuse_fifos_and_devices(tmp_path, reader):
    _, load, _, _ = reader
    os.mkfifo(tmp_path / "f.npz")
    (tmp_path / "r.npz").symlink_to("/dev/zero")
    for name in ("f.npz", "r.npz"):
        _load_refused(load, tmp_path / name, "not a regular file")


def test_both_readers_refuse_a_deflate_bomb(tmp_path, reader):
    make, load, member, field = reader
    x = _rewrite(make(tmp_path), member, b"\0" * 100_000)  # compresses to a few hundred bytes ...
    _patch(x, f"{member}.npy", 20, 2)  # ... and the directory says 2 compressed bytes give them all
    _load_refused(load, x, "more than its compression can give", field=field)


def test_both_readers_refuse_repeated_and_encrypted_members(tmp_path, reader):
    make, load, member, field = reader
    p = make(tmp_path)
    with zipfile.ZipFile(p) as zf:
        data = zf.read(f"{member}.npy")
    x = _rewrite(p, member, data)
    _patch(x, f"{member}.npy", 8, 0x1, 2)
    _load_refused(load, x, "is encrypted", field=field)
    x = _rewrite(p, member, data)
    with pytest.warns(UserWarning, match="Duplicate name"), zipfile.ZipFile(x, "a") as zf:
        zf.writestr(f"{member}.npy", data)
    _load_refused(load, x, "twice", field=f"{member}.npy")


def test_both_readers_refuse_pickles_and_complex_numbers(tmp_path, reader):
    make, load, member, field = reader
    p = make(tmp_path)
    _load_refused(load, _rewrite(p, member, _npy(np.array([None] * 3, dtype=object))), "holds Python objects",
                  field=field)
    _load_refused(load, _rewrite(p, member, _npy(np.zeros((10, 3), np.complex128))), "only plain numeric arrays",
                  field=field)
