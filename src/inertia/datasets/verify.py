"""Verify the datasets of the data home: presence, ``MANIFEST.sha256``, documented counts, known variant.

:func:`verify` returns a :class:`VerifyReport` (plain dataclasses, ``to_json``/``from_json``); it never prints.
For each dataset it checks

- that its folder is present, and where it was laid out from (``.shared-stamp`` or ``.inertia-source.json``);
- every file against ``MANIFEST.sha256`` (missing, extra and mismatched files; ``checksums=False`` compares the
  file lists only);
- its counts (files, subjects, trials, frames, label rows, as :func:`inertia.datasets.layout.count_items`
  computes them) against the registry's variants, and which one it is: the ``shared-subset`` of
  ``../shared/data`` or the ``full-original`` of the public archive;
- for ``opportunity``: every ``.dat`` file a user placed in the folder, by size and sha256, against
  ``meta/dat_lfs_pointers.txt`` (the registry's copy of that table when the file is absent).
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from fnmatch import fnmatch
from os import PathLike
from pathlib import Path
from typing import Any

from inertia.core.errors import DatasetError, FileFormatError
from inertia.core.results import ResultMixin
from inertia.datasets.home import data_home
from inertia.datasets.layout import count_items, list_items, opportunity_dat_files
from inertia.datasets.manifest import ManifestCheck, check_manifest, sha256_file
from inertia.datasets.registry import REGISTRY, DatasetSpec, get
from inertia.io._text import read_text

__all__ = ["DatasetReport", "UserFileCheck", "VerifyReport", "check_dat_file", "laid_out_from", "read_dat_pointers",
           "verify", "verify_dataset", "verify_opportunity_dat"]

POINTERS = "meta/dat_lfs_pointers.txt"


@dataclass
class UserFileCheck(ResultMixin):
    """A file the user brought (an OPPORTUNITY ``.dat``) checked against its published size and sha256
    (:func:`check_dat_file`).

    ``status``: ``"ok"``, ``"size-mismatch"``, ``"sha256-mismatch"``, ``"unknown"`` (not one of the listed
    files) or ``"size-ok"`` (size matches; contents not hashed because ``checksums=False``). ``sha256`` is None
    when the contents were not hashed.
    """

    path: str
    status: str
    size: int
    expected_size: int | None = None
    sha256: str | None = None
    expected_sha256: str | None = None

    @property
    def ok(self) -> bool:
        return self.status in ("ok", "size-ok")

    @property
    def hashed(self) -> bool:
        """Whether the contents were compared (not for a wrong size, an unknown file or ``checksums=False``)."""
        return self.status in ("ok", "sha256-mismatch")


@dataclass
class DatasetReport(ResultMixin):
    """What :func:`verify` found for one dataset (see the module docstring)."""

    name: str
    path: str
    present: bool
    ok: bool = False
    laid_out_from: str | None = None
    manifest: ManifestCheck | None = None
    counts: dict[str, int] = field(default_factory=dict)
    variant: str | None = None
    variants_matched: list[str] = field(default_factory=list)
    differences: dict[str, dict[str, list[int | None]]] = field(default_factory=dict)
    user_files: list[UserFileCheck] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> DatasetReport:
        d = dict(d)
        if d.get("manifest") is not None:
            d["manifest"] = ManifestCheck.from_dict(d["manifest"])
        d["user_files"] = [UserFileCheck(**u) for u in d.get("user_files", [])]
        return cls(**d)


@dataclass
class VerifyReport(ResultMixin):
    """The verification of several datasets of one data home. ``ok``: every present dataset passed, and every
    dataset asked for by name is present."""

    home: str
    checksums: bool
    datasets: list[DatasetReport]
    requested: list[str] | None = None

    @property
    def ok(self) -> bool:
        for r in self.datasets:
            if r.present and not r.ok:
                return False
            if not r.present and self.requested is not None:
                return False
        return True

    def __getitem__(self, name: str) -> DatasetReport:
        for r in self.datasets:
            if r.name == name:
                return r
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        return {"home": self.home, "checksums": self.checksums, "ok": self.ok, "requested": self.requested,
                "datasets": [r.to_dict() for r in self.datasets]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> VerifyReport:
        """Rebuild from :meth:`to_dict` (its ``ok`` is derived, so it is not read back)."""
        return cls(home=d["home"], checksums=d["checksums"], requested=d.get("requested"),
                   datasets=[DatasetReport.from_dict(r) for r in d["datasets"]])


def read_dat_pointers(path: str | PathLike[str]) -> dict[str, tuple[str, int]]:
    """``{file name: (sha256, size in bytes)}`` from OPPORTUNITY's ``dat_lfs_pointers.txt`` (lines
    ``<name> <sha256> <size>``; ``#`` comments). A malformed line raises
    :class:`~inertia.core.errors.FileFormatError` naming the file, the line and the field."""
    p = Path(path)
    out: dict[str, tuple[str, int]] = {}
    for lineno, raw in enumerate(read_text(p, encoding="latin-1").split("\n"), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        if len(parts) != 3:
            raise FileFormatError(p, f"expected '<name> <sha256> <size>', found {len(parts)} fields", line=lineno)
        name, sha, size = parts
        if not re.fullmatch(r"[0-9a-fA-F]{64}", sha):
            raise FileFormatError(p, f"expected a 64-digit hex sha256, found {sha[:70]!r}", line=lineno,
                                  field="oid_sha256")
        if not size.isdigit():
            raise FileFormatError(p, f"expected a byte count, found {size!r}", line=lineno, field="size_bytes")
        out[name] = (sha.lower(), int(size))
    return out


def check_dat_file(path: str | PathLike[str], pointers: Mapping[str, tuple[str, int]], *, name: str | None = None,
                   checksum: bool = True, sha256: str | None = None) -> UserFileCheck:
    """Check one ``.dat`` file against ``pointers`` (``{file name: (sha256, size)}``, :func:`read_dat_pointers`).

    The size is compared first, so a wrong-size file is never hashed; ``checksum=False`` compares the size only;
    ``sha256`` (a digest already computed, e.g. by the manifest check) is used instead of hashing. ``name`` is
    the path the report shows (default: ``path``)."""
    p = Path(path)
    shown = name if name is not None else str(p)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise DatasetError(f"{p}: cannot be read ({exc.strerror or exc})") from None
    if p.name not in pointers:
        return UserFileCheck(shown, "unknown", size)
    exp_sha, exp_size = pointers[p.name]
    if size != exp_size:
        return UserFileCheck(shown, "size-mismatch", size, exp_size, None, exp_sha)
    if not checksum:
        return UserFileCheck(shown, "size-ok", size, exp_size, None, exp_sha)
    sha = (sha256 or sha256_file(p)).lower()
    return UserFileCheck(shown, "ok" if sha == exp_sha else "sha256-mismatch", size, exp_size, sha, exp_sha)


def verify_opportunity_dat(path: str | PathLike[str],
                           pointers: str | PathLike[str] | Mapping[str, tuple[str, int]], *, strict: bool = True,
                           checksum: bool = True, sha256: str | None = None) -> UserFileCheck:
    """:func:`check_dat_file` against ``dat_lfs_pointers.txt`` (its path, or its table already parsed).

    With ``strict`` (default) a file not listed or not matching raises :class:`~inertia.core.errors.DatasetError`
    saying what differs."""
    if isinstance(pointers, Mapping):
        table, where = pointers, "the pointer table"
    else:
        table, where = read_dat_pointers(pointers), str(pointers)
    check = check_dat_file(path, table, checksum=checksum, sha256=sha256)
    if strict and check.status == "unknown":
        raise DatasetError(f"{Path(path).name} is not listed in {where} (known: {', '.join(sorted(table))})")
    if strict and not check.ok:
        what = (f"size {check.size} bytes, expected {check.expected_size}" if check.status == "size-mismatch"
                else f"sha256 {check.sha256}, expected {check.expected_sha256}")
        raise DatasetError(f"{path}: does not match {where}: {what}")
    return check


def laid_out_from(root: Path) -> str | None:
    """Where a dataset folder was laid out from: its ``.inertia-source.json`` (fetch) or ``.shared-stamp``
    (unpack.sh), as one line; None when it has neither (copied by hand)."""
    src = root / ".inertia-source.json"
    if src.is_file():
        try:
            d = json.loads(src.read_text(encoding="utf-8"))
            urls = ", ".join(s.get("url", "?") for s in d.get("sources", []))
            return f"fetched {d.get('fetched_at', '?')} from {urls}"
        except (OSError, ValueError):
            return "fetched (.inertia-source.json unreadable)"
    stamp = root / ".shared-stamp"
    if stamp.is_file():
        return f"shared copy (unpack.sh, stamp {stamp.read_text(encoding='utf-8').strip()})"
    return None


def _check_user_files(spec: DatasetSpec, root: Path, checksums: bool, known: Mapping[str, str],
                      report: DatasetReport) -> None:
    pointers_file = root / POINTERS
    if pointers_file.is_file():
        pointers = read_dat_pointers(pointers_file)
    else:
        pointers = {n: (h, s) for n, h, s in spec.dat_pointers}
        report.notes.append(f"{POINTERS} absent: .dat files checked against the registry's copy of that table")
    for p in opportunity_dat_files(root):
        rel = p.relative_to(root).as_posix()
        report.user_files.append(check_dat_file(p, pointers, name=rel, checksum=checksums, sha256=known.get(rel)))
    bad = [u for u in report.user_files if not u.ok]
    if bad:
        report.problems.append(f"{len(bad)} .dat file(s) do not match {POINTERS}: "
                               + ", ".join(f"{u.path} ({u.status})" for u in bad))


def verify_dataset(name: str, home: str | PathLike[str] | None = None, *, checksums: bool = True,
                   workers: int | None = None) -> DatasetReport:
    """Verify one dataset of the data home (see the module docstring)."""
    spec = get(name)
    t0 = time.perf_counter()
    root = data_home(home) / name
    report = DatasetReport(name=name, path=str(root), present=root.is_dir())
    if not report.present:
        report.problems.append(f"absent: {root} does not exist (`inertia datasets fetch {name}`, or unpack.sh)")
        return report
    report.laid_out_from = laid_out_from(root)

    def expected_extra(rel: str) -> bool:
        return any(fnmatch(rel.rsplit("/", 1)[-1], pat) for pat in spec.user_files)

    digests: dict[str, str] = {}
    report.manifest = check_manifest(root, checksums=checksums, ignore_extra=expected_extra, workers=workers,
                                     digests_out=digests)
    m = report.manifest
    if m.status == "absent":
        report.notes.append("no MANIFEST.sha256: file contents not checked (a hand-copied original has none; "
                            "`inertia datasets fetch` writes one)")
    elif m.status == "failed":
        report.problems.append(f"MANIFEST.sha256: {len(m.missing)} missing, {len(m.extra)} extra, "
                               f"{len(m.mismatched)} mismatched of {m.listed} listed")
    for req in spec.required:
        if not (root / req).exists():
            report.problems.append(f"required {req} is missing")
    if not (root / spec.source_md).is_file():
        report.notes.append(f"{spec.source_md} is missing")

    items = list_items(name, root)
    report.counts = count_items(name, root, items)
    report.variants_matched = spec.matching_variants(report.counts)
    if report.variants_matched:
        report.variant = report.variants_matched[0]
    else:
        report.differences = {v.name: {k: [found, want] for k, (found, want) in v.differences(report.counts).items()}
                              for v in spec.variants}
        report.problems.append("counts match no known variant (" + ", ".join(
            f"{v.name}: " + ", ".join(f"{k} {f} != {w}" for k, (f, w) in report.differences[v.name].items())
            for v in spec.variants) + ")")
    if spec.dat_pointers:
        _check_user_files(spec, root, checksums, digests, report)
    report.ok = not report.problems
    report.seconds = round(time.perf_counter() - t0, 3)
    return report


def verify(name: str | Iterable[str] | None = None, home: str | PathLike[str] | None = None, *,
           checksums: bool = True, workers: int | None = None) -> VerifyReport:
    """Verify dataset ``name`` (a name, several names, or every known dataset when None) in the data home.

    Absent datasets are reported as absent; they make ``report.ok`` false only when asked for by name.
    """
    if name is None:
        names, requested = list(REGISTRY), None
    else:
        names = [name] if isinstance(name, str) else list(name)
        for n in names:
            get(n)
        requested = names
    reports = [verify_dataset(n, home, checksums=checksums, workers=workers) for n in names]
    return VerifyReport(home=str(data_home(home)), checksums=checksums, datasets=reports, requested=requested)
