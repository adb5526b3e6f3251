"""Fetch a dataset's public original into the data home: streaming, resumable when safe, verified, bounded,
atomic.

:func:`fetch` does, under a lock per dataset and home (:mod:`filelock`; a second fetch of the same dataset fails at
once with :class:`FetchError`, or waits ``lock_timeout`` seconds), for each archive of the dataset
(:attr:`DatasetSpec.sources`):

1. **download** it to ``HOME/.inertia-downloads/<filename>.part``, streaming in 1 MiB blocks with a progress
   callback. A ``.part`` left by an interrupted run is resumed with an HTTP ``Range`` request only when the server
   gave a validator for it (``If-Range`` with the ETag / Last-Modified seen first, so a changed file restarts
   instead of mixing); without one the download starts again from zero. A dropped connection is retried
   (``retries`` times), then :class:`FetchError` says what the next run will do. A download larger than the
   dataset's bound (:func:`inertia.datasets.layout.bounds`) is refused;
2. **verify** it: the byte count against the size the server announced and the size it was told (``size=`` or the
   registry), the sha256 against ``sha256=`` / the registry / the sha256 recorded at the first download of that
   archive (``HOME/.inertia-fetch.json``); a mismatch removes the download and raises :class:`FetchError`;
3. **plan** the layout from the archive's directory and refuse, before writing anything: members the layout maps
   that are links, devices or FIFOs, have unsafe names or map to unsafe paths; members or totals (files, bytes)
   beyond the dataset's bounds or the free disk space. Only mapped members are extracted; a nested archive is
   opened only when the dataset's bounds name it (:attr:`~inertia.datasets.layout.Bounds.nested`);
4. **extract** into a temporary folder inside the home (``HOME/.inertia-tmp-NAME-*``), reading every member of the
   archive once: mapped members are written, the others read for their CRC check only. A damaged archive (not a
   zip, a bad CRC, a corrupt deflate stream) removes the download; a write error (ENOSPC) is a FetchError naming
   the archive, the member and the file; either way nothing is laid out;
5. check what it can: every extracted file that the dataset's current ``MANIFEST.sha256`` (the shared copy) also
   lists must have the same sha256 (except the files the shared subset changed by design, such as HAPT's
   ``labels.txt``); OPPORTUNITY ``.dat`` files against their published sha256/size; Git LFS pointers are refused;
6. write ``SOURCE.md`` (when the archive has none), ``MANIFEST.sha256`` of everything extracted and
   ``.inertia-source.json`` (what it was laid out from), then **rename** the folder into place (the old one moved
   aside first and removed after). An interrupted fetch never leaves a half dataset at ``HOME/NAME``. Only then is
   the archive's sha256 recorded as its first download.

The public originals cannot be reached from every machine: the URL of each archive can be overridden by the
``url`` argument, by ``$INERTIA_FETCH_URL_<NAME>`` (``<NAME>`` upper-cased, ``-`` as ``_``; for a dataset with
several archives ``$INERTIA_FETCH_URL_<NAME>_<KEY>``), or by a mirror base ``base_url`` /
``$INERTIA_FETCH_BASE_URL`` that serves each archive under its :attr:`Source.filename`. A local path is accepted as
a URL. The library never prints: progress goes to the ``progress`` callback.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import hashlib
import http.client
import json
import math
import os
import re
import secrets
import shutil
import stat
import tempfile
import urllib.error
import urllib.parse
import urllib.request
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from os import PathLike
from pathlib import Path, PurePosixPath
from typing import Any, BinaryIO

from filelock import FileLock, Timeout

from inertia.core.atomic import write_text
from inertia.core.errors import FetchError, ValidationError
from inertia.core.results import ResultMixin
from inertia.datasets.home import data_home
from inertia.datasets.layout import Bounds, bounds, count_items, list_items
from inertia.datasets.manifest import MANIFEST_NAME, read_manifest, sha256_file, write_manifest
from inertia.datasets.registry import DatasetSpec, Source, get

__all__ = [
    "BASE_URL_ENV",
    "FETCH_RECORD",
    "FetchProgress",
    "FetchResult",
    "fetch",
    "resolve_urls",
]

BASE_URL_ENV = "INERTIA_FETCH_BASE_URL"
FETCH_RECORD = ".inertia-fetch.json"
DOWNLOADS = ".inertia-downloads"
SOURCE_STAMP = ".inertia-source.json"
_CHUNK = 1 << 20
_LFS_HEADER = b"version https://git-lfs.github.com/spec/"


@dataclass
class FetchProgress(ResultMixin):
    """One progress report. ``phase``: ``"download"`` (``done``/``total`` bytes; ``total`` None when the server
    does not say), ``"verify"`` (bytes hashed), ``"extract"`` (uncompressed bytes of the archive's members
    done / total), ``"done"`` (``done`` = ``total`` = files laid out).
    ``resumed_from`` is the byte offset a resumed download started at (0 for a fresh one)."""

    dataset: str
    source: str
    url: str
    phase: str
    done: int
    total: int | None
    resumed_from: int = 0


ProgressCallback = Callable[[FetchProgress], None]


@dataclass
class FetchResult(ResultMixin):
    """What :func:`fetch` laid out. ``sources``: per archive its url, filename, size, sha256, ``resumed_from``
    (bytes already there from an interrupted run), ``reused`` (a kept complete archive was used) and
    ``first_download`` (its sha256 was recorded now). ``reference_checked``: extracted files compared with the
    previous ``MANIFEST.sha256``."""

    name: str
    path: str
    files: int
    bytes: int
    sources: list[dict[str, Any]]
    counts: dict[str, int] = field(default_factory=dict)
    variant: str | None = None
    reference_checked: int = 0
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# ---------------------------------------------------------------------------------------------------- URLs
def _env_key(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]", "_", name).upper()


def _as_url(value: str) -> str:
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]*://", value):
        return value
    return Path(value).expanduser().absolute().as_uri()  # a local file path


def resolve_urls(name: str, url: str | Sequence[str] | Mapping[str, str] | None = None,
                 base_url: str | None = None) -> dict[str, str]:
    """``{source key: URL}`` for dataset ``name``, applying the overrides in the order of the module docstring."""
    spec = get(name)
    keys = [s.key for s in spec.sources]
    given: dict[str, str] = {}
    if isinstance(url, str):
        if len(keys) != 1:
            raise FetchError(f"dataset {name!r} has {len(keys)} archives ({', '.join(keys)}): give one URL per "
                             "archive (url=[...] in that order, or {key: url}; CLI --url once per archive, or "
                             "--url KEY=URL)")
        given = {keys[0]: url}
    elif isinstance(url, Mapping):
        unknown = set(url) - set(keys)
        if unknown:
            raise FetchError(f"dataset {name!r} has no archive {sorted(unknown)}; its archives: {', '.join(keys)}")
        given = dict(url)
    elif url is not None:
        urls = list(url)
        if len(urls) > len(keys):
            raise FetchError(f"dataset {name!r} has {len(keys)} archive(s) ({', '.join(keys)}), got {len(urls)} URLs "
                             "(CLI: one --url per archive, in that order)")
        given = dict(zip(keys, urls, strict=False))
    base = base_url or os.environ.get(BASE_URL_ENV) or None
    out: dict[str, str] = {}
    for s in spec.sources:
        env = f"INERTIA_FETCH_URL_{_env_key(name)}" + ("" if len(keys) == 1 else f"_{_env_key(s.key)}")
        if s.key in given:
            out[s.key] = _as_url(given[s.key])
        elif os.environ.get(env):
            out[s.key] = _as_url(os.environ[env])
        elif base:
            out[s.key] = _as_url(base).rstrip("/") + "/" + urllib.parse.quote(s.filename)
        else:
            out[s.key] = s.url
    return out


# ---------------------------------------------------------------------------------------------------- records
def _now() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _read_json(path: Path) -> dict[str, Any]:
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
        return d if isinstance(d, dict) else {}
    except FileNotFoundError:
        return {}
    except (OSError, ValueError) as exc:
        raise FetchError(f"{path} is not readable JSON ({exc}); move it aside to start a new record") from exc


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    try:
        write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")
    except OSError as exc:  # atomic's message names the file and the reason
        raise FetchError(exc.strerror or str(exc)) from exc


def _record_key(name: str, source: Source) -> str:
    return f"{name}/{source.key}/{source.filename}"


# ---------------------------------------------------------------------------------------------------- download
_CONTENT_RANGE = re.compile(r"bytes\s+(\d+)-(\d+)/(\d+|\*)")


def _os_reason(exc: OSError) -> str:
    return "no space left on the device" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))


def _drop_download(part: Path) -> None:
    part.unlink(missing_ok=True)
    part.with_name(part.name + ".json").unlink(missing_ok=True)


def _validator(meta: Mapping[str, Any]) -> str | None:
    """The ETag (else Last-Modified) a server gave for the bytes already in a ``.part``: the only proof that a
    resumed range belongs to the same file."""
    return meta.get("etag") or meta.get("last_modified") or None


def _download(dataset: str, source: Source, url: str, part: Path, *, expected_size: int | None, max_bytes: int,
              progress: ProgressCallback | None, retries: int, timeout: float, chunk_size: int) -> int:
    """Download ``url`` into ``part``, resuming what is there only when the server gave a validator for it.

    Returns the number of bytes already present when this call started (0 for a fresh download). Refuses a file
    larger than ``max_bytes`` (announced or streamed).
    """
    meta_path = part.with_name(part.name + ".json")
    meta = _read_json(meta_path) if meta_path.exists() else {}
    if part.exists() and (meta.get("url") != url or not _validator(meta)):
        _drop_download(part)  # another URL, or no way to tell whether the remote file changed since: start again
        meta = {}
    resumed_from: int | None = None
    attempt = 0
    while True:
        have = part.stat().st_size if part.exists() else 0
        if have and not _validator(meta):  # a dropped connection of a server without validators
            _drop_download(part)
            have = 0
        headers = {"User-Agent": "inertia-datasets/0.1", "Accept-Encoding": "identity"}
        if have:
            headers["Range"] = f"bytes={have}-"
            headers["If-Range"] = str(_validator(meta))
        try:
            resp = urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=timeout)
        except urllib.error.HTTPError as exc:
            if exc.code == 416 and have:
                m = re.match(r"bytes\s+\*/(\d+)", exc.headers.get("Content-Range", "") or "")
                if m and int(m.group(1)) == have:  # complete as far as the size goes; the archive check decides
                    return have if resumed_from is None else resumed_from
                _drop_download(part)
                meta = {}
                continue
            if exc.code >= 500 and attempt < retries:  # a server-side hiccup: try again
                attempt += 1
                continue
            raise FetchError(f"{url}: HTTP {exc.code} {exc.reason}") from exc
        except (urllib.error.URLError, http.client.HTTPException, OSError) as exc:
            if attempt < retries:
                attempt += 1
                continue
            raise FetchError(f"{url} is unreachable ({getattr(exc, 'reason', exc)}). Give a mirror or a local copy: "
                             "url=URL or base_url=MIRROR (CLI --url URL or --base-url MIRROR), "
                             f"${BASE_URL_ENV}, or $INERTIA_FETCH_URL_{_env_key(dataset)}") from exc
        with resp:
            status = getattr(resp, "status", None) or 200
            etag, last_modified = resp.headers.get("ETag"), resp.headers.get("Last-Modified")
            total: int | None
            if status == 206:
                m = _CONTENT_RANGE.match(resp.headers.get("Content-Range", ""))
                same_file = (etag or last_modified) is None or _validator(meta) in (etag, last_modified)
                if not m or int(m.group(1)) != have or not same_file:
                    _drop_download(part)  # another range than asked, or another file: start again
                    meta = {}
                    attempt += 1
                    if attempt > retries:
                        raise FetchError(f"{url}: the server answered a different range or file than requested; "
                                         "the partial download was removed: fetch again")
                    continue
                total = None if m.group(3) == "*" else int(m.group(3))
                mode, offset = "ab", have
            else:
                length = resp.headers.get("Content-Length")
                total = int(length) if length and length.isdigit() else None
                mode, offset = "wb", 0
            if resumed_from is None:
                resumed_from = offset
            if expected_size is not None and total is not None and total != expected_size:
                _drop_download(part)
                raise FetchError(f"{url}: the server announces {total} bytes, expected {expected_size}")
            if total is not None and total > max_bytes:
                _drop_download(part)
                raise FetchError(f"{url}: the server announces {total} bytes; an archive of {dataset} is at most "
                                 f"{max_bytes} bytes (inertia.datasets.layout.BOUNDS): the wrong file?")
            meta = {"url": url, "etag": etag, "last_modified": last_modified, "total": total}
            _write_json(meta_path, meta)
            def report(done: int, total: int | None, _offset: int = offset) -> None:
                if progress:
                    progress(FetchProgress(dataset, source.key, url, "download", done, total, _offset))

            done, cause = _stream(resp, part, mode, offset, total, max_bytes, chunk_size, report)
        if done > max_bytes:
            _drop_download(part)
            raise FetchError(f"{url}: more than {max_bytes} bytes received; an archive of {dataset} is at most that "
                             "(inertia.datasets.layout.BOUNDS): the wrong file? The download was removed")
        if total is not None and done > total:
            _drop_download(part)
            raise FetchError(f"{url}: received more bytes ({done}) than the server announced ({total})")
        if cause is None and (total is None or done == total):
            return resumed_from or 0
        if attempt < retries:
            attempt += 1
            continue
        how = ("run the same fetch again to resume" if _validator(meta) else
               "the server gives no ETag or Last-Modified, so the next fetch starts again from the beginning")
        raise FetchError(f"{url}: download interrupted after {done} of {total if total is not None else '?'} bytes"
                         f"{f' ({cause})' if cause else ''}; {part} is kept: {how}")


def _stream(resp: BinaryIO, part: Path, mode: str, done: int, total: int | None, max_bytes: int, chunk_size: int,
            report: Callable[[int, int | None], None]) -> tuple[int, BaseException | None]:
    """Append (``"ab"``) or write (``"wb"``) the response body to ``part``. Returns the bytes in ``part`` and the
    network error that stopped it (None when the body ended). A write error (ENOSPC ...) raises FetchError."""
    cause: BaseException | None = None
    try:
        with open(part, mode) as f:
            report(done, total)
            while True:
                try:
                    block = resp.read(chunk_size)
                except (OSError, http.client.HTTPException) as exc:  # connection reset, timeout, IncompleteRead
                    cause = exc
                    break
                if not block:
                    break
                f.write(block)
                done += len(block)
                report(done, total)
                if (total is not None and done > total) or done > max_bytes:
                    break
    except OSError as exc:  # only writes are left in here: the reads' errors are caught above
        raise FetchError(f"could not write the download {part}: {_os_reason(exc)} (after {done} bytes); free some "
                         "space and fetch again") from exc
    return done, cause


def _sha256_with_progress(path: Path, dataset: str, source: Source, url: str,
                          progress: ProgressCallback | None) -> str:
    h = hashlib.sha256()
    total = path.stat().st_size
    done = 0
    with open(path, "rb") as f:
        while block := f.read(4 * _CHUNK):
            h.update(block)
            done += len(block)
            if progress:
                progress(FetchProgress(dataset, source.key, url, "verify", done, total))
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------------- extract
_LAID_OUT_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
_SPECIAL = {stat.S_IFLNK: "a symbolic link", stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
            stat.S_IFIFO: "a FIFO", stat.S_IFSOCK: "a socket", stat.S_IFDIR: "a directory"}
# what zipfile raises for a damaged member: a bad CRC or header, a truncated or corrupt deflate stream
_DAMAGED = (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, zlib.error, RuntimeError, NotImplementedError,
            ValueError)
_DISK_MARGIN = 64 << 20  # kept free on the home's device after a layout


class _DamagedArchive(FetchError):
    """An archive that is not a readable zip or whose member fails its CRC check: the download is removed."""


def _safe_target(target: str, member: str) -> str:
    p = PurePosixPath(target)
    if p.is_absolute() or any(part in ("", ".", "..") for part in p.parts) or "\\" in target:
        raise FetchError(f"archive member {member!r} maps to an unsafe path {target!r}")
    return p.as_posix()


def _unsafe_name(name: str) -> bool:
    """Whether an archive member's own name is absolute, climbs out (``..``) or holds a NUL or a drive letter."""
    return (name.startswith("/") or re.match(r"^[A-Za-z]:", name) is not None or "\x00" in name
            or ".." in PurePosixPath(name).parts)


