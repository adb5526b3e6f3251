"""fetch() against hostile servers and crafted archives (issue 12, item 12 and the fetch parts of item 5).

Classes: (1) resume only when a validator proves the bytes belong to the same file, and every archive is verified
(CRC of every member) before it is laid out or its sha256 recorded; (2) bounded: zip bombs, totals beyond the
dataset's bounds or the free space are refused before anything is written, unmapped nested archives never opened;
(3) links and special members refused; (4) damaged members and ENOSPC are FetchErrors naming the archive and the
member, with nothing half-done; (5) a real lock (filelock), across threads and processes; (6) atomic writes.
"""

from __future__ import annotations

import dataclasses
import errno
import importlib
import io
import json
import os
import re
import shutil
import stat
import struct
import subprocess
import sys
import threading
import time
import zipfile
import zlib
from pathlib import Path

import pytest

import inertia
from inertia.core.errors import DatasetError, FetchError, InertiaError, ValidationError
from inertia.datasets import layout
from inertia.datasets.fetch import FETCH_RECORD, fetch
from inertia.datasets.manifest import MANIFEST_NAME, read_manifest, write_manifest
from inertia.datasets.registry import get
from tests.datasets import ArchiveServer, dsads_uci_zip, github_archive, sha256, tree_files, zip_bytes

fetch_mod = importlib.import_module("inertia.datasets.fetch")
atomic_mod = importlib.import_module("inertia.core.atomic")
DSADS_FILE = get("dsads").sources[0].filename
DSADS_RE = re.escape(DSADS_FILE)
REPOIMU = get("repoimu").sources[0]
UJI_FILE = get("ujiindoorloc").sources[0].filename
MiB = 1 << 20




# ---------------------------------------------------------------------------------------------------- helpers
def _part(home: Path, filename: str = DSADS_FILE) -> Path:
    return home / ".inertia-downloads" / (filename + ".part")


def _downloads(home: Path) -> list[str]:
    return sorted(p.name for p in (home / ".inertia-downloads").iterdir() if not p.name.endswith(".lock"))


def _nothing_half_done(home: Path) -> None:
    """No temporary folder, no old folder, no temporary file of an atomic write anywhere in the home."""
    hidden = [p.name for p in home.iterdir() if p.name.startswith((".inertia-tmp", ".inertia-old"))]
    assert hidden == [], hidden
    temps = [str(p) for p in home.rglob("*.tmp")]
    assert temps == [], temps


def _member_data_offset(archive: bytes, name: str) -> tuple[int, int]:
    """Offset and length of member ``name``'s (compressed) data in a zip."""
    with zipfile.ZipFile(io.BytesIO(archive)) as zf:
        info = zf.getinfo(name)
    n_name, n_extra = struct.unpack("<HH", archive[info.header_offset + 26: info.header_offset + 30])
    return info.header_offset + 30 + n_name + n_extra, info.compress_size


def _corrupt(archive: bytes, name: str, at: float = 0.5) -> bytes:
    """``archive`` with a few bytes of member ``name``'s data flipped (``at``: where, as a fraction of it)."""
    start, length = _member_data_offset(archive, name)
    i = start + int(length * at)
    b = bytearray(archive)
    for k in range(i, min(i + 4, start + length)):
        b[k] ^= 0x5A
    return bytes(b)


