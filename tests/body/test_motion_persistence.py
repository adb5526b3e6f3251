"""Motion.save/load (issue 12 items 3/4/11): a versioned, validated, atomic npz format; corrupted, truncated,
crafted or garbage files end in a FileFormatError naming the file and the field, never in numpy's own errors."""

from __future__ import annotations

import io
import json
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inertia.body.motion import Motion, example_motion
from inertia.core.errors import FileFormatError, ValidationError
from tests.body.test_motion import _write
from tests.io.test_bvh import SIX_CH


def _same(a: Motion, b: Motion) -> None:
    np.testing.assert_array_equal(a.orientations, b.orientations)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.time, b.time)
    assert a.rate == b.rate and a.labels == b.labels and a.source == b.source
    assert a.skeleton.names == b.skeleton.names and a.skeleton.aliases == b.skeleton.aliases
    np.testing.assert_array_equal(a.skeleton.parents, b.skeleton.parents)
    np.testing.assert_allclose(a.skeleton.offsets, b.skeleton.offsets)
    if a.translations is None:
        assert b.translations is None
    else:
        np.testing.assert_array_equal(a.translations, b.translations)


def _members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _rezip(path: Path, members: dict[str, bytes], compress: int = zipfile.ZIP_DEFLATED) -> Path:
    with zipfile.ZipFile(path, "w", compress) as zf:
        for n, b in members.items():
            zf.writestr(n, b)
    return path


def _npy(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, arr, allow_pickle=True)
    return buf.getvalue()


def _header(path: Path) -> dict:
    return json.loads(np.load(path)["header"].tobytes().decode())


def _set_header(path: Path, out: Path, **changes) -> Path:
    members = _members(path)
    head = _header(path)
    head.update(changes)
    members["header.npy"] = _npy(np.frombuffer(json.dumps(head).encode(), dtype=np.uint8))
    return _rezip(out, members)


@pytest.fixture
def saved(tmp_path):
    m = example_motion(12)
    return m, m.save(tmp_path / "m.npz")


def test_round_trip_with_versioned_header(tmp_path, saved):
    m, p = saved
    head = _header(p)
    assert (head["format"], head["version"], head["n_frames"], head["n_segments"]) == ("inertia.Motion", 1, 12, 15)
    assert head["arrays"]["orientations"] == {"shape": [12, 15, 4], "dtype": "<f8"}
    _same(m, Motion.load(p))
    six = Motion.from_bvh(_write(tmp_path, SIX_CH, "six.bvh"))  # with translations and quirks
    assert six.translations is not None
    back = Motion.load(six.save(tmp_path / "six.npz"))
    _same(six, back)
    assert back.metadata["quirks"] == six.metadata["quirks"]


def _save_version_0(m: Motion, path: Path) -> Path:
    """The format ``Motion.save`` wrote before issue 12 (no header member, a JSON string ``info``)."""
    info = {"skeleton": m.skeleton.to_dict(), "rate": m.rate, "source": m.source, "labels": m.labels,
            "metadata": m.metadata}
    arrays = {"orientations": m.orientations, "positions": m.positions, "time": m.time}
    if m.translations is not None:
        arrays["translations"] = m.translations
    with open(path, "wb") as fh:
        np.savez_compressed(fh, info=np.array(json.dumps(info, default=str)), **arrays)
    return path


def test_version_0_files_still_load(tmp_path):
    m = example_motion(9)
    _same(m, Motion.load(_save_version_0(m, tmp_path / "v0.npz")))
    six = Motion.from_bvh(_write(tmp_path, SIX_CH, "six.bvh"))
    _same(six, Motion.load(_save_version_0(six, tmp_path / "v0six.npz")))
    # a version 0 file is validated too: orientations of the wrong shape
    members = _members(tmp_path / "v0.npz")
    members["orientations.npy"] = _npy(np.zeros((9, 14, 4)))
    with pytest.raises(FileFormatError, match=r"orientations must be floats of shape \(9, 15, 4\)") as ei:
        Motion.load(_rezip(tmp_path / "v0bad.npz", members))
    assert ei.value.field == "orientations"