def _special_kind(info: zipfile.ZipInfo) -> str | None:
    """What a member is when its Unix mode says it is not a regular file (a link, a device ...), else None."""
    return _SPECIAL.get(stat.S_IFMT(info.external_attr >> 16))


@dataclass
class _Entry:
    info: zipfile.ZipInfo
    name: str  # as listed in its archive (a GitHub archive's top folder removed)
    member: str  # as the layout sees it (inside a nested archive: prefixed with the nested archive's path)
    action: str  # "extract" (to target), "open" (a nested archive the layout opens), "check" (CRC only), "skip"
    target: str | None = None


@dataclass
class _Plan:
    label: str  # the archive as messages name it
    zf: zipfile.ZipFile
    entries: list[_Entry]
    out_bytes: int  # laid out (mapped members)
    scratch_bytes: int  # nested archives copied aside to be opened

    @property
    def n_files(self) -> int:
        return sum(e.action == "extract" for e in self.entries)

    @property
    def read_bytes(self) -> int:
        return sum(e.info.file_size for e in self.entries if e.action != "skip")


@dataclass
class _Extracted:
    digests: dict[str, str] = field(default_factory=dict)
    sizes: dict[str, int] = field(default_factory=dict)
    duplicates: list[str] = field(default_factory=list)
    lfs_pointers: list[str] = field(default_factory=list)
    lfs_skipped: list[str] = field(default_factory=list)
    unopened: list[str] = field(default_factory=list)  # nested archives the layout does not open
    planned: set[str] = field(default_factory=set)  # targets taken
    planned_bytes: int = 0
    planned_files: int = 0


