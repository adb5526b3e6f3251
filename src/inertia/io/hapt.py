"""HAPT: Smartphone-Based Recognition of Human Activities and Postural Transitions (UCI dataset 341), raw data.

Layout: ``RawData/acc_expXX_userYY.txt`` and ``RawData/gyro_expXX_userYY.txt`` (3 space-separated columns,
one row per sample of the 50 Hz log of a waist-worn Samsung Galaxy S II; acceleration in g, angular velocity in
rad/s, phone frame), ``RawData/labels.txt`` (experiment, user, activity, start sample, end sample) and
``activity_labels.txt`` (activity id and name).

Label convention (not stated by the data set; see the shared data README, "Known quirks"): consecutive
intervals touch (``end + 1 == next start``) and never overlap, so **the end sample is inclusive**; the sample
numbers are **assumed 1-based** (the originals were made in MATLAB). Sample ``k`` of the file (1-based) is at
time ``(k - 1) / 50`` s, so a label ``[start, end]`` becomes the interval ``[(start - 1) / 50, (end - 1) / 50]`` s.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np

from inertia.core import units
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, Interval, SensorStream
from inertia.io._checks import check_samples
from inertia.io._quirks import Quirks
from inertia.io._text import parse_numeric, read_text, require_integral, sniff_text

__all__ = [
    "ACTIVITY_NAMES",
    "RATE",
    "HaptLabel",
    "can_read",
    "read_hapt_activity_labels",
    "read_hapt_labels",
    "read_hapt_recording",
]

RATE = 50.0
"""Sampling rate of the raw HAPT logs (Hz)."""

ACTIVITY_NAMES = {
    1: "WALKING",
    2: "WALKING_UPSTAIRS",
    3: "WALKING_DOWNSTAIRS",
    4: "SITTING",
    5: "STANDING",
    6: "LAYING",
    7: "STAND_TO_SIT",
    8: "SIT_TO_STAND",
    9: "SIT_TO_LIE",
    10: "LIE_TO_SIT",
    11: "STAND_TO_LIE",
    12: "LIE_TO_STAND",
}
"""The names of ``activity_labels.txt`` (used when that file is not beside the recording)."""

_RAW_RE = re.compile(r"^(acc|gyro)_exp(\d+)_user(\d+)\.txt$", re.IGNORECASE)
_LABEL_FIELDS = ("experiment", "user", "activity", "start", "end")


@dataclass(frozen=True)
class HaptLabel(ResultMixin):
    """One row of ``labels.txt``: ``activity`` from sample ``start`` to sample ``end`` of one experiment.

    ``start`` and ``end`` are as in the file: 1-based sample numbers of the 50 Hz log, ``end`` inclusive
    (assumed; see the module docstring).
    """

    experiment: int
    user: int
    activity: int
    start: int
    end: int

    @property
    def start_index(self) -> int:
        """0-based index of the first sample."""
        return self.start - 1

    @property
    def stop_index(self) -> int:
        """0-based index one past the last sample (Python slice end)."""
        return self.end

    @property
    def n_samples(self) -> int:
        return self.end - self.start + 1

    def start_s(self, rate: float = RATE) -> float:
        """Time of the first sample (s), sample 1 at 0 s."""
        return (self.start - 1) / rate

    def stop_s(self, rate: float = RATE) -> float:
        """Time of the last (inclusive) sample (s)."""
        return (self.end - 1) / rate


def can_read(path: Path) -> bool:
    """True for ``acc_expXX_userYY.txt`` / ``gyro_expXX_userYY.txt`` with 3 numbers on the first line."""
    try:
        path = Path(path)
        if not _RAW_RE.match(path.name):
            return False
        head = sniff_text(path, 1024)
        return bool(head) and len(head.split("\n", 1)[0].split()) == 3
    except Exception:
        return False


def read_hapt_activity_labels(path: str | PathLike[str]) -> dict[int, str]:
    """Read ``activity_labels.txt``: ``{activity id: name}`` (one ``id NAME`` pair per line)."""
    p = Path(path)
    text = read_text(p)
    out: dict[int, str] = {}
    for i, raw in enumerate(text.split("\n"), start=1):
        line = raw.strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) != 2 or not parts[0].isdigit():
            raise FileFormatError(p, f"expected '<id> <NAME>', found {line[:60]!r}", line=i)
        code = int(parts[0])
        if code in out:
            raise FileFormatError(p, f"activity id {code} appears twice", line=i, field="id")
        out[code] = parts[1]
    return out


_LABELS_CACHE: dict[str, tuple[HaptLabel, ...]] = {}
_LABELS_CACHE_MAX = 8


def read_hapt_labels(path: str | PathLike[str]) -> list[HaptLabel]:
    """Read ``labels.txt`` (5 space-separated integers per row) into :class:`HaptLabel` rows, in file order.

    The sample numbers are taken as 1-based with an inclusive end (assumed: see the module docstring).
    Raises :class:`FileFormatError` naming line and field for a wrong field count, a non-integer value, a sample
    number below 1 or an end before its start.

    The rows parsed from a file's text are memoised by that text (``read_hapt_recording`` reads the one
    ``labels.txt`` of the data set for every experiment): the file is still read on every call, errors are not
    memoised.
    """
    p = Path(path)
    text = read_text(p)
    hit = _LABELS_CACHE.get(text)
    if hit is not None:
        return list(hit)
    rows = _parse_hapt_labels(p, text)
    if len(_LABELS_CACHE) >= _LABELS_CACHE_MAX:
        _LABELS_CACHE.clear()
    _LABELS_CACHE[text] = tuple(rows)
    return rows


def _parse_hapt_labels(p: Path, text: str) -> list[HaptLabel]:
    data = parse_numeric(p, text, delimiter=None, n_columns=5, names=_LABEL_FIELDS, allow_nan=False)
    require_integral(p, data, first_line=1, names=_LABEL_FIELDS)
    ints = data.astype(np.int64)
    low = np.argwhere(ints < 1)
    if low.size:
        r, c = (int(v) for v in low[0])
        raise FileFormatError(p, f"expected a positive integer (ids and 1-based sample numbers), found {ints[r, c]}",
                              line=r + 1, field=_LABEL_FIELDS[c])
    back = np.flatnonzero(ints[:, 4] < ints[:, 3])
    if back.size:
        r = int(back[0])
        raise FileFormatError(p, f"end sample {ints[r, 4]} is before start sample {ints[r, 3]}", line=r + 1,
                              field="end")
    return [HaptLabel(*row) for row in ints.tolist()]  # tolist: Python ints, as int(v) gave


def _read_raw(path: Path, unit: str) -> np.ndarray:
    data = parse_numeric(path, read_text(path), delimiter=None, n_columns=3, names=("x", "y", "z"))
    check_samples(path, "xyz", data, unit, first_line=1)  # no missing samples in the logs: NaN is refused
    return data


def _sibling(path: Path, kind: str) -> Path:
    m = _RAW_RE.match(path.name)
    if m is None:
        raise ValidationError(f"{path.name!r} is not named acc_expXX_userYY.txt; pass gyro_path explicitly")
    return path.with_name(f"{kind}_exp{m.group(2)}_user{m.group(3)}.txt")


def _find(path: Path, name: str) -> Path | None:
    for d in (path.parent, path.parent.parent):
        if (d / name).is_file():
            return d / name
    return None


def read_hapt_recording(
    acc_path: str | PathLike[str],
    gyro_path: str | PathLike[str] | None = None,
    labels: str | PathLike[str] | Sequence[HaptLabel] | None = None,
    *,
    activity_names: dict[int, str] | None = None,
) -> SensorStream:
    """Read one HAPT experiment into a 50 Hz stream.

    Channels: ``"phone.acc"`` (m/s^2, converted from g with 9.80665), ``"phone.gyr"`` (rad/s), each ``(n, 3)`` in
    the phone's sensor frame. Sample 1 is at 0 s.

    ``gyro_path`` defaults to the ``gyro_expXX_userYY.txt`` beside ``acc_path`` (if it is absent the stream has
    only ``phone.acc`` and an :class:`InertiaWarning` says so). ``labels`` is a ``labels.txt`` path or parsed
    rows; by default the ``labels.txt`` beside the file (or one folder up) is used when present and the file is
    named ``acc_expXX_userYY.txt``. The rows of this experiment (and
    user) become intervals of track ``"activity"`` ``[(start - 1) / 50, (end - 1) / 50]`` s (1-based, end
    inclusive: assumed), labelled with the names of ``activity_labels.txt`` (found beside the file or one folder
    up; else :data:`ACTIVITY_NAMES`), ``attrs`` holding the code and the sample numbers. Samples outside every
    interval are unlabelled.

    Quirks handled with an :class:`InertiaWarning` and recorded in ``metadata["quirks"]``: acc and gyro files of
    different lengths (cut to the shorter), label intervals reaching past the end of the recording (clipped).
    """
    p = Path(acc_path)
    m = _RAW_RE.match(p.name)
    if m is not None and m.group(1).lower() == "gyro" and gyro_path is None:
        p, gyro_path = _sibling(p, "acc"), p
    quirks = Quirks(p)
    acc = _read_raw(p, "g")
    meta: dict[str, object] = {"source": str(p), "format": "hapt", "dataset": "hapt",
                               "label_convention": "1-based sample numbers, end inclusive (assumed)"}
    experiment = user = None
    if m is not None:
        experiment, user = int(m.group(2)), int(m.group(3))
        meta.update(experiment=experiment, subject=user)
    g_path = Path(gyro_path) if gyro_path is not None else (_sibling(p, "gyro") if m is not None else None)
    gyr = None
    if g_path is not None and (gyro_path is not None or g_path.is_file()):
        gyr = _read_raw(g_path, "rad/s")
        meta["gyro_source"] = str(g_path)
    else:
        quirks.note("no gyroscope file beside it; the stream has phone.acc only")
    n = acc.shape[0]
    if gyr is not None and gyr.shape[0] != n:
        n = min(n, gyr.shape[0])
        quirks.note(f"acc has {acc.shape[0]} samples, gyro {gyr.shape[0]}: both cut to the first {n}")
    channels = {"phone.acc": Channel(units.convert(acc[:n], "g", "m/s^2"), "m/s^2", frame="sensor", kind="acc")}
    if gyr is not None:
        channels["phone.gyr"] = Channel(gyr[:n], "rad/s", frame="sensor", kind="gyr")

    rows: Sequence[HaptLabel] | None
    if labels is None:
        lp = _find(p, "labels.txt") if experiment is not None else None
        rows = read_hapt_labels(lp) if lp is not None else None
        if lp is not None:
            meta["labels_source"] = str(lp)
    elif isinstance(labels, (str, PathLike)):
        rows = read_hapt_labels(labels)
        meta["labels_source"] = str(labels)
    else:
        rows = list(labels)
    if activity_names is None:
        ap = _find(p, "activity_labels.txt")
        activity_names = read_hapt_activity_labels(ap) if ap is not None else ACTIVITY_NAMES
    intervals: list[Interval] = []
    if rows is not None:
        if experiment is None:
            raise ValidationError(f"{p.name!r} is not named acc_expXX_userYY.txt, so its labels cannot be found")
        clipped = dropped = 0
        for r in rows:
            if r.experiment != experiment or r.user != user:
                continue
            if r.start > n:
                dropped += 1
                continue
            end = r.end
            if end > n:
                clipped += 1
                end = n
            intervals.append(Interval(
                (r.start - 1) / RATE, (end - 1) / RATE, activity_names.get(r.activity, str(r.activity)), "activity",
                {"code": r.activity, "start_sample": r.start, "end_sample": r.end},
            ))
        if clipped or dropped:
            quirks.note(f"{clipped} label interval(s) end after the last sample ({n}) and were clipped, "
                        f"{dropped} start after it and were dropped")
        meta["n_labels"] = len(intervals)
    meta["quirks"] = quirks.as_metadata()
    return SensorStream.regular(RATE, channels, intervals=intervals, metadata=meta)
