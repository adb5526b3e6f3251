"""Motion files for a database or a test set: BVH files found recursively (symlinks followed), read with their
dataset's labels (Bandai-Namco: the label JSON and ``cfg/*_label.txt`` through :mod:`inertia.datasets.bandai`), else
labelled from the file name (the task is the stem)."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from os import PathLike
from pathlib import Path

from inertia.body import Motion
from inertia.core.errors import ValidationError
from inertia.datasets import parse_bandai_name, read_bandai_motion

__all__ = ["find_motion_files", "read_motion", "read_motions"]


def find_motion_files(dirs: Sequence[str | PathLike[str]]) -> list[Path]:
    """Every ``*.bvh`` under ``dirs`` (files are taken as they are), recursively, following symbolic links,
    sorted and without duplicates (by resolved path)."""
    out: dict[Path, Path] = {}
    for d in dirs:
        p = Path(d)
        if p.is_file():
            out.setdefault(p.resolve(), p)
            continue
        if not p.is_dir():
            raise ValidationError(f"{p}: no such folder or BVH file")
        for root, _dirs, files in os.walk(p, followlinks=True):
            for name in files:
                if name.lower().endswith(".bvh"):
                    f = Path(root) / name
                    out.setdefault(f.resolve(), f)
    return sorted(out.values())


def read_motion(path: str | PathLike[str]) -> Motion:
    """One BVH as a motion (m, Z up) with labels: the Bandai-Namco reader for its file names, else the body model's
    reader with ``task`` = the file stem."""
    p = Path(path)
    if parse_bandai_name(p.stem):
        return read_bandai_motion(p)
    return Motion.from_bvh(p, labels={"task": p.stem})


def read_motions(paths: Sequence[str | PathLike[str]], progress: Callable[[int, int, str], None] | None = None
                 ) -> Iterator[Motion]:
    """Read ``paths`` one at a time (a generator: a database build holds one motion in memory at a time)."""
    for i, p in enumerate(paths):
        m = read_motion(p)
        if progress is not None:
            progress(i + 1, len(paths), Path(p).name)
        yield m
