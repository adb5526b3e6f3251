"""Daily and Sports Activities (DSADS; Barshan & Altun, UCI dataset 256): one 5 s segment file.

Layout (as in the UCI archive): ``data/aXX/pY/sZZ.txt``, 125 rows (5 s at 25 Hz) x 45 comma-separated values.
Five Xsens MTx units, in the order torso, right arm, left arm, right leg, left leg; unit ``k`` occupies columns
``9k .. 9k+8``: x/y/z acceleration (m/s^2), x/y/z angular velocity (rad/s), x/y/z magnetic field. The
magnetometer has no physical unit in the data set (its norm is about 0.8-0.9, normalised): it keeps ``"a.u."``.
All channels are in the sensor frame of their unit.
"""

from __future__ import annotations

import re
from os import PathLike
from pathlib import Path

import numpy as np

from inertia.core.errors import FileFormatError
from inertia.core.stream import Channel, Interval, SensorStream
from inertia.io._checks import check_channels
from inertia.io._sniff import resolve_path
from inertia.io._text import parse_numeric, read_text, sniff_text

__all__ = ["ACTIVITIES", "RATE", "SENSORS", "can_read", "read_dsads_segment"]

RATE = 25.0
"""Sampling rate of every DSADS unit (Hz)."""

SENSORS = ("torso", "right_arm", "left_arm", "right_leg", "left_leg")
"""The five units, in column order (T, RA, LA, RL, LL)."""

N_ROWS = 125
N_COLUMNS = 45

ACTIVITIES = {
    1: "sitting",
    2: "standing",
    3: "lying_on_back",
    4: "lying_on_right_side",
    5: "ascending_stairs",
    6: "descending_stairs",
    7: "standing_in_elevator",
    8: "moving_in_elevator",
    9: "walking_in_parking_lot",
    10: "walking_treadmill_flat",
    11: "walking_treadmill_inclined",
    12: "running_treadmill",
    13: "stepper",
    14: "cross_trainer",
    15: "cycling_horizontal",
    16: "cycling_vertical",
    17: "rowing",
    18: "jumping",
    19: "basketball",
}
"""Activity codes ``aXX`` of the UCI description (a10/a11: treadmill at 4 km/h, flat / 15 deg inclined;
a12: treadmill at 8 km/h; a15/a16: exercise bike in horizontal / vertical position)."""

_QUANTITIES = (("acc", "m/s^2", "acc"), ("gyr", "rad/s", "gyr"), ("mag", "a.u.", "mag"))
_PATH_RE = re.compile(r"^a(\d+)$"), re.compile(r"^p(\d+)$"), re.compile(r"^s(\d+)\.txt$", re.IGNORECASE)
_CHANNEL_SPECS = tuple(
    (f"{sensor}.{q}", unit, kind) for sensor in SENSORS for q, unit, kind in _QUANTITIES
)
"""(channel name, unit, kind) in column order: channel ``i`` is columns ``3i .. 3i+2``."""
_COLUMN_NAMES = tuple(
    f"{sensor}.{q}[{ax}]" for sensor in SENSORS for q, _, _ in _QUANTITIES for ax in "xyz"
)


def _path_facts(path: Path) -> dict[str, int] | None:
    parts = path.parts[-3:]
    if len(parts) != 3:
        return None
    found = [rx.match(part) for rx, part in zip(_PATH_RE, parts, strict=True)]
    if not all(found):
        return None
    a, p, s = (int(m.group(1)) for m in found if m is not None)
    return {"activity": a, "subject": p, "segment": s}


def can_read(path: Path) -> bool:
    """True for a ``sZZ.txt`` file whose first line holds 45 comma-separated numbers. Never raises."""
    try:
        path = Path(path)
        if not re.match(r"^s\d+\.txt$", path.name, re.IGNORECASE):
            return False
        head = sniff_text(path, 2048)
        if not head:
            return False
        return len(head.split("\n", 1)[0].split(",")) == N_COLUMNS
    except Exception:
        return False


def read_dsads_segment(
    path: str | PathLike[str], *, t0: float = 0.0, expected_rows: int | None = N_ROWS
) -> SensorStream:
    """Read one DSADS segment file into a 25 Hz stream.

    Channels: ``"<sensor>.acc"`` (m/s^2), ``"<sensor>.gyr"`` (rad/s), ``"<sensor>.mag"`` (``"a.u."``: the data
    set gives no physical unit), each ``(n, 3)`` in the unit's sensor frame, for the sensors ``torso``,
    ``right_arm``, ``left_arm``, ``right_leg``, ``left_leg``.

    When the path ends in ``aXX/pY/sZZ.txt``, metadata holds ``activity`` (code), ``activity_name``,
    ``subject``, ``segment`` and ``segment_start_s`` (``(ZZ - 1) * 5``: the segments are consecutive 5 s pieces
    of one 5-minute recording), and an interval of track ``"activity"`` covers the whole segment. Time starts at
    ``t0`` (s). ``expected_rows`` (default 125) refuses a shorter/longer file as truncated; None accepts any.

    Raises :class:`FileFormatError` naming file, line and field for a wrong column count, a non-numeric field, NaN,
    a value beyond what its unit can physically be, or a wrong number of rows.
    """
    p = path if isinstance(path, Path) else Path(path)
    text = read_text(p)
    data = parse_numeric(p, text, delimiter=",", n_columns=N_COLUMNS, names=_COLUMN_NAMES)
    if expected_rows is not None and data.shape[0] != expected_rows:
        short = data.shape[0] < expected_rows
        raise FileFormatError(
            p, f"found {data.shape[0]} rows, expected {expected_rows} (5 s at 25 Hz){' (truncated?)' if short else ''}",
            line=data.shape[0] + 1 if short else expected_rows + 1,
        )
    # one copy: the 15 (n, 3) blocks side by side in a read-only (15, n, 3) array; each channel is a contiguous
    # read-only view of it, which Channel keeps without copying again
    n_rows = data.shape[0]
    blocks = np.ascontiguousarray(data.reshape(n_rows, len(_CHANNEL_SPECS), 3).transpose(1, 0, 2))
    blocks.setflags(write=False)
    channels = {name: Channel(blocks[i], unit, frame="sensor", kind=kind)
                for i, (name, unit, kind) in enumerate(_CHANNEL_SPECS)}
    check_channels(p, channels, first_line=1)  # the data set has no missing samples: NaN is refused
    meta: dict[str, object] = {"source": str(p), "format": "dsads", "dataset": "dsads", "quirks": []}
    facts = _path_facts(resolve_path(p)) or _path_facts(p)
    intervals: list[Interval] = []
    if facts is not None:
        name = ACTIVITIES.get(facts["activity"], f"a{facts['activity']:02d}")
        meta.update(facts)
        meta["activity_name"] = name
        meta["segment_start_s"] = (facts["segment"] - 1) * N_ROWS / RATE
        n = data.shape[0]
        if n:
            intervals.append(Interval(t0, t0 + (n - 1) / RATE, name, "activity",
                                      {"code": facts["activity"]}))
    return SensorStream.regular(RATE, channels, t0=t0, intervals=intervals, metadata=meta)