def _open_zip(path: Path, label: str) -> zipfile.ZipFile:
    try:
        return zipfile.ZipFile(path)
    except (*_DAMAGED, OSError) as exc:
        raise _DamagedArchive(f"{label} is not a zip archive ({exc}); was an error page downloaded, or is it "
                              "truncated?") from exc


def _refusal(dataset: str, label: str, e: _Entry, limit: int, what: str) -> str | None:
    """Why member ``e`` (to be laid out as ``what``) is refused, or None."""
    info = e.info
    kind = _special_kind(info)
    if kind:
        return (f"member {e.name!r} (mapped to {what}) is {kind}, not a regular file; links and special files are "
                "refused")
    if _unsafe_name(info.filename.replace("\\", "/")):
        return f"member {e.name!r} has an unsafe name (absolute, '..', a drive letter or NUL)"
    if info.flag_bits & 0x1:
        return f"member {e.name!r} is encrypted"
    if info.compress_type not in _LAID_OUT_METHODS:
        return (f"member {e.name!r} uses compression method {info.compress_type}; only stored and deflated members "
                "are laid out")
    if info.file_size > limit:
        return (f"member {e.name!r} would lay out {info.file_size} bytes as {what}; a file of {dataset} holds at most "
                f"{limit} bytes (inertia.datasets.layout.BOUNDS): a zip bomb or the wrong archive")
    return None


