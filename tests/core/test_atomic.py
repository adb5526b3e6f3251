"""Atomic writes: a unique temp file beside the target, replaced in one step, removed on every error path."""

import errno
import multiprocessing as mp

import pytest

from inertia.core import atomic
from inertia.core.errors import ValidationError


def test_write_text_replaces_and_leaves_no_temp(tmp_path):
    p = tmp_path / "out.json"
    p.write_text("old")
    atomic.write_text(p, "new")
    assert p.read_text() == "new"
    assert [q.name for q in tmp_path.iterdir()] == ["out.json"]


def test_error_inside_keeps_old_file_and_removes_temp(tmp_path):
    p = tmp_path / "out.bin"
    p.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic.atomic_write(p) as fh:
        fh.write(b"partial")
        raise RuntimeError("boom")
    assert p.read_bytes() == b"old"
    assert [q.name for q in tmp_path.iterdir()] == ["out.bin"]


def test_enospc_is_named_and_cleaned(tmp_path):
    p = tmp_path / "full.bin"
    with pytest.raises(OSError, match="full.bin.*no space left") as info, atomic.atomic_write(p) as fh:
        fh.write(b"x")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert info.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_for_libraries_that_need_a_name(tmp_path):
    p = tmp_path / "f.txt"
    with atomic.atomic_path(p) as tmp:
        assert tmp.parent == tmp_path and tmp != p
        tmp.write_text("hello")
    assert p.read_text() == "hello"
    assert [q.name for q in tmp_path.iterdir()] == ["f.txt"]


@pytest.mark.parametrize("make", ["missing_dir", "is_dir", "parent_is_file"])
def test_check_writable_refuses_with_the_path(tmp_path, make):
    if make == "missing_dir":
        target = tmp_path / "nodir" / "x.npz"
    elif make == "is_dir":
        target = tmp_path
    else:
        (tmp_path / "file").write_text("")
        target = tmp_path / "file" / "x.npz"
    with pytest.raises(ValidationError, match="x.npz" if make != "is_dir" else "is a folder"):
        atomic.check_writable(target)


def test_missing_folder_raises_naming_target(tmp_path):
    with pytest.raises(FileNotFoundError, match="nodir"):
        atomic.write_text(tmp_path / "nodir" / "a.txt", "x")


def _writer(path, k):
    for _ in range(20):
        atomic.write_bytes(path, bytes([k]) * 100_000)


def test_concurrent_writers_leave_one_complete_file(tmp_path):
    p = tmp_path / "race.bin"
    procs = [mp.get_context("spawn").Process(target=_writer, args=(p, k)) for k in (1, 2)]
    for pr in procs:
        pr.start()
    for pr in procs:
        pr.join(60)
    data = p.read_bytes()
    assert len(data) == 100_000 and len(set(data)) == 1
    assert [q.name for q in tmp_path.iterdir()] == ["race.bin"]