def _special_zip(members: dict[str, bytes | str], special: dict[str, tuple[int, str]]) -> bytes:
    """A zip of plain ``members`` plus ``special`` ones: ``{name: (S_IF* type, content)}`` with that Unix mode."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
        for name, (kind, content) in special.items():
            info = zipfile.ZipInfo(name)
            info.create_system = 3  # Unix: external_attr's high 16 bits are the st_mode
            info.external_attr = (kind | 0o777) << 16
            zf.writestr(info, content)
    return buf.getvalue()


def _bomb_zip(members: dict[str, bytes | str], bomb: str, n_bytes: int) -> bytes:
    """A zip of ``members`` plus ``bomb``: ``n_bytes`` zero bytes, deflated, written in a stream (little memory)."""
    buf = io.BytesIO()
    block = bytes(MiB)
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
        info = zipfile.ZipInfo(bomb)
        info.compress_type = zipfile.ZIP_DEFLATED
        with zf.open(info, "w", force_zip64=n_bytes >= 1 << 31) as f:
            for _ in range(n_bytes // MiB):
                f.write(block)
    return buf.getvalue()


def _dsads_members(activities=(1, 9)) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(dsads_uci_zip(activities=activities))) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _no_writes(monkeypatch) -> list[str]:
    """Record every member write of a fetch (to show that a refusal came before any)."""
    written: list[str] = []
    real = fetch_mod._write_member

    def spy(plan, e, path):
        written.append(e.name)
        return real(plan, e, path)

    monkeypatch.setattr(fetch_mod, "_write_member", spy)
    return written


# ---------------------------------------------------------------------------------------------------- 1 resume
def test_no_validator_restarts_from_zero_after_the_remote_file_changed(server, home):
    server.validators = "none"
    old = dsads_uci_zip(activities=(1,))
    server.files[DSADS_FILE] = old
    server.fail_after[DSADS_FILE] = 150
    with pytest.raises(FetchError, match="no ETag or Last-Modified.*starts again from the beginning"):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    assert _part(home).stat().st_size == 150
    new = dsads_uci_zip(activities=(2,))
    server.files[DSADS_FILE] = new
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert "Range" not in server.requests[-1][1]  # no Range without a validator
    assert res.sources[0]["resumed_from"] == 0 and res.sources[0]["sha256"] == sha256(new)
    (entry,) = json.loads((home / FETCH_RECORD).read_text()).values()
    assert entry["sha256"] == sha256(new)
    assert (home / "dsads" / "data" / "a02").is_dir() and not (home / "dsads" / "data" / "a01").exists()


def test_no_validator_unchanged_file_and_a_dropped_connection_restart_too(server, home):
    server.validators = "none"
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 300  # dropped within the call: retried from zero, not resumed
    res = fetch("dsads", home, base_url=server.base_url, retries=1)
    assert [h.get("Range") for _, h in server.requests] == [None, None]
    assert res.sources[0]["sha256"] == sha256(archive) and res.sources[0]["resumed_from"] == 0
    # a .part of an earlier run, unchanged remote: started again all the same
    server.requests.clear()
    server.fail_after[DSADS_FILE] = 200
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert [h.get("Range") for _, h in server.requests] == [None, None]
    assert res.sources[0]["resumed_from"] == 0


def test_last_modified_is_a_validator(server, home):
    server.validators = "last-modified"
    archive = dsads_uci_zip(activities=(1, 2, 3))
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 400
    with pytest.raises(FetchError, match="run the same fetch again to resume"):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    headers = server.requests[-1][1]
    assert headers["Range"] == "bytes=400-" and headers["If-Range"].endswith("GMT")
    assert res.sources[0]["resumed_from"] == 400 and res.sources[0]["sha256"] == sha256(archive)
    # a changed file (another Last-Modified): the server sends all of it, nothing is mixed
    server.fail_after[DSADS_FILE] = 100
    server.files[DSADS_FILE] = new = dsads_uci_zip(activities=(4,))
    (home / FETCH_RECORD).unlink()
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    server.files[DSADS_FILE] = newer = dsads_uci_zip(activities=(5,))
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert new != newer and res.sources[0]["sha256"] == sha256(newer) and res.sources[0]["resumed_from"] == 0


def test_lying_validator_mixed_archive_is_caught_before_layout_and_record(server, home):
    server.validators = "fixed"  # the same ETag for another content: the resume mixes two files
    old = dsads_uci_zip(activities=(1,))
    server.files[DSADS_FILE] = old
    server.fail_after[DSADS_FILE] = 150
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    server.files[DSADS_FILE] = new = dsads_uci_zip(activities=(2,))
    with pytest.raises(FetchError, match=rf"{DSADS_RE}: member 'data/a0.*' is damaged.*the download .* was removed"):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    assert server.requests[-1][1].get("Range") == "bytes=150-"  # it did resume, and the result was refused
    assert not (home / "dsads").exists() and not (home / FETCH_RECORD).exists()
    assert _downloads(home) == []
    _nothing_half_done(home)
    res = fetch("dsads", home, base_url=server.base_url, retries=0)  # the next fetch starts from zero
    assert res.sources[0]["sha256"] == sha256(new) and res.sources[0]["resumed_from"] == 0


@pytest.mark.parametrize("damage", ["flipped", "garbage"])
def test_full_size_corrupt_part_through_416_is_refused_and_removed(server, home, damage):
    archive = dsads_uci_zip(activities=(1, 2))
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 100
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    part = _part(home)
    bad = _corrupt(archive, "data/a02/p1/s01.txt") if damage == "flipped" else os.urandom(len(archive))
    part.write_bytes(bad)  # full size: the server answers 416 to "bytes=N-"
    expect = r"member 'data/a02/p1/s01\.txt' is damaged" if damage == "flipped" else "not a zip archive"
    with pytest.raises(FetchError, match=expect):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    assert server.requests[-1][1].get("Range") == f"bytes={len(archive)}-"
    assert not part.exists() and not part.with_name(part.name + ".json").exists()
    assert not (home / FETCH_RECORD).exists() and not (home / "dsads").exists()
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert res.sources[0]["sha256"] == sha256(archive) and res.sources[0]["resumed_from"] == 0


def test_full_size_corrupt_part_without_validator_is_downloaded_anew(server, home):
    server.validators = "none"
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    server.fail_after[DSADS_FILE] = 100
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    _part(home).write_bytes(_corrupt(archive, "data/a01/p1/s01.txt"))
    res = fetch("dsads", home, base_url=server.base_url, retries=0)
    assert res.sources[0]["sha256"] == sha256(archive)


def test_kept_archive_is_verified_again(server, home):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive
    fetch("dsads", home, base_url=server.base_url, keep_archive=True)
    kept = home / ".inertia-downloads" / DSADS_FILE
    (home / FETCH_RECORD).unlink()  # so that only the archive check can catch it
    kept.write_bytes(_corrupt(archive, "data/a09/p2/s02.txt"))
    with pytest.raises(FetchError, match=r"data/a09/p2/s02\.txt' is damaged"):
        fetch("dsads", home, base_url=server.base_url, keep_archive=True)
    assert not kept.exists()


# ---------------------------------------------------------------------------------------------------- 2 bounds
def test_zip_bomb_member_is_refused_before_anything_is_written(server, home, monkeypatch):
    written = _no_writes(monkeypatch)
    limit = layout.bounds("dsads").max_file_bytes
    server.files[DSADS_FILE] = _bomb_zip(_dsads_members(), "data/a01/p1/s03.txt", 16 * limit)
    assert len(server.files[DSADS_FILE]) < limit // 16  # a small download
    t0 = time.perf_counter()
    with pytest.raises(FetchError, match=rf"'data/a01/p1/s03.txt' would lay out {16 * limit} bytes.*at most {limit}"):
        fetch("dsads", home, base_url=server.base_url)
    assert time.perf_counter() - t0 < 10
    assert written == [] and not (home / "dsads").exists()
    _nothing_half_done(home)


def test_zip_bomb_in_a_github_archive_is_refused(server, home, monkeypatch):
    written = _no_writes(monkeypatch)
    limit = layout.bounds("repoimu").max_file_bytes
    top = f"RepoIMU-{REPOIMU.commit}/"
    server.files[REPOIMU.filename] = _bomb_zip({top + "README.md": "# RepoIMU\n",
                                                top + "Pendulum/Pendulum_Test01a_Static_Segment_1.csv": "1;2\n"},
                                               top + "TStick/TStick_Test01_Static.csv", limit + 4 * MiB)
    with pytest.raises(FetchError, match="TStick_Test01_Static.csv' would lay out .*zip bomb"):
        fetch("repoimu", home, base_url=server.base_url)
    assert written == []


def test_lying_size_in_the_directory_cannot_lay_out_more(server, home):
    """A member whose directory entry says 1,000 bytes but whose data inflates to 8 MiB: zipfile stops at the
    declared size, and the CRC check refuses it."""
    members = _dsads_members()
    archive = bytearray(_bomb_zip(members, "data/a01/p1/s03.txt", 8 * MiB))
    with zipfile.ZipFile(io.BytesIO(bytes(archive))) as zf:
        info = zf.getinfo("data/a01/p1/s03.txt")
        start_dir = zf.start_dir
    struct.pack_into("<I", archive, info.header_offset + 22, 1000)  # local header: uncompressed size
    i = bytes(archive).index(b"PK\x01\x02" + bytes(archive[start_dir + 4: start_dir + 6]), start_dir)
    while True:  # find the central directory entry of the bomb
        n_name, n_extra, n_comment = struct.unpack("<HHH", archive[i + 28: i + 34])
        if archive[i + 46: i + 46 + n_name] == b"data/a01/p1/s03.txt":
            break
        i += 46 + n_name + n_extra + n_comment
    struct.pack_into("<I", archive, i + 24, 1000)
    server.files[DSADS_FILE] = bytes(archive)
    with pytest.raises(FetchError, match=r"'data/a01/p1/s03.txt' is damaged \(Bad CRC-32"):
        fetch("dsads", home, base_url=server.base_url)
    assert not (home / "dsads").exists()
    _nothing_half_done(home)


def test_totals_beyond_the_bounds_or_the_free_space_are_refused(server, home, monkeypatch):
    written = _no_writes(monkeypatch)
    archive = dsads_uci_zip(activities=(1, 2), segments=(1, 2, 3))  # 12 files
    server.files[DSADS_FILE] = archive
    with zipfile.ZipFile(io.BytesIO(archive)) as zf:
        data_bytes = sum(i.file_size for i in zf.infolist() if i.filename.startswith("data/"))
    real = layout.bounds("dsads")
    monkeypatch.setitem(layout.BOUNDS, "dsads", dataclasses.replace(real, max_files=10))
    with pytest.raises(FetchError, match="would lay out 12 files; dsads holds at most 10"):
        fetch("dsads", home, base_url=server.base_url)
    monkeypatch.setitem(layout.BOUNDS, "dsads", dataclasses.replace(real, max_total_bytes=data_bytes - 1))
    with pytest.raises(FetchError, match=f"would lay out {data_bytes} bytes; dsads holds at most {data_bytes - 1}"):
        fetch("dsads", home, base_url=server.base_url)
    monkeypatch.setitem(layout.BOUNDS, "dsads", dataclasses.replace(real, max_total_bytes=len(archive) // 8))
    with pytest.raises(FetchError, match=f"the server announces {len(archive)} bytes; an archive of dsads is at most"):
        fetch("dsads", home, base_url=server.base_url)
    monkeypatch.setitem(layout.BOUNDS, "dsads", real)
    usage = shutil.disk_usage(home)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=fetch_mod._DISK_MARGIN + 1000))
    with pytest.raises(FetchError, match=f"needs {data_bytes} bytes .* only {fetch_mod._DISK_MARGIN + 1000} are free"):
        fetch("dsads", home, base_url=server.base_url)
    assert written == [] and not (home / "dsads").exists()
    _nothing_half_done(home)


def test_unmapped_nested_archive_is_never_opened(server, home):
    inner = zip_bytes({"data/a05/p1/s01.txt": "1,2\n", "data/a05/p1/s02.txt": "1,2\n"})
    server.files[DSADS_FILE] = zip_bytes({"inner.zip": inner})
    with pytest.raises(FetchError, match="no file of the archive.*inner.zip are not part of the layout"):
        fetch("dsads", home, base_url=server.base_url)
    # beside data the layout maps: laid out without the nested archive's files
    server.files[DSADS_FILE] = zip_bytes(_dsads_members() | {"deeper/inner.zip": inner})
    fetch("dsads", home, base_url=server.base_url)
    files = tree_files(home / "dsads")
    assert "data/a01/p1/s01.txt" in files and not any(f.startswith("data/a05") for f in files)


def test_nested_archives_the_layout_does_not_name_stay_closed(server, home):
    csv = "WAP001,FLOOR\n100,1\n"
    evil = zip_bytes({"trainingData.csv": "WAP001,FLOOR\n" + "1,1\n" * 50})
    # listed first, so that if they were opened their trainingData.csv would take the place of the real one
    inner = zip_bytes({"UJIndoorLoc/evil.zip": evil,  # a zip inside the zip the layout opens
                       "UJIndoorLoc/trainingData.csv": csv, "UJIndoorLoc/validationData.csv": csv})
    server.files[UJI_FILE] = zip_bytes({"other.zip": evil, "UJIndoorLoc.zip": inner})
    res = fetch("ujiindoorloc", home, base_url=server.base_url)
    assert (home / "ujiindoorloc" / "trainingData.csv").read_text() == csv
    assert res.counts == {"training_rows": 1, "validation_rows": 1}
    assert set(tree_files(home / "ujiindoorloc")) == {"trainingData.csv", "validationData.csv", "SOURCE.md",
                                                      MANIFEST_NAME, ".inertia-source.json"}


def test_unmapped_large_member_is_checked_not_written(server, home, monkeypatch):
    written = _no_writes(monkeypatch)
    server.files[DSADS_FILE] = _bomb_zip(_dsads_members(), "extra/big.bin", 4 * layout.bounds("dsads").max_file_bytes)
    res = fetch("dsads", home, base_url=server.base_url)
    assert "extra/big.bin" not in written and len(written) == res.files - 1  # all but the generated SOURCE.md
    assert not (home / "dsads" / "extra").exists()


def test_every_dataset_has_bounds_that_fit_its_layout():
    from inertia.datasets.registry import REGISTRY

    assert set(layout.BOUNDS) == set(REGISTRY)
    for name, b in layout.BOUNDS.items():
        assert 0 < b.max_file_bytes <= b.max_total_bytes < b.max_archive_bytes, name
        for s in REGISTRY[name].sources:
            assert s.size is None or s.size <= b.max_archive_bytes, name
    assert all(size * 8 <= layout.bounds("opportunity").max_file_bytes for _, _, size in
               REGISTRY["opportunity"].dat_pointers)
    assert layout.bounds("bandai-namco-motion").opens(
        "dataset/Bandai-Namco-Research-Motiondataset-2/data.zip")
    assert not layout.bounds("dsads").opens("data.zip")


@pytest.mark.realdata
@pytest.mark.parametrize("name", sorted(layout.BOUNDS))
def test_bounds_hold_the_real_datasets_with_room_to_spare(name):
    from tests.conftest import dataset_dir

    root = dataset_dir(name)
    files = [p for p in root.rglob("*") if p.is_file()]
    b = layout.bounds(name)
    assert max(p.stat().st_size for p in files) * 8 <= b.max_file_bytes
    assert sum(p.stat().st_size for p in files) * 4 <= b.max_total_bytes
    assert len(files) * 2 <= b.max_files


# ---------------------------------------------------------------------------------------------------- 3 links
@pytest.mark.parametrize(("kind", "word"), [(stat.S_IFLNK, "a symbolic link"), (stat.S_IFIFO, "a FIFO"),
                                            (stat.S_IFCHR, "a character device"), (stat.S_IFBLK, "a block device")])
def test_links_and_special_members_are_refused(server, home, monkeypatch, kind, word):
    written = _no_writes(monkeypatch)
    server.files[DSADS_FILE] = _special_zip(_dsads_members(), {"data/a01/p1/s03.txt": (kind, "/etc/passwd")})
    with pytest.raises(FetchError, match=f"'data/a01/p1/s03.txt' .* is {word}, not a regular file"):
        fetch("dsads", home, base_url=server.base_url)
    assert written == [] and not (home / "dsads").exists()


def test_symlink_in_a_github_archive(server, home):
    top = f"RepoIMU-{REPOIMU.commit}/"
    plain = {top + "README.md": "# RepoIMU\n", top + "TStick/TStick_Test01_Static.csv": "a;b;\n1;2\n",
             top + "Pendulum/Pendulum_Test01a_Static_Segment_1.csv": "1;2\n"}
    link = {top + "TStick/TStick_Test02_Trial1.csv": (stat.S_IFLNK, "../../../../etc/shadow")}
    server.files[REPOIMU.filename] = _special_zip(plain, link)
    with pytest.raises(FetchError, match="TStick_Test02_Trial1.csv' .* is a symbolic link"):
        fetch("repoimu", home, base_url=server.base_url)
    # a link the layout does not map (GitHub archives hold some) is never extracted, and harmless
    server.files[REPOIMU.filename] = _special_zip(plain, {top + "docs/README": (stat.S_IFLNK, "../README.md")})
    fetch("repoimu", home, base_url=server.base_url)
    assert set(tree_files(home / "repoimu")) >= {"README.md", "TStick/TStick_Test01_Static.csv"}
    assert not (home / "repoimu" / "docs").exists()


@pytest.mark.parametrize("bad", ["../data/a01/p1/s03.txt", "/data/a01/p1/s03.txt", "C:/x/data/a01/p1/s03.txt",
                                 "x/../../data/a01/p1/s03.txt"])
def test_unsafe_member_names_are_refused(server, home, bad):
    server.files[DSADS_FILE] = zip_bytes(_dsads_members() | {bad: "1,2\n"})
    with pytest.raises(FetchError, match="unsafe name"):
        fetch("dsads", home, base_url=server.base_url)
    assert not (home / "dsads").exists()


# ---------------------------------------------------------------------------------------------------- 4 damage
def _stored(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


@pytest.mark.parametrize(("build", "member", "at", "cause"), [
    (zip_bytes, "data/a01/p2/s01.txt", 0.3, zlib.error),  # deflated: a corrupt stream
    (zip_bytes, "data/a01/p2/s01.txt", 0.6, zipfile.BadZipFile),  # deflated: inflates, to the wrong bytes
    (_stored, "data/a09/p1/s02.txt", 0.3, zipfile.BadZipFile),  # stored: a bad CRC
    (zip_bytes, "extra/notes.txt", 0.3, Exception),  # a member the layout leaves out: every member is checked
])
def test_damaged_member_is_a_fetch_error_and_the_dataset_is_left_as_it_was(server, home, build, member, at, cause):
    good = build(_dsads_members())
    server.files[DSADS_FILE] = good
    fetch("dsads", home, base_url=server.base_url)
    before = tree_files(home / "dsads")
    (home / FETCH_RECORD).unlink()
    server.files[DSADS_FILE] = _corrupt(good, member, at=at)
    with pytest.raises(FetchError, match=rf"{DSADS_RE}: member '{member}' is damaged") as ei:
        fetch("dsads", home, base_url=server.base_url)
    assert "the download" in str(ei.value) and "removed" in str(ei.value)
    assert isinstance(ei.value.__cause__.__cause__, cause)  # what zipfile raised, turned into a FetchError
    assert tree_files(home / "dsads") == before
    assert _downloads(home) == [] and not (home / FETCH_RECORD).exists()
    _nothing_half_done(home)


def test_damaged_member_inside_a_nested_archive(server, home):
    csv = "WAP001,FLOOR\n" + "100,1\n" * 200
    inner = zip_bytes({"UJIndoorLoc/trainingData.csv": csv, "UJIndoorLoc/validationData.csv": csv})
    server.files[UJI_FILE] = _stored({"UJIndoorLoc.zip": _corrupt(inner, "UJIndoorLoc/validationData.csv")})
    with pytest.raises(FetchError, match=r"UJIndoorLoc.zip \(inside ujiindoorloc.zip\): member "
                       r"'UJIndoorLoc/validationData.csv' is damaged \(Bad CRC"):
        fetch("ujiindoorloc", home, base_url=server.base_url)
    assert not (home / "ujiindoorloc").exists()
    _nothing_half_done(home)


@pytest.mark.parametrize("keep", [0.5, 0.95])
def test_truncated_archive(server, home, keep):
    archive = dsads_uci_zip()
    server.files[DSADS_FILE] = archive[: int(len(archive) * keep)]  # the server itself holds a truncated file
    with pytest.raises(FetchError, match="not a zip archive.*truncated"):
        fetch("dsads", home, base_url=server.base_url)
    assert _downloads(home) == [] and not (home / FETCH_RECORD).exists()


def _enospc_open(monkeypatch, when) -> None:
    """Make writes of files for which ``when(path)`` is true fail with ENOSPC after 10 bytes."""
    real_open = open

    class Full(io.FileIO):
        def write(self, b):
            if self.tell() + len(b) > 10:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return super().write(b)

    def fake(path, mode="r", *args, **kwargs):
        if "w" in mode or "a" in mode:
            if when(Path(path)):
                return Full(path, mode.replace("b", ""))
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(fetch_mod, "open", fake, raising=False)


@pytest.mark.parametrize("nth", [0, 4])
def test_enospc_during_extraction(server, home, monkeypatch, nth):
    server.files[DSADS_FILE] = good = dsads_uci_zip()
    fetch("dsads", home, base_url=server.base_url)
    before = tree_files(home / "dsads")
    seen: list[Path] = []

    def when(p: Path) -> bool:
        if ".inertia-tmp-dsads" not in str(p):
            return False
        seen.append(p)
        return len(seen) > nth

    _enospc_open(monkeypatch, when)
    with pytest.raises(FetchError, match=rf"{DSADS_RE}: member 'data/.*': could not write s\d\d.txt \(no space left "
                                         r"on the device\); nothing was laid out"):
        fetch("dsads", home, base_url=server.base_url)
    assert len(seen) == nth + 1
    assert tree_files(home / "dsads") == before
    _nothing_half_done(home)
    monkeypatch.undo()
    res = fetch("dsads", home, base_url=server.base_url)
    assert res.sources[0]["sha256"] == sha256(good)


def test_enospc_during_the_download(server, home, monkeypatch):
    server.files[DSADS_FILE] = dsads_uci_zip()
    _enospc_open(monkeypatch, lambda p: p.name.endswith(".part"))
    with pytest.raises(FetchError, match=r"could not write the download .*\.part: no space left on the device"):
        fetch("dsads", home, base_url=server.base_url)
    assert not (home / "dsads").exists()


def test_enospc_writing_the_manifest(server, home, monkeypatch):
    server.files[DSADS_FILE] = dsads_uci_zip()
    fetch("dsads", home, base_url=server.base_url)
    before = tree_files(home / "dsads")
    real = os.fsync

    def fsync(fd):
        if os.readlink(f"/proc/self/fd/{fd}").rsplit("/", 1)[-1].startswith("." + MANIFEST_NAME):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(atomic_mod.os, "fsync", fsync)
    with pytest.raises(InertiaError, match=rf"could not write '.*{MANIFEST_NAME}': no space left on the device"):
        fetch("dsads", home, base_url=server.base_url)
    assert tree_files(home / "dsads") == before
    _nothing_half_done(home)
    # the manifest writer itself: DatasetError naming the file, the old manifest intact
    root = home / "dsads"
    with pytest.raises(DatasetError, match=MANIFEST_NAME):
        write_manifest(root, {"x": "0" * 64})
    assert read_manifest(root / MANIFEST_NAME) == read_manifest(home / "dsads" / MANIFEST_NAME)
    listed = read_manifest(root / MANIFEST_NAME)
    assert "x" not in listed and "data/a01/p1/s01.txt" in listed


# ---------------------------------------------------------------------------------------------------- 5 lock
def test_concurrent_fetch_of_the_same_dataset_in_threads(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    inside, release = threading.Event(), threading.Event()
    results: dict[str, object] = {}

    def hold(p):
        if p.phase == "extract" and not inside.is_set():
            inside.set()
            release.wait(30)

    def first():
        results["first"] = fetch("dsads", home, base_url=server.base_url, progress=hold)

    t = threading.Thread(target=first)
    t.start()
    try:
        assert inside.wait(30)
        with pytest.raises(FetchError, match=r"another fetch of dsads into .* is running.*lock_timeout"):
            fetch("dsads", home, base_url=server.base_url)

        def second():
            try:
                results["second"] = fetch("dsads", home, base_url=server.base_url, lock_timeout=30)
            except Exception as exc:  # reported below
                results["second"] = exc

        t2 = threading.Thread(target=second)
        t2.start()
        time.sleep(0.3)
        assert "second" not in results  # waiting for the first
    finally:
        release.set()
        t.join(30)
    t2.join(30)
    assert results["first"].files == results["second"].files == 9
    assert results["second"].sources[0]["first_download"] is False  # it ran after the first, not beside it


_HOLDER = """
import sys, time
from pathlib import Path
from inertia.datasets.fetch import fetch
home, base, flag = sys.argv[1:4]
def hold(p):
    if p.phase == "extract" and p.done == 0:
        Path(flag + ".inside").write_text("1")
        while not Path(flag).exists():
            time.sleep(0.02)
