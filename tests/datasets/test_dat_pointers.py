"""OPPORTUNITY ``.dat`` files against ``dat_lfs_pointers.txt``: one parser and one check, in ``inertia.datasets``
(they were in the reader ``inertia.io.opportunity``, with a second sha256 of their own)."""

from __future__ import annotations

import ast
import hashlib
import sys
from pathlib import Path

import pytest

import inertia.io.opportunity as opp_reader
from inertia.core.errors import DatasetError, FileFormatError
from inertia.datasets import verify_opportunity_dat
from inertia.datasets.verify import check_dat_file, read_dat_pointers
from tests.conftest import dataset_dir

GOOD = b"0 1 2 3\n33 1 2 3\n"


def _pointers(tmp_path: Path, *rows: str) -> Path:
    p = tmp_path / "dat_lfs_pointers.txt"
    p.write_text("# header\n# path oid_sha256 size_bytes\n" + "".join(r + "\n" for r in rows))
    return p


@pytest.fixture
def dat(tmp_path: Path) -> tuple[Path, Path, str]:
    f = tmp_path / "S1-Drill.dat"
    f.write_bytes(GOOD)
    sha = hashlib.sha256(GOOD).hexdigest()
    ptr = _pointers(tmp_path, f"{f.name} {sha} {len(GOOD)}", f"S1-ADL1.dat {'0' * 64} 10")
    return f, ptr, sha


def test_a_matching_file_and_each_kind_of_mismatch(dat, tmp_path):
    f, ptr, sha = dat
    assert read_dat_pointers(ptr) == {f.name: (sha, len(GOOD)), "S1-ADL1.dat": ("0" * 64, 10)}
    ok = verify_opportunity_dat(f, ptr)
    assert (ok.status, ok.sha256, ok.hashed, ok.ok) == ("ok", sha, True, True)
    f.write_bytes(GOOD[:-1] + b" ")  # same size, other content
    with pytest.raises(DatasetError, match=f"sha256 {hashlib.sha256(f.read_bytes()).hexdigest()}, expected {sha}"):
        verify_opportunity_dat(f, ptr)
    assert verify_opportunity_dat(f, ptr, strict=False).status == "sha256-mismatch"
    other = tmp_path / "S1-ADL1.dat"
    other.write_text("x")
    with pytest.raises(DatasetError, match="size 1 bytes, expected 10"):
        verify_opportunity_dat(other, ptr)
    with pytest.raises(DatasetError, match=r"S9-ADL9.dat is not listed .*known: S1-ADL1.dat, S1-Drill.dat"):
        (tmp_path / "S9-ADL9.dat").write_text("y")
        verify_opportunity_dat(tmp_path / "S9-ADL9.dat", ptr)


def test_size_first_no_hash_and_a_known_digest(dat, monkeypatch):
    f, ptr, sha = dat
    table = read_dat_pointers(ptr)
    hashed: list[Path] = []
    verify_mod = sys.modules["inertia.datasets.verify"]  # the package's `verify` is the function

    real = verify_mod.sha256_file
    monkeypatch.setattr(verify_mod, "sha256_file", lambda p: hashed.append(Path(p)) or real(p))
    size_only = check_dat_file(f, table, checksum=False)
    assert (size_only.status, size_only.sha256, size_only.hashed) == ("size-ok", None, False)
    assert check_dat_file(f, table, sha256=sha).status == "ok"  # the manifest's digest: not hashed again
    assert check_dat_file(f, table, sha256="0" * 64).status == "sha256-mismatch"
    assert hashed == []
    f.write_bytes(GOOD + b"more")
    assert check_dat_file(f, table).status == "size-mismatch" and hashed == []  # a wrong size is never hashed
    f.write_bytes(GOOD)
    assert check_dat_file(f, table, name="dataset/S1-Drill.dat").path == "dataset/S1-Drill.dat" and hashed == [f]


@pytest.mark.parametrize(("row", "field", "words"), [
    ("S1-ADL1.dat abc 10", "oid_sha256", "64-digit hex sha256, found 'abc'"),
    (f"S1-ADL1.dat {'a' * 64} ten", "size_bytes", "byte count, found 'ten'"),
    (f"S1-ADL1.dat {'a' * 64}", None, "found 2 fields"),
])
def test_a_malformed_pointer_line_names_its_line_and_field(tmp_path, row, field, words):
    ptr = _pointers(tmp_path, f"S1-ADL2.dat {'b' * 64} 5", row)
    with pytest.raises(FileFormatError, match=words) as ei:
        read_dat_pointers(ptr)
    assert ei.value.line == 4 and ei.value.field == field


def test_the_reader_only_reads():
    """io.opportunity holds no verification and no hashing of its own (one sha256: datasets.manifest)."""
    tree = ast.parse(Path(opp_reader.__file__).read_text())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert "hashlib" not in imported
    assert not {"verify_opportunity_dat", "read_opportunity_lfs_pointers", "OpportunityDatCheck"} & set(
        dir(opp_reader))


@pytest.mark.realdata
def test_real_pointer_table():
    meta = dataset_dir("opportunity") / "meta"
    pointers = read_dat_pointers(meta / "dat_lfs_pointers.txt")
    assert len(pointers) == 24 and pointers["S1-ADL1.dat"][1] == 51803164
    root = dataset_dir("opportunity")
    for f in sorted(root.rglob("S*-*.dat"))[:2]:  # none in the shared copy (metadata only)
        assert verify_opportunity_dat(f, pointers).ok