def _plan(zf: zipfile.ZipFile, label: str, dataset: str, source: Source, limits: Bounds, out: _Extracted, *,
          prefix: str, strip_top: bool, depth: int) -> _Plan:
    """Read the archive's directory and decide what each member becomes; refuse (FetchError) before anything is
    written: links and special files, unsafe names, members or totals beyond the dataset's bounds."""
    infos = [i for i in zf.infolist() if not i.is_dir()]
    names = [i.filename.replace("\\", "/") for i in infos]
    if strip_top:
        tops = {n.split("/", 1)[0] for n in names}
        if len(tops) != 1 or any("/" not in n for n in names):
            raise FetchError(f"{dataset}: {label}: a GitHub repository archive has one top folder "
                             f"'<repo>-<commit>/'; found {sorted(tops)[:5]}")
        names = [n.split("/", 1)[1] for n in names]
    declared = sum(i.file_size for i in infos)
    if declared > limits.max_archive_bytes:
        raise FetchError(f"{dataset}: {label}: its {len(infos)} members hold {declared} bytes uncompressed; an "
                         f"archive of {dataset} holds at most {limits.max_archive_bytes} "
                         "(inertia.datasets.layout.BOUNDS): a zip bomb or the wrong archive; nothing was written")
    entries: list[_Entry] = []
    for info, name in zip(infos, names, strict=True):
        member = prefix + name
        target = source.map(member)
        e = _Entry(info, name, member, "check")
        if target is not None:
            try:
                target = _safe_target(target, member)
            except FetchError as exc:
                raise FetchError(f"{dataset}: {label}: {exc}; nothing was written") from None
            if target in out.planned:
                out.duplicates.append(member)
            else:
                e.action, e.target = "extract", target
                why = _refusal(dataset, label, e, limits.max_file_bytes, repr(target))
                if why:
                    raise FetchError(f"{dataset}: {label}: {why}; nothing was written")
                out.planned.add(target)
        elif name.lower().endswith(".zip") and depth < 2 and limits.opens(member):
            e.action = "open"
            why = _refusal(dataset, label, e, limits.max_archive_bytes, "a nested archive")
            if why:
                raise FetchError(f"{dataset}: {label}: {why}; nothing was written")
        elif name.lower().endswith(".zip"):
            out.unopened.append(member)
        if e.action == "check" and (info.compress_type not in _LAID_OUT_METHODS or info.flag_bits & 0x1):
            e.action = "skip"  # never read: neither laid out nor needed for the CRC check of what is
        entries.append(e)
    return _Plan(label, zf, entries, sum(e.info.file_size for e in entries if e.action == "extract"),
                 sum(e.info.file_size for e in entries if e.action == "open"))


