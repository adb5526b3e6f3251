"""``MANIFEST.sha256`` files: hashing, reading, writing and checking a dataset folder against its manifest.

Format (as ``sha256sum`` writes it and ``sha256sum -c`` reads it): one line per file,
``<64 hex digits><two spaces>./<path relative to the dataset folder>``, sorted by path. The manifest never lists
itself nor the hidden stamps at the top of the dataset folder (``.shared-stamp``, ``.inertia-*``).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

from inertia.core.atomic import write_text
from inertia.core.errors import DatasetError
from inertia.core.results import ResultMixin

__all__ = [
    "MANIFEST_NAME",
    "ManifestCheck",
    "check_manifest",
    "is_bookkeeping",
    "list_files",
    "read_manifest",
    "sha256_file",
    "write_manifest",
]

MANIFEST_NAME = "MANIFEST.sha256"
_BUFFER = 4 * 1024 * 1024  # 4 MiB reads: hashlib releases the GIL on big buffers


def sha256_file(path: str | PathLike[str]) -> str:
    """The sha256 (hex) of a file, read in 4 MiB blocks."""
    h = hashlib.sha256()
    buf = bytearray(_BUFFER)
    view = memoryview(buf)
    with open(path, "rb", buffering=0) as f:
        while n := f.readinto(buf):
            h.update(view[:n])
    return h.hexdigest()


def is_bookkeeping(rel: str) -> bool:
    """Whether a path relative to a dataset folder is the manifest or a hidden stamp (never listed)."""
    return rel == MANIFEST_NAME or ("/" not in rel and rel.startswith("."))


def list_files(root: Path) -> list[str]:
    """Every regular file under ``root`` as a sorted ``/``-separated relative path, bookkeeping files left out."""
    out: list[str] = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        rel_dir = Path(dirpath).relative_to(root).as_posix()
        for fn in filenames:
            rel = fn if rel_dir == "." else f"{rel_dir}/{fn}"
            if not is_bookkeeping(rel):
                out.append(rel)
    return sorted(out)


def read_manifest(path: str | PathLike[str]) -> dict[str, str]:
    """``{relative path: sha256}`` from a manifest file (paths without the leading ``./``)."""
    path = Path(path)
    out: dict[str, str] = {}
    with open(path, encoding="utf-8") as f:
        for i, line in enumerate(f, 1):
            line = line.rstrip("\n").rstrip("\r")
            if not line.strip():
                continue
            digest, sep, rel = line.partition("  ")
            if not sep:  # sha256sum's binary mode: "<digest> *<path>"
                digest, sep, rel = line.partition(" *")
            digest = digest.strip().lower()
            if not sep or len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
                raise DatasetError(f"{path}, line {i}: not a sha256sum line (expected '<64 hex>  ./<path>'): {line!r}")
            rel = rel[2:] if rel.startswith("./") else rel
            out[rel] = digest
    return out


def write_manifest(root: Path, digests: Mapping[str, str]) -> Path:
    """Write ``root/MANIFEST.sha256`` for ``{relative path: sha256}`` (sorted by path); return its path.

    Atomic (:func:`inertia.core.atomic.write_text`): a unique temporary file replaces the manifest, so a reader or a
    concurrent writer never sees half a manifest. Raises :class:`DatasetError` naming the file when it cannot be
    written (no space left, not writable).
    """
    lines = [f"{digests[rel]}  ./{rel}\n" for rel in sorted(digests)]
    target = Path(root) / MANIFEST_NAME
    try:
        write_text(target, "".join(lines))
    except OSError as exc:  # atomic's message names the file and the reason
        raise DatasetError(exc.strerror or str(exc)) from exc
    return target


@dataclass
class ManifestCheck(ResultMixin):
    """The result of checking a dataset folder against its ``MANIFEST.sha256``.

    ``status``: ``"ok"``, ``"failed"`` (something missing, extra or mismatched) or ``"absent"`` (no manifest).
    ``missing``: listed but not on disk; ``extra``: on disk but not listed (user files the dataset expects, such as
    OPPORTUNITY ``.dat`` files, are left out of ``extra``); ``mismatched``: sha256 differs. ``hashed`` is the
    number of files hashed, ``bytes`` their total size; ``checksums`` says whether contents were hashed at all.
    """

    status: str
    listed: int = 0
    hashed: int = 0
    bytes: int = 0
    checksums: bool = True
    missing: list[str] = field(default_factory=list)
    extra: list[str] = field(default_factory=list)
    mismatched: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ManifestCheck:
        return cls(**dict(d))


def hash_many(paths: Iterable[Path], *, workers: int | None = None) -> list[str]:
    """sha256 of several files, in order, on a small thread pool (hashing releases the GIL)."""
    paths = list(paths)
    if workers is None:
        workers = min(4, os.cpu_count() or 1)
    if workers <= 1 or len(paths) < 2:
        return [sha256_file(p) for p in paths]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(sha256_file, paths, chunksize=8))


def check_manifest(root: Path, *, checksums: bool = True, ignore_extra: Callable[[str], bool] | None = None,
                   workers: int | None = None, digests_out: dict[str, str] | None = None) -> ManifestCheck:
    """Check the folder ``root`` against ``root/MANIFEST.sha256``.

    ``checksums=False`` compares the file lists only. ``ignore_extra(rel)`` returns True for unlisted files that
    are expected (and checked elsewhere). ``digests_out``, when given, receives ``{relative path: sha256}`` of
    every file hashed (so a caller need not hash a file twice).
    """
    mpath = root / MANIFEST_NAME
    if not mpath.is_file():
        return ManifestCheck(status="absent", checksums=checksums)
    listed = read_manifest(mpath)
    on_disk = set(list_files(root))
    missing = sorted(set(listed) - on_disk)
    extra = sorted(r for r in on_disk - set(listed) if not (ignore_extra and ignore_extra(r)))
    present = sorted(set(listed) & on_disk)
    mismatched: list[str] = []
    n_bytes = sum((root / r).stat().st_size for r in present)
    if checksums:
        digests = hash_many([root / r for r in present], workers=workers)
        mismatched = [r for r, d in zip(present, digests, strict=True) if d != listed[r]]
        if digests_out is not None:
            digests_out.update(zip(present, digests, strict=True))
    status = "ok" if not (missing or extra or mismatched) else "failed"
    return ManifestCheck(status=status, listed=len(listed), hashed=len(present) if checksums else 0,
                         bytes=n_bytes, checksums=checksums, missing=missing, extra=extra, mismatched=mismatched)