@pytest.mark.parametrize("content", [b"", b"garbage with the right extension" * 10, b"PK\x03\x04" + b"\0" * 100,
                                     b"\x93NUMPY" + b"\0" * 50])
def test_garbage_is_refused(tmp_path, content):
    p = tmp_path / "g.npz"
    p.write_bytes(content)
    with pytest.raises(FileFormatError, match="not an inertia motion file") as ei:
        Motion.load(p)
    assert ei.value.path == str(p)


def test_np_save_output_renamed_npz_and_foreign_npz(tmp_path):
    p = tmp_path / "a.npz"
    with open(p, "wb") as fh:
        np.save(fh, np.arange(10))
    with pytest.raises(FileFormatError, match="not an inertia motion file"):
        Motion.load(p)
    q = tmp_path / "b.npz"
    np.savez(q, x=np.arange(3))
    with pytest.raises(FileFormatError, match=r"no 'header' member \(members: x\)") as ei:
        Motion.load(q)
    assert ei.value.field == "header"


def test_truncated_at_several_points(tmp_path, saved):
    _, p = saved
    raw = p.read_bytes()
    for frac in (0.1, 0.3, 0.5, 0.7, 0.9, 0.99):
        t = tmp_path / f"t{frac}.npz"
        t.write_bytes(raw[: int(len(raw) * frac)])
        with pytest.raises(FileFormatError) as ei:
            Motion.load(t)
        assert ei.value.path == str(t), frac


