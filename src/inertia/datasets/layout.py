"""What each dataset folder holds: its items (one recording, trial, segment or motion each), its counts, and the
bounds of what it can plausibly hold (:func:`bounds`, which a fetch enforces before writing anything).

Pure file-system work: nothing here opens a recording with a reader, so listing and counting work before (and
without) the readers of :mod:`inertia.io`. :mod:`inertia.datasets.loaders` turns an :class:`Item` into a stream.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from inertia.core.results import ResultMixin
from inertia.datasets.bandai import parse_bandai_name

__all__ = ["BOUNDS", "Bounds", "Item", "bounds", "bvh_frame_count", "count_items", "count_lines", "list_items"]


@dataclass(frozen=True)
class Item(ResultMixin):
    """One loadable unit of a dataset.

    ``key`` identifies it inside the dataset (e.g. ``"a09/p2/s17"`` for DSADS), ``paths`` are the files it is read
    from (first the main one), ``facts`` what its path says (subject, activity, trial, ...).
    """

    dataset: str
    key: str
    paths: tuple[Path, ...]
    facts: Mapping[str, Any] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return self.paths[0]


# ---------------------------------------------------------------------------------------------------- helpers
def count_lines(path: Path) -> int:
    """Number of lines of a text file (a last line without newline counts), read in 4 MiB blocks."""
    n = 0
    last = b"\n"
    with open(path, "rb") as f:
        while block := f.read(4 * 1024 * 1024):
            n += block.count(b"\n")
            last = block[-1:]
    return n + (last != b"\n")


_FRAMES = re.compile(rb"Frames:\s*(\d+)")


def bvh_frame_count(path: Path) -> int:
    """The ``Frames:`` count of a BVH file's MOTION header (reads only up to that line); -1 when absent."""
    data = b""
    with open(path, "rb") as f:
        while block := f.read(65536):
            data += block
            m = _FRAMES.search(data)
            if m and m.end() < len(data):
                return int(m.group(1))
            if len(data) > 4 * 1024 * 1024:
                break
    m = _FRAMES.search(data)
    return int(m.group(1)) if m else -1


def _sorted_files(root: Path, pattern: str) -> list[Path]:
    return sorted(p for p in root.glob(pattern) if p.is_file())


# ---------------------------------------------------------------------------------------------------- bandai
BANDAI_PARTS = ("Bandai-Namco-Research-Motiondataset-1", "Bandai-Namco-Research-Motiondataset-2")


def _bandai(root: Path) -> list[Item]:
    items = []
    for part_dir in BANDAI_PARTS:
        for p in _sorted_files(root / part_dir / "data", "*.bvh"):
            name = parse_bandai_name(p.stem)
            facts: dict[str, Any] = {"part": int(part_dir[-1])}
            facts.update({k: name[k] for k in ("content", "style", "take") if k in name})
            label = p.with_suffix(".json")
            paths = (p, label) if label.is_file() else (p,)
            items.append(Item("bandai-namco-motion", f"{part_dir[-1]}/{p.stem}", paths, facts))
    return items


def _bandai_counts(root: Path, items: list[Item]) -> dict[str, int]:
    counts: dict[str, int] = {"motions": len(items), "frames": 0}
    for part in (1, 2):
        its = [it for it in items if it.facts["part"] == part]
        frames = sum(max(bvh_frame_count(it.path), 0) for it in its)
        counts[f"part{part}_motions"] = len(its)
        counts[f"part{part}_frames"] = frames
        counts["frames"] += frames
    counts["label_files"] = sum(len(it.paths) > 1 for it in items)
    return counts


# ---------------------------------------------------------------------------------------------------- broad
_BROAD = re.compile(r"^(\d+)_(undisturbed|disturbed)_.*\.mat$")


def _broad(root: Path) -> list[Item]:
    items = []
    for p in _sorted_files(root / "data_mat", "*.mat"):
        m = _BROAD.match(p.name)
        facts: dict[str, Any] = {"trial_name": p.stem}
        if m:
            facts.update(trial=int(m.group(1)), group=m.group(2))
        items.append(Item("broad", p.stem, (p,), facts))
    return items