def _check_budget(plans: Sequence[_Plan], dataset: str, limits: Bounds, out: _Extracted, where: Path) -> None:
    """Refuse (before writing) what would exceed the dataset's bounds or the free space on ``where``'s device."""
    label = " + ".join(p.label for p in plans)
    n_files = out.planned_files + sum(p.n_files for p in plans)
    n_bytes = out.planned_bytes + sum(p.out_bytes for p in plans)
    if n_files > limits.max_files:
        raise FetchError(f"{dataset}: {label}: would lay out {n_files} files; {dataset} holds at most "
                         f"{limits.max_files} (inertia.datasets.layout.BOUNDS): the wrong archive? Nothing was written")
    if n_bytes > limits.max_total_bytes:
        raise FetchError(f"{dataset}: {label}: would lay out {n_bytes} bytes; {dataset} holds at most "
                         f"{limits.max_total_bytes} (inertia.datasets.layout.BOUNDS): a zip bomb or the wrong archive; "
                         "nothing was written")
    need = sum(p.out_bytes + p.scratch_bytes for p in plans)
    free = shutil.disk_usage(where).free
    if need + _DISK_MARGIN > free:
        raise FetchError(f"{dataset}: {label}: laying it out needs {need} bytes (+ {_DISK_MARGIN} kept spare) on the "
                         f"device of {where}, only {free} are free; free some space (or fetch into another data home) "
                         "and fetch again; nothing was written")
    out.planned_files = n_files
    out.planned_bytes = n_bytes


def _blocks(plan: _Plan, e: _Entry) -> Iterator[bytes]:
    """The member's bytes in blocks; a damaged member (bad CRC, corrupt deflate stream, truncated) raises
    :class:`_DamagedArchive` naming the archive and the member."""
    n = 0
    try:
        with plan.zf.open(e.info) as src:
            while block := src.read(_CHUNK):
                n += len(block)
                if n > e.info.file_size:  # zipfile stops at the declared size; kept as a second guard
                    raise zipfile.BadZipFile(f"more bytes than the {e.info.file_size} declared")
                yield block
    except _DAMAGED as exc:
        raise _DamagedArchive(f"{plan.label}: member {e.name!r} is damaged ({exc})") from exc


def _write_member(plan: _Plan, e: _Entry, path: Path) -> tuple[str, int, bytes]:
    """Copy member ``e`` to ``path``; its sha256, size and first bytes. A write error (ENOSPC ...) raises
    FetchError naming the archive, the member and the file."""
    h = hashlib.sha256()
    n = 0
    head = b""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as f:
            for block in _blocks(plan, e):
                if not head:
                    head = block[:64]
                h.update(block)
                f.write(block)
                n += len(block)
    except OSError as exc:
        raise FetchError(f"{plan.label}: member {e.name!r}: could not write {path.name} ({_os_reason(exc)}); "
                         "nothing was laid out") from exc
    return h.hexdigest(), n, head


def _run(plan: _Plan, dataset: str, source: Source, limits: Bounds, dest: Path, scratch: Path, out: _Extracted, *,
         depth: int, report: Callable[[int, int], None] | None) -> None:
    """Read every member of a planned archive once, in archive order: extract the mapped ones, open the nested
    archives the layout names, and read the rest for their CRC check only."""
    total = plan.read_bytes
    done = 0
    for e in plan.entries:
        if report:
            report(done, total)
        if e.action == "extract" and e.target is not None:
            digest, n, head = _write_member(plan, e, dest / e.target)
            out.digests[e.target] = digest
            out.sizes[e.target] = n
            if n < 1024 and head.startswith(_LFS_HEADER):
                out.lfs_pointers.append(e.target)
        elif e.action == "open":
            _run_nested(plan, e, dataset, source, limits, dest, scratch, out, depth=depth)
        elif e.action == "check":
            for _ in _blocks(plan, e):
                pass
        if e.action != "skip":
            done += e.info.file_size
    if report:
        report(total, total)


def _run_nested(plan: _Plan, e: _Entry, dataset: str, source: Source, limits: Bounds, dest: Path, scratch: Path,
                out: _Extracted, *, depth: int) -> None:
    inner = scratch / f"nested-{secrets.token_hex(4)}.zip"
    _write_member(plan, e, inner)
    try:
        with open(inner, "rb") as f:
            if e.info.file_size < 1024 and f.read(64).startswith(_LFS_HEADER):
                out.lfs_skipped.append(e.member)  # a Git LFS pointer in place of a nested zip: said in the result
                return
        label = f"{e.name} (inside {plan.label})"
        with _open_zip(inner, label) as zf:
            sub = _plan(zf, label, dataset, source, limits, out, prefix=e.member[:-4] + "/", strip_top=False,
                        depth=depth + 1)
            _check_budget([sub], dataset, limits, out, dest)
            _run(sub, dataset, source, limits, dest, scratch, out, depth=depth + 1, report=None)
    finally:
        inner.unlink(missing_ok=True)