def test_flipped_data_bytes_fail_the_crc(tmp_path, saved):
    _, p = saved
    with zipfile.ZipFile(p) as zf:
        zi = zf.getinfo("positions.npy")
        start = zi.header_offset + 30 + len(zi.filename) + len(zi.extra)
    raw = bytearray(p.read_bytes())
    for k in (start + zi.compress_size // 3, start + zi.compress_size // 2):
        bad = raw.copy()
        bad[k] ^= 0xFF
        b = tmp_path / f"flip{k}.npz"
        b.write_bytes(bytes(bad))
        with pytest.raises(FileFormatError) as ei:
            Motion.load(b)
        assert ei.value.field == "positions", str(ei.value)


@pytest.mark.parametrize(
    ("changes", "field", "match"),
    [
        ({"format": "inertia.SensorStream"}, "format", "expected 'inertia.Motion'"),
        ({"version": 99}, "version", "unsupported motion file version 99"),
        ({"version": "1"}, "version", "unsupported motion file version '1'"),
        ({"n_frames": 13}, "orientations", r"declares orientations as .*expected shape \[13, 15, 4\]"),
        ({"n_frames": -1}, "n_frames", "n_frames must be an integer >= 0"),
        ({"n_segments": 14}, "n_segments", "header says n_segments 14 but the skeleton has 15"),
        ({"skeleton": {"names": ["a"]}}, "skeleton", "invalid skeleton: KeyError"),
        ({"skeleton": None}, "skeleton", "invalid skeleton"),
        ({"rate": -30}, "rate", "rate must be a positive number"),
        ({"rate": "fast"}, "rate", "rate must be a positive number"),
        ({"labels": [1, 2]}, "labels", "labels has the wrong type"),
        ({"arrays": None}, "arrays", "the header lists no arrays"),
    ],
)
def test_header_is_validated_before_data(tmp_path, saved, changes, field, match):
    _, p = saved
    bad = _set_header(p, tmp_path / "bad.npz", **changes)
    with pytest.raises(FileFormatError, match=match) as ei:
        Motion.load(bad)
    assert (ei.value.path, ei.value.field) == (str(bad), field)


@pytest.mark.parametrize("text", [b"{oops", b"[1, 2]", b"\xff\xfe"])
def test_header_that_is_not_a_json_object(tmp_path, saved, text):
    _, p = saved
    members = _members(p)
    members["header.npy"] = _npy(np.frombuffer(text, dtype=np.uint8))
    with pytest.raises(FileFormatError, match="header.* (is not valid UTF-8 JSON|must be a JSON object)") as ei:
        Motion.load(_rezip(tmp_path / "h.npz", members))
    assert ei.value.field == "header"


def test_member_shapes_and_dtypes_are_checked(tmp_path, saved):
    _, p = saved
    cases = {
        "positions.npy": (np.zeros((12, 15, 4)), "positions", r"positions must be floats of shape \(12, 15, 3\)"),
        "time.npy": (np.arange(12), "time", "time must be floats"),
        "orientations.npy": (np.zeros((12, 15, 4), dtype="U1"), "orientations", "only plain numeric arrays"),
    }
    for member, (arr, field, match) in cases.items():
        members = _members(p)
        members[member] = _npy(arr)
        with pytest.raises(FileFormatError, match=match) as ei:
            Motion.load(_rezip(tmp_path / f"{field}.npz", members))
        assert ei.value.field == field
    members = _members(p)
    del members["time.npy"]
    with pytest.raises(FileFormatError, match=r"member time\.npy is missing") as ei:
        Motion.load(_rezip(tmp_path / "missing.npz", members))
    assert ei.value.field == "time"


def test_pickled_members_are_refused_without_numpys_hint(tmp_path, saved):
    _, p = saved
    for member in ("orientations.npy", "header.npy"):
        members = _members(p)
        members[member] = _npy(np.array([{"a": 1}, None], dtype=object))
        with pytest.raises(FileFormatError, match="holds Python objects") as ei:
            Motion.load(_rezip(tmp_path / "obj.npz", members))
        assert "allow_pickle" not in str(ei.value) and "trust" not in str(ei.value)
        assert ei.value.field == member[:-4]


def _lying_npy(shape: tuple[int, ...], n_data: int) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buf.getvalue() + b"\0" * n_data


@pytest.mark.parametrize("shape", [(10**11, 15, 4), (12, 15, 10**9), (2**62, 2**62, 4)])
def test_huge_declared_shapes_are_refused_before_allocating(tmp_path, saved, shape):
    _, p = saved
    members = _members(p)
    members["orientations.npy"] = _lying_npy(shape, 64)
    with pytest.raises(FileFormatError) as ei:
        Motion.load(_rezip(tmp_path / "huge.npz", members))
    assert ei.value.field == "orientations"
    # the same when the header agrees with the lie: refused on the archive's sizes
    head = _header(p)
    head["n_frames"] = shape[0]
    head["arrays"]["orientations"]["shape"] = list(shape)
    members["header.npy"] = _npy(np.frombuffer(json.dumps(head).encode(), dtype=np.uint8))
    with pytest.raises(FileFormatError, match="zip directory gives|floats of shape|declares orientations") as ei:
        Motion.load(_rezip(tmp_path / "huge2.npz", members))


def _patch_central_size(raw: bytes, member: str, size: int) -> bytes:
    """Set ``member``'s uncompressed size in the zip's central directory (offset 24 of its 46-byte entry)."""
    b = bytearray(raw)
    pos = b.find(member.encode(), b.find(b"PK\x01\x02"))
    b[pos - 46 + 24 : pos - 46 + 28] = size.to_bytes(4, "little")
    return bytes(b)


@pytest.mark.parametrize("n", [10**6, 8 * 10**6])
def test_zip_directory_that_claims_more_than_deflate_can_give(tmp_path, saved, n):
    """Header, .npy header and zip directory agree on a huge orientations member whose compressed data is tiny:
    refused on the deflate ratio before anything is allocated."""
    _, p = saved
    members = _members(p)
    head = _header(p)
    head["n_frames"] = n
    for k, width in (("orientations", 4), ("positions", 3)):
        head["arrays"][k]["shape"] = [n, 15, width]
    head["arrays"]["time"]["shape"] = [n]
    members["header.npy"] = _npy(np.frombuffer(json.dumps(head).encode(), dtype=np.uint8))
    lie = _lying_npy((n, 15, 4), 4096)
    members["orientations.npy"] = lie
    bomb = _rezip(tmp_path / "bomb.npz", members)
    bomb.write_bytes(_patch_central_size(bomb.read_bytes(), "orientations.npy", len(lie) - 4096 + 8 * n * 60))
    with pytest.raises(FileFormatError, match="more than its compression can give") as ei:
        Motion.load(bomb)
    assert ei.value.field == "orientations" and ei.value.path == str(bomb)


def test_max_bytes_bounds_what_a_consistent_file_may_ask(tmp_path):
    m = example_motion(200)
    p = m.save(tmp_path / "m.npz")
    with pytest.raises(FileFormatError, match="more than max_bytes=100000") as ei:
        Motion.load(p, max_bytes=100_000)
    assert ei.value.field in ("positions", "time", "orientations")
    _same(m, Motion.load(p, max_bytes=10**7))


def test_time_not_increasing_is_refused(tmp_path, saved):
    _, p = saved
    for t in (np.zeros(12), np.r_[np.arange(11.0), np.inf]):
        members = _members(p)
        members["time.npy"] = _npy(t)
        with pytest.raises(FileFormatError, match="time must be finite and strictly increasing") as ei:
            Motion.load(_rezip(tmp_path / "t.npz", members))
        assert ei.value.field == "time"


# --- writing: atomic, checked first ---------------------------------------------------------------------------

def test_save_to_a_missing_folder_is_refused_first(tmp_path):
    m = example_motion(5)
    with pytest.raises(ValidationError, match="does not exist"):
        m.save(tmp_path / "nodir" / "m.npz")
    with pytest.raises(ValidationError, match="is a folder"):
        m.save(tmp_path)


def test_failed_save_keeps_the_old_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    m = example_motion(5)
    p = m.save(tmp_path / "m.npz")
    before = p.read_bytes()

    def boom(fh, **arrays):
        fh.write(b"half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(OSError, match="no space left"):
        example_motion(7).save(p)
    assert p.read_bytes() == before and sorted(x.name for x in tmp_path.iterdir()) == ["m.npz"]
    monkeypatch.setattr(np, "savez_compressed", lambda fh, **a: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        example_motion(7).save(p)
    assert p.read_bytes() == before and sorted(x.name for x in tmp_path.iterdir()) == ["m.npz"]


def test_concurrent_saves_leave_one_complete_file(tmp_path):
    motions = [example_motion(10 + k) for k in range(4)]
    p = tmp_path / "same.npz"
    errors: list[BaseException] = []

    def save(m: Motion) -> None:
        try:
            for _ in range(3):
                m.save(p)
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=save, args=(m,)) for m in motions]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    back = Motion.load(p)
    assert any(back.n_frames == m.n_frames for m in motions)
    _same(next(m for m in motions if m.n_frames == back.n_frames), back)
    assert [x.name for x in tmp_path.iterdir()] == ["same.npz"]


_FUZZ_MOTION = example_motion(6)
_FUZZ_BYTES: list[bytes] = []


def _fuzz_original(tmp: Path) -> bytes:
    if not _FUZZ_BYTES:
        _FUZZ_BYTES.append(_FUZZ_MOTION.save(tmp / "orig.npz").read_bytes())
    return _FUZZ_BYTES[0]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(["truncate", "flip", "zero", "insert"]), pos=st.floats(0, 1), byte=st.integers(1, 255))
def test_fuzz_corrupted_motion_files_are_refused_or_read_exactly(tmp_path, kind, pos, byte):
    """Any corruption ends in a FileFormatError naming the file, or (a byte no reader uses, e.g. a zip time stamp)
    in exactly the motion that was saved: never in a different motion or another exception."""
    raw = bytearray(_fuzz_original(tmp_path))
    k = int(pos * (len(raw) - 1))
    if kind == "truncate":
        raw = raw[:k]
    elif kind == "flip":
        raw[k] ^= byte
    elif kind == "zero":
        raw[k : k + 8] = b"\0" * len(raw[k : k + 8])
    else:
        raw[k:k] = bytes([byte]) * 4
    p = tmp_path / "fuzz.npz"
    p.write_bytes(bytes(raw))
    try:
        back = Motion.load(p)
    except FileFormatError as exc:
        assert exc.path == str(p)
        assert "allow_pickle" not in str(exc)
        return
    _same(_FUZZ_MOTION, back)