def _broad_counts(root: Path, items: list[Item]) -> dict[str, int]:
    return {"trials": len(items),
            "undisturbed": sum(it.facts.get("group") == "undisturbed" for it in items),
            "disturbed": sum(it.facts.get("group") == "disturbed" for it in items),
            "trials_described": _broad_described(root)}


def _broad_described(root: Path) -> int:
    try:
        return len(json.loads((root / "data_mat" / "trials.json").read_text(encoding="utf-8"))["trials"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


# ---------------------------------------------------------------------------------------------------- dsads
_DSADS = re.compile(r"^a(\d\d)/p(\d+)/s(\d\d)\.txt$")


def _dsads(root: Path) -> list[Item]:
    items = []
    data = root / "data"
    for p in _sorted_files(data, "a*/p*/s*.txt"):
        rel = p.relative_to(data).as_posix()
        m = _DSADS.match(rel)
        if not m:
            continue
        facts = {"activity": int(m.group(1)), "subject": int(m.group(2)), "segment": int(m.group(3))}
        items.append(Item("dsads", rel[:-4], (p,), facts))
    return items


def _dsads_counts(root: Path, items: list[Item]) -> dict[str, int]:
    return {"files": len(items),
            "activities": len({it.facts["activity"] for it in items}),
            "subjects": len({it.facts["subject"] for it in items}),
            "recordings": len({(it.facts["activity"], it.facts["subject"]) for it in items})}


# ---------------------------------------------------------------------------------------------------- hapt
_HAPT = re.compile(r"^(acc|gyro)_exp(\d+)_user(\d+)\.txt$")


def _hapt_files(root: Path) -> dict[tuple[int, int], dict[str, Path]]:
    found: dict[tuple[int, int], dict[str, Path]] = {}
    for p in _sorted_files(root / "RawData", "*_exp*_user*.txt"):
        m = _HAPT.match(p.name)
        if m:
            found.setdefault((int(m.group(2)), int(m.group(3))), {})[m.group(1)] = p
    return found


def _hapt(root: Path) -> list[Item]:
    items = []
    labels = root / "RawData" / "labels.txt"
    for (exp, user), files in sorted(_hapt_files(root).items()):
        if "acc" not in files:
            continue
        paths = [files["acc"]]
        if "gyro" in files:
            paths.append(files["gyro"])
        facts = {"experiment": exp, "user": user, "gyro": "gyro" in files,
                 "labels": str(labels) if labels.is_file() else None}
        items.append(Item("hapt", f"exp{exp:02d}_user{user:02d}", tuple(paths), facts))
    return items


def _hapt_counts(root: Path, items: list[Item]) -> dict[str, int]:
    files = _hapt_files(root)
    labels = root / "RawData" / "labels.txt"
    rows = 0
    if labels.is_file():
        rows = sum(1 for line in labels.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip())
    return {"recording_files": sum(len(v) for v in files.values()),
            "experiments": len(files),
            "users": len({u for _, u in files}),
            "label_rows": rows}


# ---------------------------------------------------------------------------------------------------- repoimu
_TSTICK = re.compile(r"^TStick_Test(\d+)_(Static|Trial(\d+))\.csv$")
_PEND = re.compile(r"^Pendulum_Test(\d+[a-z]?)_(Static|Trial(\d+))_Segment_(\d+)\.csv$")


def _repoimu(root: Path) -> list[Item]:
    items = []
    for p in _sorted_files(root / "TStick", "*.csv"):
        m = _TSTICK.match(p.name)
        facts: dict[str, Any] = {"rig": "tstick"}
        if m:
            facts.update(test=m.group(1), trial=int(m.group(3)) if m.group(3) else 0, static=m.group(2) == "Static")
        items.append(Item("repoimu", f"TStick/{p.stem}", (p,), facts))
    for p in _sorted_files(root / "Pendulum", "*.csv"):
        m = _PEND.match(p.name)
        facts = {"rig": "pendulum"}
        if m:
            facts.update(test=m.group(1), trial=int(m.group(3)) if m.group(3) else 0,
                         static=m.group(2) == "Static", segment=int(m.group(4)))
        items.append(Item("repoimu", f"Pendulum/{p.stem}", (p,), facts))
    return items


def _repoimu_counts(root: Path, items: list[Item]) -> dict[str, int]:
    return {"tstick_files": sum(it.facts["rig"] == "tstick" for it in items),
            "pendulum_files": sum(it.facts["rig"] == "pendulum" for it in items)}


# ---------------------------------------------------------------------------------------------------- uji
def _uji(root: Path) -> list[Item]:
    items = []
    for split, fn in (("training", "trainingData.csv"), ("validation", "validationData.csv")):
        p = root / fn
        if p.is_file():
            items.append(Item("ujiindoorloc", split, (p,), {"split": split}))
    return items


def _uji_counts(root: Path, items: list[Item]) -> dict[str, int]:
    counts = {"training_rows": 0, "validation_rows": 0}
    for it in items:
        counts[f"{it.key}_rows"] = max(count_lines(it.path) - 1, 0)  # minus the header line
    return counts


# ---------------------------------------------------------------------------------------------------- qmt
def _qmt(root: Path) -> list[Item]:
    items = []
    mat = root / "full_body_example_data.mat"
    if mat.is_file():
        items.append(Item("qmt-fullbody", "full_body_example", (mat,), {"kind": "full_body", "rate_hz": 100.0}))
    for p in _sorted_files(root / "imt-dot", "*/*.csv"):
        rec, seg = p.parent.name, p.stem
        items.append(Item("qmt-fullbody", f"imt-dot/{rec}/{seg}", (p,),
                          {"kind": "dot", "recording": rec, "segment": seg, "rate_hz": 60.0}))
    return items


def _qmt_counts(root: Path, items: list[Item]) -> dict[str, int]:
    dots = [it for it in items if it.facts["kind"] == "dot"]
    return {"mat_files": sum(it.facts["kind"] == "full_body" for it in items),
            "dot_csv_files": len(dots),
            "dot_recordings": len({it.facts["recording"] for it in dots})}


# ---------------------------------------------------------------------------------------------------- opportunity
_OPP = re.compile(r"^S(\d)-(ADL\d|Drill)\.dat$")


def opportunity_dat_files(root: Path) -> list[Path]:
    """Every ``.dat`` file under the ``opportunity`` folder (users bring them; fetch puts them in ``dataset/``)."""
    return sorted(p for p in root.rglob("*.dat")
                  if p.is_file() and not any(part.startswith(".") for part in p.relative_to(root).parts))


def _opportunity(root: Path) -> list[Item]:
    items = []
    columns = root / "meta" / "column_names.txt"
    for p in opportunity_dat_files(root):
        m = _OPP.match(p.name)
        facts: dict[str, Any] = {"column_names": str(columns) if columns.is_file() else None}
        if m:
            facts.update(subject=int(m.group(1)), run=m.group(2))
        items.append(Item("opportunity", p.stem, (p,), facts))
    return items


def _opportunity_counts(root: Path, items: list[Item]) -> dict[str, int]:
    columns = root / "meta" / "column_names.txt"
    n_cols = 0
    if columns.is_file():
        n_cols = sum(1 for line in columns.read_text(encoding="latin-1").splitlines()
                     if line.startswith("Column:"))
    return {"columns": n_cols, "dat_files": len(items)}


# ---------------------------------------------------------------------------------------------------- tables
_LISTERS = {
    "bandai-namco-motion": (_bandai, _bandai_counts),
    "broad": (_broad, _broad_counts),
    "dsads": (_dsads, _dsads_counts),
    "hapt": (_hapt, _hapt_counts),
    "repoimu": (_repoimu, _repoimu_counts),
    "ujiindoorloc": (_uji, _uji_counts),
    "qmt-fullbody": (_qmt, _qmt_counts),
    "opportunity": (_opportunity, _opportunity_counts),
}


def list_items(name: str, root: Path) -> list[Item]:
    """The items of dataset ``name`` found in its folder ``root``, in a stable (sorted) order."""
    return _LISTERS[name][0](Path(root))


def count_items(name: str, root: Path, items: list[Item] | None = None) -> dict[str, int]:
    """The documented counts of dataset ``name`` in ``root`` (files, subjects, trials, frames, rows ...)."""
    root = Path(root)
    if items is None:
        items = list_items(name, root)
    return _LISTERS[name][1](root, items)


# ---------------------------------------------------------------------------------------------------- bounds
_MiB = 1 << 20
_GiB = 1 << 30


@dataclass(frozen=True)
class Bounds(ResultMixin):
    """What one dataset folder can plausibly hold; a fetch refuses an archive that would lay out more.

    Attributes
    ----------
    max_file_bytes : int
        Largest single file (bytes, uncompressed).
    max_total_bytes : int
        All laid-out files together (bytes).
    max_files : int
        Number of laid-out files.
    nested : tuple of str
        Regular expressions (``re.search`` on the member path as the layout sees it) of the archive members that
        are archives the layout opens; any other nested archive is never expanded.
    """

    max_file_bytes: int
    max_total_bytes: int
    max_files: int
    nested: tuple[str, ...] = ()

    @property
    def max_archive_bytes(self) -> int:
        """Largest archive (bytes): a download, a nested archive, or the uncompressed sum of all an archive's members
        (an archive also holds what the layout leaves out: code, processed features, other formats)."""
        return 4 * self.max_total_bytes

    def opens(self, member: str) -> bool:
        """Whether ``member`` is a nested archive that the layout opens."""
        return any(re.search(p, member) for p in self.nested)


# A generous multiple (>= 16x) of the largest file known (shared copy, OPPORTUNITY's published .dat sizes) and of
# the full original's size and file count (the registry's full-original counts); a file or a total beyond these is
# a zip bomb or the wrong archive, not a plausible release of the dataset.
BOUNDS: dict[str, Bounds] = {
    # largest BVH 2.4 MB; 3,077 motions (+ their .json labels); 421,604 frames of 22 joints x 6 channels
    "bandai-namco-motion": Bounds(64 * _MiB, 4 * _GiB, 20_000,
                                  nested=(r"(?:^|/)Bandai-Namco-Research-Motiondataset-[12]/data\.zip$",)),
    # largest .mat 4.1 MB; 39 trials
    "broad": Bounds(128 * _MiB, 2 * _GiB, 1_000),
    # every segment 125 rows x 45 columns (about 50 kB); 9,120 segments
    "dsads": Bounds(4 * _MiB, 2 * _GiB, 50_000),
    # largest recording 1.9 MB; 122 recordings
    "hapt": Bounds(64 * _MiB, 2 * _GiB, 2_000),
    # largest CSV 2.4 MB; 95 CSV files
    "repoimu": Bounds(64 * _MiB, 2 * _GiB, 2_000),
    # trainingData.csv 42.7 MB; 2 CSV files
    "ujiindoorloc": Bounds(1 * _GiB, 2 * _GiB, 100, nested=(r"(?:^|/)UJIndoorLoc\.zip$",)),
    # the .mat 3.6 MB; 11 files
    "qmt-fullbody": Bounds(128 * _MiB, 1 * _GiB, 1_000),
    # largest .dat 72.1 MB (published size); 24 recordings, 0.9 GB in all
    "opportunity": Bounds(1 * _GiB, 16 * _GiB, 1_000),
}


def bounds(name: str) -> Bounds:
    """The :class:`Bounds` of dataset ``name`` (a ``KeyError`` for a name the registry does not know)."""
    return BOUNDS[name]