def _source_md(spec: DatasetSpec, fetched: list[dict[str, Any]]) -> str:
    lines = [f"# {spec.name}", "", spec.title, "", spec.description, "", f"License: {spec.license}",
             f"Cite: {spec.citation}", f"Rate: {spec.rate}", f"Homepage: {spec.homepage}", "",
             f"Layout (data home): {spec.layout}", "", "Laid out by `inertia datasets fetch` from:"]
    for s in fetched:
        lines.append(f"- {s['url']} ({s['size']} bytes, sha256 {s['sha256']}), {s['fetched_at']}")
    lines += ["", "MANIFEST.sha256 lists every file with its sha256.", ""]
    return "\n".join(lines)


def _pointer_table(spec: DatasetSpec) -> str:
    lines = ["# sha256 and size of the OPPORTUNITY .dat files (inertia's registry; from the Git LFS pointers of "
             "abdulsaboor938/HAR@4ea111fce75cd337548e88e3917e1bba8da2700a)", "# path oid_sha256 size_bytes"]
    lines += [f"{n} {h} {s}" for n, h, s in spec.dat_pointers]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------------- lock
@contextlib.contextmanager
def _lock(path: Path, busy: str, timeout: float) -> Iterator[None]:
    """Hold the file lock ``path`` (:mod:`filelock`: released by the OS when the holder dies, so never stale);
    ``timeout`` seconds to wait for another holder (0: fail at once; inf: wait), then FetchError(``busy``)."""
    lock = FileLock(path, timeout=-1 if math.isinf(timeout) else timeout)
    try:
        lock.acquire()
    except Timeout:
        raise FetchError(busy) from None
    except OSError as exc:
        raise FetchError(f"cannot take the lock {path}: {_os_reason(exc)}") from exc
    try:
        yield
    finally:
        lock.release()


def _recover(root: Path, name: str) -> list[str]:
    """Clean up after a fetch of ``name`` that was killed (under the lock, so no other fetch of it runs):
    temporary folders are removed; a previous dataset folder moved aside is put back when ``NAME`` is missing
    (killed between the two renames), else removed. Returns what was done."""
    done = []
    for tmp in sorted(root.glob(f".inertia-tmp-{name}-*")):
        shutil.rmtree(tmp, ignore_errors=True)
        done.append(f"removed the temporary folder {tmp.name} of an interrupted fetch")
    for old in sorted(root.glob(f".inertia-old-{name}-*")):
        if not (root / name).exists():
            os.rename(old, root / name)
            done.append(f"put back {name} from {old.name} (a fetch was interrupted while replacing it)")
        else:
            shutil.rmtree(old, ignore_errors=True)
            done.append(f"removed {old.name} left by an interrupted fetch")
    return done


def _update_record(record_path: Path, name: str, sources: Sequence[Source], fetched: list[dict[str, Any]]) -> None:
    """Add the first-download sha256 of each archive to the home's record (a read-modify-write under a lock of its
    own: fetches of other datasets in the same home write the same file)."""
    with _lock(record_path.parent / DOWNLOADS / "record.lock",
               f"{record_path} is locked by another fetch for over a minute", 60.0):
        records = _read_json(record_path)
        for source, info in zip(sources, fetched, strict=True):
            key = _record_key(name, source)
            rec = records.get(key) or {"sha256": info["sha256"], "size": info["size"], "first_url": info["url"],
                                       "first_fetched": info["fetched_at"]}
            rec["last_fetched"] = info["fetched_at"]
            records[key] = rec
        _write_json(record_path, records)


