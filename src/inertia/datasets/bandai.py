"""The Bandai-Namco Research Motion dataset's naming: file names, label files, and its motions with their labels.

A motion file is ``dataset-N_{content}_{style}_{take}.bvh`` (``dataset-1_walk-back_not-confident_003.bvh``); beside
it a ``.json`` may give ``{"content": id, "style": id}``, ids into ``../cfg/content_label.txt`` and
``../cfg/style_label.txt`` (one ``dataset-N_<name>`` per line). The body model reads the BVH
(:meth:`inertia.body.motion.Motion.from_bvh`); this module adds what the dataset's names say.
"""

from __future__ import annotations

import json
import re
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from inertia.io._quirks import Quirks

if TYPE_CHECKING:
    from inertia.body.motion import Motion

__all__ = ["bandai_labels", "parse_bandai_name", "read_bandai_motion"]

_NAME = re.compile(r"(dataset-\d+)_([^_]+)_([^_]+)_(\d+)")


def parse_bandai_name(stem: str) -> dict[str, Any]:
    """Labels from a Bandai-Namco file name (without ``.bvh``) ``dataset-N_{content}_{style}_{take}``; ``{}`` if it
    does not match.

    Returns ``dataset`` ("dataset-1"), ``content`` (= ``task``, e.g. "walk-back"), ``style``, ``take`` (int)."""
    m = _NAME.fullmatch(stem)
    if not m:
        return {}
    return {"dataset": m.group(1), "content": m.group(2), "task": m.group(2), "style": m.group(3),
            "take": int(m.group(4))}


def _label_list(path: Path, prefix: str) -> list[str] | None:
    """The names of ``cfg/<key>_label.txt`` in id order, without their ``dataset-N_`` prefix; None if absent."""
    if not path.is_file():
        return None
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        s = line.strip()
        if s:
            out.append(s[len(prefix) + 1 :] if s.startswith(prefix + "_") else s)
    return out


def _resolve_id(labels: dict[str, Any], key: str, val: int, names: list[str] | None, js: Path,
                quirks: Quirks) -> None:
    labels[f"{key}_id"] = val
    if names is None or not 0 <= val < len(names):
        return
    name = names[val]
    if key in labels and labels[key] != name:
        quirks.note(f"{js.name}: {key} id {val} is {name!r} in cfg/{key}_label.txt but the file name says "
                    f"{labels[key]!r}; kept the JSON's", stacklevel=5)
    labels[key] = name
    if key == "content":
        labels["task"] = name


def bandai_labels(path: str | PathLike[str], quirks: Quirks) -> dict[str, Any]:
    """The labels of one motion file: its name (:func:`parse_bandai_name`), then its label JSON, ids resolved
    through ``../cfg/*_label.txt`` (``content_id``, ``style_id`` kept).

    Where the JSON contradicts the name, the JSON wins and ``quirks`` notes it; an unreadable JSON is noted and the
    labels come from the name only."""
    path = Path(path)
    labels = parse_bandai_name(path.stem)
    js = path.with_suffix(".json")
    if not js.is_file():
        return labels
    try:
        raw = json.loads(js.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        quirks.note(f"label file {js.name} unreadable ({exc}); labels from the file name only", stacklevel=4)
        return labels
    if not isinstance(raw, dict):
        quirks.note(f"label file {js.name} is not a JSON object; labels from the file name only", stacklevel=4)
        return labels
    prefix = labels.get("dataset", "")
    for key in ("content", "style"):
        if key not in raw:
            continue
        val = raw[key]
        if isinstance(val, int) and not isinstance(val, bool):
            names = _label_list(path.parent.parent / "cfg" / f"{key}_label.txt", prefix)
            _resolve_id(labels, key, val, names, js, quirks)
        else:
            labels[key] = val
    for k, v in raw.items():
        labels.setdefault(k, v)
    return labels


def read_bandai_motion(path: str | PathLike[str], *, scale: float = 0.01) -> Motion:
    """A Bandai-Namco motion file as an :class:`inertia.body.motion.Motion` (30 fps, m, Z up) with the labels of
    :func:`bandai_labels`; their quirks join the motion's ``metadata["quirks"]``."""
    from inertia.body.motion import Motion  # the body model loads on use, as every reader of the loaders

    quirks = Quirks(path)
    labels = bandai_labels(path, quirks)
    motion = Motion.from_bvh(path, scale=scale, labels=labels)
    motion.metadata.setdefault("quirks", []).extend(quirks)
    return motion
