"""Which files a batch reads, and the output and record name of each (derived from the input's relative path)."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

from inertia.core.errors import ValidationError

__all__ = ["InputSet", "find_inputs", "known_format", "output_name"]


def known_format(path: str | PathLike[str]) -> str | None:
    """The format a reader of :mod:`inertia.io` claims ``path`` as, without reading it as that format, or None.

    A claim by suffix (``.npz``, ``.parquet``, a registered reader), by a reader's ``can_read`` sniff, or by the
    file name or magic bytes (so a damaged file of a known format is claimed, and its reader's error reaches the
    batch's failure list). A MATLAB file of no known layout, and a non-regular file, are not claimed. Never raises.
    """
    from inertia.io.open import claim_format

    return claim_format(path)


@dataclass(frozen=True)
class InputSet:
    """The files of a batch, found by :func:`find_inputs`.

    Attributes
    ----------
    base : Path
        The folder the output names are relative to (the deepest folder holding every argument).
    files : list of Path
        Every input, absolute (a file given by name resolved, a file found in a folder as walked), sorted, each
        file once even when reached twice.
    ignored : list of Path
        Files met while walking folders that no reader claims (README.md, a JSON sidecar, ...).
    """

    base: Path
    files: list[Path]
    ignored: list[Path] = field(default_factory=list)

    def relative(self, path: Path) -> Path:
        """``path`` relative to :attr:`base`."""
        return path.relative_to(self.base)


def _walk(root: Path, exclude: Sequence[Path]) -> Iterable[Path]:
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        # hidden folders (ours: .inertia-batch, a download's .inertia-downloads) and the output folder are not input
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(".")
                             and not any(_same(here / d, e) for e in exclude))
        for name in sorted(filenames):
            if not name.startswith("."):
                yield here / name


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def find_inputs(paths: Sequence[str | PathLike[str]], *, exclude: Sequence[str | PathLike[str]] = ()) -> InputSet:
    """The files to process: each file given, and each file a reader knows (:func:`known_format`) in each folder
    given, walked recursively (hidden files and folders, and the ``exclude`` folders, e.g. the output, skipped).

    Parameters
    ----------
    paths : sequence of path
        Files and folders. A file given by name is always an input, even when no reader claims it (it then fails
        with its reader's error, recorded like any failure).
    exclude : sequence of path
        Folders not to walk into.

    Returns
    -------
    InputSet
        The inputs (absolute, sorted, duplicates dropped) and the folder their output names are
        relative to.

    Raises
    ------
    ValidationError
        No path given, a path that does not exist, or folders holding no file a reader knows.
    """
    if not paths:
        raise ValidationError("no input given: name at least one file or folder")
    excl = [Path(e) for e in exclude]
    anchors: list[Path] = []
    found: dict[Path, Path] = {}  # resolved (to drop duplicates) -> the path as walked (to name the output)
    ignored: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if not p.exists():
            raise ValidationError(f"input {str(p)!r}: no such file or folder")
        p = p.resolve()
        if p.is_dir():
            anchors.append(p)
            for f in _walk(p, excl):
                if known_format(f) is None:
                    ignored.append(f)
                else:
                    found.setdefault(f.resolve(), f)
        else:
            anchors.append(p.parent)
            found.setdefault(p, p)
    if not found:
        some = ", ".join(repr(p.name) for p in ignored[:3]) + (", ..." if len(ignored) > 3 else "")
        raise ValidationError(f"no recording in {', '.join(repr(str(p)) for p in paths)}: no file a reader knows"
                              + (f" ({len(ignored)} other files, e.g. {some})" if ignored else " (no files)"))
    base = Path(os.path.commonpath([str(a) for a in anchors]))
    files = sorted(found.values())
    return InputSet(base=base, files=files, ignored=sorted(set(ignored) - set(files)))


def output_name(relative: Path, suffix: str) -> Path:
    """The output's path relative to the output folder: the input's relative path with ``suffix`` appended.

    The input's own suffix is kept (``a/x.csv`` -> ``a/x.csv.npz``), so ``x.csv`` and ``x.mat`` side by side, and
    files of one name in different folders, never share an output.
    """
    return relative.with_name(relative.name + suffix)