# ---------------------------------------------------------------------------------------------------- fetch
def fetch(name: str, home: str | PathLike[str] | None = None, *,
          url: str | Sequence[str] | Mapping[str, str] | None = None, base_url: str | None = None,
          progress: ProgressCallback | None = None, size: int | None = None, sha256: str | None = None,
          retries: int = 2, timeout: float = 60.0, keep_archive: bool = False,
          reference_manifest: str | PathLike[str] | None = None, strict: bool = True,
          chunk_size: int = _CHUNK, lock_timeout: float = 0.0) -> FetchResult:
    """Download dataset ``name``'s public original and lay it out at ``HOME/NAME`` (see the module docstring).

    Parameters
    ----------
    name : str
        A dataset of the registry.
    home : path, optional
        The data home (default: :func:`~inertia.datasets.home.data_home`).
    url, base_url : optional
        Where to download from (see :func:`resolve_urls`).
    progress : callable, optional
        Receives :class:`FetchProgress` reports.
    size, sha256 : optional
        What the archive must be (one-archive datasets only): bytes and hex digest.
    retries : int
        How often a dropped connection is retried within this call.
    timeout : float
        Seconds of network silence before a connection counts as dropped.
    keep_archive : bool
        Keep the verified archive in ``HOME/.inertia-downloads`` (a later fetch reuses it).
    reference_manifest : path, optional
        A ``MANIFEST.sha256`` to check the extracted files against (default: the dataset's current one).
    strict : bool
        False records mismatches against the reference as notes instead of failing.
    chunk_size : int
        Bytes per read of the download.
    lock_timeout : float
        Seconds to wait while another fetch of the same dataset into the same home runs (0: fail at once with
        :class:`FetchError`; ``math.inf``: wait for it).

    Returns
    -------
    FetchResult

    Raises
    ------
    FetchError
        The dataset folder is then left as it was.
    """
    spec = get(name)
    if (size is not None or sha256 is not None) and len(spec.sources) != 1:
        raise FetchError(f"size=/sha256= (CLI --size/--sha256) need a one-archive dataset; {name!r} has "
                         f"{len(spec.sources)} archives")
    if not isinstance(lock_timeout, int | float) or math.isnan(lock_timeout) or lock_timeout < 0:
        raise ValidationError(f"lock_timeout must be seconds >= 0 (or math.inf), not {lock_timeout!r}")
    limits = bounds(name)
    root = data_home(home)
    try:
        root.mkdir(parents=True, exist_ok=True)
        (root / DOWNLOADS).mkdir(exist_ok=True)
    except OSError as exc:
        raise FetchError(f"cannot create the data home {root}: {_os_reason(exc)}") from exc
    urls = resolve_urls(name, url, base_url)
    downloads = root / DOWNLOADS
    record_path = root / FETCH_RECORD
    final = root / name

    ref_path = Path(reference_manifest) if reference_manifest is not None else final / MANIFEST_NAME
    reference = read_manifest(ref_path) if ref_path.is_file() else {}

    lock_path = downloads / f"{name}.lock"
    busy = (f"another fetch of {name} into {root} is running (it holds {lock_path}); wait for it to finish, or "
            "give lock_timeout=SECONDS to wait for it")
    with _lock(lock_path, busy, lock_timeout):
        try:
            recovered = _recover(root, name)
        except OSError as exc:
            raise FetchError(f"{name}: cannot clean up after an interrupted fetch in {root} "
                             f"({exc.strerror or exc}: {exc.filename}); remove its .inertia-tmp-{name}-* / "
                             f".inertia-old-{name}-* folders by hand") from exc
        if recovered and not reference and (final / MANIFEST_NAME).is_file() and reference_manifest is None:
            reference = read_manifest(final / MANIFEST_NAME)
        records = _read_json(record_path)
        fetched: list[dict[str, Any]] = []
        held: list[Path] = []  # the downloads of this fetch, removed unless kept
        # 1-2: download every archive, check its size and sha256
        for source in spec.sources:
            src_url = urls[source.key]
            archive = downloads / source.filename
            part = archive.with_name(archive.name + ".part")
            want_size = size if size is not None else source.size
            want_sha = (sha256 or source.sha256 or "").lower() or None
            rec = records.get(_record_key(name, source))
            resumed_from, reused = 0, archive.exists()
            if not reused:
                resumed_from = _download(name, source, src_url, part, expected_size=want_size,
                                         max_bytes=limits.max_archive_bytes, progress=progress, retries=retries,
                                         timeout=timeout, chunk_size=chunk_size)
            path = archive if reused else part
            held.append(path)
            n_bytes = path.stat().st_size
            digest = _sha256_with_progress(path, name, source, src_url, progress)
            problem = None
            if want_size is not None and n_bytes != want_size:
                problem = f"{n_bytes} bytes, expected {want_size}"
            elif want_sha and digest != want_sha:
                problem = f"sha256 {digest}, expected {want_sha}"
            elif rec and rec.get("sha256") and digest != rec["sha256"]:
                problem = (f"sha256 {digest} differs from the first download ({rec['sha256']}, {rec.get('size')} "
                           f"bytes, {rec.get('first_fetched')}, recorded in {record_path}); if the publisher "
                           "changed the archive, delete that entry and fetch again")
            if problem:
                _drop_download(path)
                if reused:
                    problem += " (it was a kept archive; fetch again to download it anew)"
                raise FetchError(f"{name}: {src_url}: {problem}; the download was removed and {final} left as it was")
            fetched.append({"key": source.key, "url": src_url, "filename": source.filename, "size": n_bytes,
                            "sha256": digest, "resumed_from": resumed_from, "reused": reused,
                            "first_download": not (rec and rec.get("sha256")), "fetched_at": _now()})
        result = _lay_out(spec, root, final, held, fetched, reference, strict, limits, keep_archive, progress)
        _update_record(record_path, name, spec.sources, fetched)
        if not keep_archive:
            for path in held:
                _drop_download(path)
    result.path = str(final)
    result.notes = recovered + result.notes
    if progress:
        progress(FetchProgress(name, "", "", "done", result.files, result.files))
    return result


def _lay_out(spec: DatasetSpec, root: Path, final: Path, held: list[Path], fetched: list[dict[str, Any]],
             reference: Mapping[str, str], strict: bool, limits: Bounds, keep_archive: bool,
             progress: ProgressCallback | None) -> FetchResult:
    """3-5: check and extract every archive into a temporary folder in the home (every member read once: the
    mapped ones extracted, the others CRC-checked), check, write the bookkeeping, then rename into place."""
    name = spec.name
    staging = Path(tempfile.mkdtemp(prefix=f".inertia-tmp-{name}-", dir=root))
    ok = False
    current = 0
    try:
        dest = staging / name
        dest.mkdir()
        scratch = staging / ".scratch"
        scratch.mkdir()
        out = _Extracted()
        with contextlib.ExitStack() as stack:
            plans = []
            for i, (source, path) in enumerate(zip(spec.sources, held, strict=True)):
                current = i  # which download a _DamagedArchive is about
                zf = stack.enter_context(_open_zip(path, source.filename))
                plans.append(_plan(zf, source.filename, name, source, limits, out, prefix="",
                                   strip_top=source.kind == "github-archive", depth=0))
            _check_budget(plans, name, limits, out, staging)
            for i, (source, plan, info) in enumerate(zip(spec.sources, plans, fetched, strict=True)):
                current = i

                def report(done: int, total: int, _s: Source = source, _u: str = info["url"]) -> None:
                    if progress:
                        progress(FetchProgress(name, _s.key, _u, "extract", done, total))
                _run(plan, name, source, limits, dest, scratch, out, depth=0, report=report)
        # every archive is verified: a kept one may be reused from now on
        for i, (source, path) in enumerate(zip(spec.sources, held, strict=True)):
            if path.name.endswith(".part"):
                held[i] = path.with_name(source.filename)
                os.replace(path, held[i])
                path.with_name(path.name + ".json").unlink(missing_ok=True)
        shutil.rmtree(scratch)
        result = _finish(spec, dest, out, fetched, reference, strict)
        # rename into place: the old folder is moved aside first, removed after
        old = None
        if final.exists():
            old = root / f".inertia-old-{name}-{secrets.token_hex(4)}"
            os.rename(final, old)
        try:
            os.rename(dest, final)
        except OSError:
            if old is not None:
                os.rename(old, final)
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        ok = True
    except _DamagedArchive as exc:
        bad = held[current]
        _drop_download(bad)
        raise FetchError(f"{name}: {exc}; the download {bad.name} was removed (fetch again to download it anew) "
                         f"and {final} left as it was") from exc
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        raise FetchError(f"{name}: {exc.strerror or exc}{where} while laying out {final}; it was left as it "
                         "was") from exc
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if not ok and not keep_archive:  # a download that does not lay out is not reused
            for path in held:
                _drop_download(path)
    return result