print(fetch("dsads", home, base_url=base, progress=hold).files)
"""


def _holder(home: Path, server: ArchiveServer, flag: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(Path(inertia.__file__).parents[1]))
    p = subprocess.Popen([sys.executable, "-c", _HOLDER, str(home), server.base_url, str(flag)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not Path(str(flag) + ".inside").exists():
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    return p


def test_concurrent_fetch_in_two_processes_and_a_killed_holder(server, home, tmp_path):
    server.files[DSADS_FILE] = dsads_uci_zip()
    flag = tmp_path / "go"
    p = _holder(home, server, flag)
    try:
        with pytest.raises(FetchError, match="another fetch of dsads"):
            fetch("dsads", home, base_url=server.base_url)
        flag.write_text("go")
        out, err = p.communicate(timeout=60)
        assert p.returncode == 0, err
        assert out.strip() == "9"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    # a holder killed mid-extraction: the OS releases the lock, the next fetch cleans up and runs
    flag.unlink()
    Path(str(flag) + ".inside").unlink()
    p = _holder(home, server, flag)
    p.kill()
    p.wait()
    res = fetch("dsads", home, base_url=server.base_url)
    assert res.files == 9 and any("temporary folder" in n for n in res.notes)
    _nothing_half_done(home)


@pytest.mark.parametrize("bad", [-1, float("nan"), "5"])
def test_lock_timeout_is_validated(home, bad):
    with pytest.raises(ValidationError, match="lock_timeout"):
        fetch("dsads", home, lock_timeout=bad)


# ---------------------------------------------------------------------------------------------------- 6 atomic
def test_fetches_of_two_datasets_at_once_both_reach_the_record(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    server.files[REPOIMU.filename] = github_archive("RepoIMU", REPOIMU.commit, {
        "TStick/TStick_Test01_Static.csv": "a;b;\n1;2\n", "Pendulum/Pendulum_Test01a_Static_Segment_1.csv": "1;2\n"})
    errors: list[BaseException] = []

    def run(name):
        try:
            for _ in range(3):
                fetch(name, home, base_url=server.base_url, lock_timeout=60)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(n,)) for n in ("dsads", "repoimu")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert errors == []
    record = json.loads((home / FETCH_RECORD).read_text())
    assert sorted(k.split("/")[0] for k in record) == ["dsads", "repoimu"]
    _nothing_half_done(home)
    meta = [p for p in (home / ".inertia-downloads").iterdir() if p.suffix == ".json"]
    assert meta == []


def test_part_metadata_is_whole_json_after_an_interruption(server, home):
    server.files[DSADS_FILE] = dsads_uci_zip()
    server.fail_after[DSADS_FILE] = 100
    with pytest.raises(FetchError):
        fetch("dsads", home, base_url=server.base_url, retries=0)
    meta = json.loads(_part(home).with_name(DSADS_FILE + ".part.json").read_text())
    assert meta["etag"].startswith('"') and meta["total"] == len(server.files[DSADS_FILE])
    _nothing_half_done(home)