def _finish(spec: DatasetSpec, dest: Path, out: _Extracted, fetched: list[dict[str, Any]],
            reference: Mapping[str, str], strict: bool) -> FetchResult:
    notes: list[str] = []
    lfs = (f"; {len(out.lfs_skipped)} nested zip(s) are Git LFS pointers, not data (e.g. {out.lfs_skipped[0]}): "
           "the archive does not include the LFS content") if out.lfs_skipped else ""
    if not out.digests:
        unopened = (f"; the nested archive(s) {', '.join(out.unopened[:3])} are not part of the layout and were not "
                    "opened") if out.unopened else ""
        raise FetchError(f"{spec.name}: no file of the archive(s) maps onto the data-home layout ({spec.layout})"
                         + (lfs or unopened or "; is it the right archive?"))
    if out.lfs_pointers:
        raise FetchError(f"{spec.name}: {len(out.lfs_pointers)} file(s) are Git LFS pointers, not data "
                         f"(e.g. {out.lfs_pointers[0]}); this archive does not include the LFS content")
    missing = [r for r in spec.required if not (dest / r).exists()]
    if missing:
        raise FetchError(f"{spec.name}: the archive lacks {', '.join(missing)} ({len(out.digests)} files mapped)"
                         + (lfs or "; is it the right archive?"))
    if lfs:
        notes.append(lfs[2:])
    if out.duplicates:
        notes.append(f"{len(out.duplicates)} archive member(s) mapped onto a path already taken and were skipped "
                     f"(e.g. {out.duplicates[0]})")
    generated: dict[str, str] = {}
    if spec.dat_pointers and "meta/dat_lfs_pointers.txt" not in out.digests:
        generated["meta/dat_lfs_pointers.txt"] = _pointer_table(spec)
    if spec.source_md not in out.digests:
        generated[spec.source_md] = _source_md(spec, fetched)
    for rel, text in generated.items():
        p = dest / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        write_text(p, text)
        out.digests[rel] = sha256_file(p)
        out.sizes[rel] = p.stat().st_size

    # the files the dataset's current manifest also lists must be the same bytes
    skip = set(spec.subset_modified) | set(generated)
    common = [r for r in out.digests if r in reference and r not in skip]
    bad = sorted(r for r in common if out.digests[r] != reference[r])
    if bad:
        msg = (f"{len(bad)} of {len(common)} extracted files differ from the dataset's MANIFEST.sha256 "
               f"(e.g. {', '.join(bad[:5])})")
        if strict:
            raise FetchError(f"{spec.name}: {msg}; nothing was changed (strict=False, or `inertia datasets fetch "
                             f"{spec.name} --lenient`, lays it out anyway and lists the differences)")
        notes.append(msg)
    absent = sorted(set(reference) - set(out.digests) - skip)
    if absent:
        notes.append(f"{len(absent)} file(s) of the previous MANIFEST.sha256 are not in the archive "
                     f"(e.g. {', '.join(absent[:3])})")
    # OPPORTUNITY: the recordings against their published sha256 and size
    if spec.dat_pointers:
        table = {n: (h, s) for n, h, s in spec.dat_pointers}
        wrong = [r for r in out.digests if r.endswith(".dat") and r.rsplit("/", 1)[-1] in table
                 and (out.digests[r], out.sizes[r]) != table[r.rsplit("/", 1)[-1]]]
        if wrong:
            msg = f"{len(wrong)} .dat file(s) differ from their published sha256/size: {', '.join(wrong[:5])}"
            if strict:
                raise FetchError(f"{spec.name}: {msg}")
            notes.append(msg)

    write_manifest(dest, out.digests)
    items = list_items(spec.name, dest)
    counts = count_items(spec.name, dest, items)
    variants = spec.matching_variants(counts)
    if not variants:
        notes.append(f"the counts {counts} match no known variant of {spec.name}")
    _write_json(dest / SOURCE_STAMP, {"dataset": spec.name, "fetched_at": fetched[0]["fetched_at"],
                                      "sources": [{k: s[k] for k in ("key", "url", "filename", "size", "sha256")}
                                                  for s in fetched],
                                      "counts": counts, "variant": variants[0] if variants else None})
    return FetchResult(name=spec.name, path="", files=len(out.digests), bytes=sum(out.sizes.values()),
                       sources=fetched, counts=counts, variant=variants[0] if variants else None,
                       reference_checked=len(common), notes=notes)
