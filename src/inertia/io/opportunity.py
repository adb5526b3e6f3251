"""OPPORTUNITY Activity Recognition (Roggen et al. 2010; UCI dataset 226): ``S?-ADL?.dat`` / ``S?-Drill.dat``.

A ``.dat`` file is a whitespace-separated text matrix, one line per sample (30 Hz nominal), with the columns of
``column_names.txt`` in order: first ``MILLISEC`` (ms), then the sensor columns, last the annotation tracks
(``Locomotion``, ``HL_Activity``, ``LL_Left_Arm``, ...; integer codes of ``label_legend.txt``, 0 = null);
``NaN`` where a wireless sample was lost (kept NaN).

Units, per ``column_names.txt`` (``value = round(...)``, ``unit = ...``), converted to SI at load:

- ``milli g``: m/s^2. Where the formula says ``original_value / 9.8 * 1000`` (the Xsens IMUs, shoe IMUs) the
  original m/s^2 value is restored with the data set's own g = 9.8 (``value * 9.8 / 1000``); the other
  accelerometers (``round(original_value)`` in milli g) convert with standard gravity 9.80665.
- ``degrees`` -> rad; ``millimetres`` -> m.
- ``unknown`` / ``none`` with ``original_value * 1000`` (IMU gyroscopes, magnetometers, quaternions): the original
  value is restored (``value / 1000``) and kept as ``a.u.`` (``"1"`` for the quaternions).
- ``mm/s`` given for the shoe IMUs' angular velocities (``AngVel*``: a unit of speed for a rate of turn, a slip
  of the documentation): restored (``value / 1000``) and kept ``a.u.``; recorded in the quirks.
- ``logical (0/1)`` (reed switches): kept as 0/1 floats (NaN where lost), unit ``"1"``.

Channel names ``"<sensor>.<quantity>"``: sensors ``acc_<location>`` (the body-worn and object accelerometers;
``^``/``_`` of the location become ``_up``/``_low``: ``RKN^`` -> ``acc_rkn_up``), ``imu_<location>``
(``imu_back``, ``imu_l-shoe``, ...), ``reed_<place>``, ``tag1`` .. ``tag4`` (location tags); quantities ``acc``,
``gyr``, ``mag``, ``quat`` (components ``q1..q4`` in file order, kind ``"other"``: the convention is not stated),
``euler``, ``acc_nav``, ``gyr_nav``, ``compass``, ``state``, ``pos``. ``quat``, ``euler``, ``*_nav`` and ``pos``
say ``frame="world"`` in the sense of "the recording system's own earth/room frame as stored": the dataset does not
document its axes, so it is not known to be the project's Z-up world (nothing is converted). Annotation tracks
become both label channels ``"label.<track>"`` (int64 codes) and intervals (one per run of a non-zero code,
track = the column name, label = the legend name).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from inertia.core import units
from inertia.core.errors import FileFormatError, UnitError, ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, Interval, SensorStream
from inertia.io._checks import check_channels
from inertia.io._quirks import Quirks
from inertia.io._text import check_increasing, parse_numeric, read_text, require_integral, sniff_text

__all__ = [
    "NOMINAL_RATE",
    "OpportunityColumn",
    "OpportunityColumns",
    "can_read",
    "read_opportunity_column_names",
    "read_opportunity_dat",
    "read_opportunity_label_legend",
]

NOMINAL_RATE = 30.0
"""Nominal sampling rate of the ``.dat`` files (Hz); the MILLISEC stamps are whole ms, so the stream is
irregular (``rate=None``) and ``metadata["nominal_rate_hz"]`` holds 30."""

_DAT_NAME_RE = re.compile(r"^S\d+-(ADL\d+|Drill)\.dat$", re.IGNORECASE)
_COLUMN_RE = re.compile(r"^\s*Column:\s*(\d+)\s+(.*?)\s*$")
_LEGEND_RE = re.compile(r"^\s*(\d+)\s+-\s+(.+?)\s+-\s+(.*?)\s*$")

# measure token -> (quantity, component or None for a scalar, kind, frame)
_MEASURES: tuple[tuple[re.Pattern[str], str, str | None, str, str], ...] = (
    (re.compile(r"^acc([XYZ])$"), "acc", r"\1", "acc", "sensor"),
    (re.compile(r"^gyro([XYZ])$"), "gyr", r"\1", "gyr", "sensor"),
    (re.compile(r"^magnetic([XYZ])$"), "mag", r"\1", "mag", "sensor"),
    (re.compile(r"^Quaternion(\d)$"), "quat", r"q\1", "other", "world"),
    (re.compile(r"^Eu([XYZ])$"), "euler", r"\1", "angle", "world"),
    (re.compile(r"^Nav_A([xyzXYZ])$"), "acc_nav", r"\1", "acc", "world"),
    (re.compile(r"^Body_A([xyzXYZ])$"), "acc", r"\1", "acc", "sensor"),
    (re.compile(r"^AngVelBodyFrame([XYZ])$"), "gyr", r"\1", "gyr", "sensor"),
    (re.compile(r"^AngVelNavFrame([XYZ])$"), "gyr_nav", r"\1", "gyr", "world"),
    (re.compile(r"^Compass$"), "compass", None, "angle", "none"),
    (re.compile(r"^([XYZ])$"), "pos", r"\1", "pos", "world"),
    (re.compile(r"^S(\d+)$"), "state", r"s\1", "other", "none"),
)


@dataclass(frozen=True)
class OpportunityColumn(ResultMixin):
    """One column of ``column_names.txt``.

    ``index`` is the 1-based column number, ``line`` its line in ``column_names.txt``; ``role`` is ``"time"``,
    ``"sensor"`` or ``"label"``; for sensor columns ``channel``/``component`` place it in the stream,
    ``unit``/``factor`` convert it (``si_value = value * factor`` in ``unit``), ``raw_unit``/``formula`` are as
    written in the file.
    """

    index: int
    name: str
    role: str
    line: int
    raw_unit: str = ""
    formula: str = ""
    channel: str = ""
    component: str | None = None
    kind: str = "other"
    frame: str = "sensor"
    unit: str = "1"
    factor: float = 1.0


@dataclass(frozen=True)
class OpportunityColumns(ResultMixin):
    """The parsed ``column_names.txt``: the columns in order, plus the quirks met while mapping them."""

    columns: tuple[OpportunityColumn, ...]
    source: str | None = None
    quirks: tuple[str, ...] = ()

    def __len__(self) -> int:
        return len(self.columns)

    def __iter__(self) -> Iterator[OpportunityColumn]:
        return iter(self.columns)

    def __getitem__(self, i: int) -> OpportunityColumn:
        return self.columns[i]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.columns)

    @property
    def label_tracks(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.columns if c.role == "label")

    def channels(self) -> dict[str, list[OpportunityColumn]]:
        """Sensor columns grouped by channel name, in order of first appearance."""
        out: dict[str, list[OpportunityColumn]] = {}
        for c in self.columns:
            if c.role == "sensor":
                out.setdefault(c.channel, []).append(c)
        return out


def _location(token: str) -> str:
    t = token.lower()
    if t.endswith("^"):
        t = t[:-1] + "_up"
    elif t.endswith("_"):
        t = t[:-1] + "_low"
    return re.sub(r"[^a-z0-9_\-]+", "_", t).strip("_") or "x"


def _sanitize(text: str) -> str:
    return re.sub(r"[^a-z0-9_\-]+", "_", text.lower()).strip("_") or "x"


def _unit_of(raw_unit: str, formula: str, measure: str, quirks: Quirks, line: int, angvel: list[int]
             ) -> tuple[str, float]:
    """(SI or declared unit, factor) such that ``value * factor`` is in that unit; ``angvel`` collects the lines
    of angular velocities stated in mm/s (one note for all of them)."""
    u = raw_unit.strip().lower()
    f = formula.replace(" ", "")
    scaled = "*1000" in f
    if u == "milli g":
        if "/9.8*1000" in f:
            return "m/s^2", 9.8 / 1000.0
        return "m/s^2", units.STANDARD_GRAVITY / 1000.0
    if u in ("unknown", "none"):
        return ("1" if u == "none" else "a.u."), (1e-3 if scaled else 1.0)
    if u == "mm/s" and measure.startswith("AngVel"):
        angvel.append(line)
        return "a.u.", (1e-3 if scaled else 1.0)
    if u.startswith("logical"):
        return "1", 1.0
    aliases = {"degrees": "deg", "millimetres": "mm", "millimeters": "mm"}
    try:
        declared = units.normalize_unit(aliases.get(u, raw_unit.strip()))
    except UnitError:
        quirks.note(f"line {line}: unknown unit {raw_unit!r}; kept as a.u.", stacklevel=4)
        return "a.u.", 1.0
    si = units.si_unit_of(declared)
    return si, float(units.convert(1.0, declared, si))


def _map_sensor(words: list[str]) -> tuple[str, str, str | None, str, str]:
    """(sensor, quantity, component, kind, frame) of a sensor column's name words."""
    if len(words) >= 3 and words[0] == "REED" and words[1] == "SWITCH":
        comp = words[3].lower() if len(words) > 3 else "s"
        return f"reed_{_sanitize(words[2])}", "state", comp, "other", "none"
    if words and words[0] == "LOCATION" and len(words) >= 3:
        return _sanitize(words[1]), "pos", words[2].lower(), "pos", "world"
    measure = words[-1] if words else ""
    if words and words[0] == "Accelerometer" and len(words) == 3:
        sensor = f"acc_{_location(words[1])}"
    elif words and words[0] == "InertialMeasurementUnit" and len(words) == 3:
        sensor = f"imu_{_location(words[1])}"
    else:
        sensor = _sanitize("_".join(words[:-1])) if len(words) > 1 else "sensor"
    for rx, qty, comp, kind, frame in _MEASURES:
        m = rx.match(measure)
        if m:
            return sensor, qty, (m.expand(comp).lower() if comp is not None else None), kind, frame
    return sensor, _sanitize(measure), None, "other", "none"


def read_opportunity_column_names(path: str | PathLike[str]) -> OpportunityColumns:
    """Parse ``column_names.txt`` (``Column: N <name>; value = <formula>, unit = <unit>`` lines, the label
    columns after ``Label columns:``) into :class:`OpportunityColumns`.

    Column numbers must run 1, 2, 3, ... and the first column must be ``MILLISEC``. Quirks of the real file are
    handled and listed in ``quirks`` (with an :class:`InertiaWarning`): the 12 object accelerometers
    (``CUP`` .. ``GLASS``) name their three acceleration columns ``accX`` three times (taken as x, y, z in column
    order); the shoe IMUs' angular velocities say ``mm/s`` (kept ``a.u.``).
    """
    p = Path(path)
    text = read_text(p, encoding="latin-1")
    quirks = Quirks(p)
    angvel: list[int] = []
    cols: list[OpportunityColumn] = []
    in_labels = False
    for lineno, raw in enumerate(text.split("\n"), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.lower().startswith("label columns"):
            in_labels = True
            continue
        m = _COLUMN_RE.match(line)
        if m is None:
            if line.endswith(":") and not cols:
                continue  # "Data columns:"
            raise FileFormatError(p, f"expected 'Column: <number> <name>...', found {line[:60]!r}", line=lineno)
        number, desc = int(m.group(1)), m.group(2)
        if number != len(cols) + 1:
            raise FileFormatError(p, f"column number {number} out of order; expected {len(cols) + 1}",
                                  line=lineno, field="Column")
        name, _, rest = desc.partition(";")
        name = name.strip()
        if not name:
            raise FileFormatError(p, "column without a name", line=lineno)
        if number == 1:
            if name != "MILLISEC":
                raise FileFormatError(p, f"the first column must be MILLISEC, found {name!r}", line=lineno)
            cols.append(OpportunityColumn(1, name, "time", lineno, raw_unit="ms", channel="time", unit="s",
                                          factor=1e-3, frame="none"))
            continue
        if in_labels or not rest.strip():
            cols.append(OpportunityColumn(number, name, "label", lineno, channel=f"label.{_sanitize(name)}",
                                          kind="label", frame="none"))
            continue
        mu = re.search(r"unit\s*=\s*(.+?)\s*$", rest)
        mv = re.search(r"value\s*=\s*(.+?)\s*(?:,\s*unit\s*=|$)", rest)
        raw_unit = mu.group(1) if mu else ""
        formula = mv.group(1) if mv else ""
        words = name.split()
        sensor, qty, comp, kind, frame = _map_sensor(words)
        unit, factor = _unit_of(raw_unit, formula, words[-1], quirks, lineno, angvel)
        cols.append(OpportunityColumn(number, name, "sensor", lineno, raw_unit=raw_unit, formula=formula,
                                      channel=f"{sensor}.{qty}", component=comp, kind=kind, frame=frame,
                                      unit=unit, factor=factor))
    if not cols:
        raise FileFormatError(p, "no 'Column:' lines found")
    # duplicate components inside a channel (KNIFE1/KNIFE2 say accX three times)
    if angvel:
        quirks.note(f"{len(angvel)} angular-velocity columns (lines {angvel[0]}-{angvel[-1]}) state the unit "
                      "'mm/s'; kept as a.u. (value / 1000 per their formula)")
    dup_notes: list[str] = []
    groups: dict[str, list[int]] = {}
    for i, c in enumerate(cols):
        if c.role == "sensor":
            groups.setdefault(c.channel, []).append(i)
    for ch, idx in groups.items():
        comps = [cols[i].component for i in idx]
        if len(set(comps)) == len(comps):
            continue
        if len(comps) == 3 and len(set(comps)) == 1:
            new = ["x", "y", "z"]
        else:
            new = [f"{c or 'v'}{k}" for k, c in enumerate(comps)]
        for i, c in zip(idx, new, strict=True):
            cols[i] = _replace(cols[i], component=c)
        dup_notes.append(f"{ch} (columns {cols[idx[0]].index}-{cols[idx[-1]].index})")
    if dup_notes:
        quirks.note(f"{len(dup_notes)} accelerometers name their three columns 'accX' three times, taken as "
                      f"x, y, z in column order: {', '.join(dup_notes)}")
    for ch, idx in groups.items():
        if len({cols[i].unit for i in idx}) > 1:
            i = idx[-1]
            raise FileFormatError(p, f"channel {ch} mixes units {sorted({cols[j].unit for j in idx})}",
                                  line=cols[i].line, field=cols[i].name)
    return OpportunityColumns(tuple(cols), str(p), tuple(quirks))


def _replace(c: OpportunityColumn, **kw: Any) -> OpportunityColumn:
    d = {k: getattr(c, k) for k in c.__dataclass_fields__}
    d.update(kw)
    return OpportunityColumn(**d)


def read_opportunity_label_legend(path: str | PathLike[str]) -> dict[str, dict[int, str]]:
    """Parse ``label_legend.txt`` (``<code>   -   <track>   -   <label>``): ``{track: {code: label}}``."""
    p = Path(path)
    text = read_text(p, encoding="latin-1")
    out: dict[str, dict[int, str]] = {}
    for lineno, raw in enumerate(text.split("\n"), start=1):
        line = raw.strip()
        if not line or line.lower().startswith("unique index"):
            continue
        m = _LEGEND_RE.match(line)
        if m is None:
            raise FileFormatError(p, f"expected '<code> - <track> - <label>', found {line[:60]!r}", line=lineno)
        out.setdefault(m.group(2), {})[int(m.group(1))] = m.group(3)
    return out


def can_read(path: Path) -> bool:
    """True for ``S<k>-ADL<j>.dat`` / ``S<k>-Drill.dat``, or a ``.dat`` whose first line holds 100+ numbers."""
    try:
        path = Path(path)
        if path.suffix.lower() != ".dat" or not path.is_file():
            return False
        if _DAT_NAME_RE.match(path.name):
            return True
        head = sniff_text(path, 16384)
        if not head:
            return False
        tokens = head.split("\n", 1)[0].split()
        return len(tokens) >= 100 and all(re.match(r"^[-+\d.eE]+$|^NaN$", t) for t in tokens[:20])
    except Exception:
        return False


def _find_beside(path: Path, name: str) -> Path | None:
    for d in (path.parent, path.parent / "meta", path.parent.parent / "meta", path.parent.parent / "dataset"):
        if (d / name).is_file():
            return d / name
    return None


def _runs(codes: np.ndarray) -> list[tuple[int, int, int]]:
    """(start, stop_exclusive, code) of each run of a non-zero code."""
    if codes.size == 0:
        return []
    edges = np.flatnonzero(np.diff(codes)) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [codes.size]])
    return [(int(a), int(b), int(codes[a])) for a, b in zip(starts, stops, strict=True) if codes[a] != 0]


def read_opportunity_dat(
    path: str | PathLike[str],
    column_names: str | PathLike[str] | OpportunityColumns | None = None,
    *,
    label_legend: str | PathLike[str] | dict[str, dict[int, str]] | None = None,
) -> SensorStream:
    """Read one OPPORTUNITY ``.dat`` file into a stream (irregular time stamps, 30 Hz nominal).

    ``column_names`` is ``column_names.txt`` (path or parsed); by default it is looked for beside the file, in
    ``meta/`` beside or one level up. ``label_legend`` (default: ``label_legend.txt`` found the same way)
    names the label codes; without it the labels are the codes as text. See the module docstring for channel
    names and units. ``time`` = MILLISEC / 1000 s. ``metadata`` holds the source, subject and run parsed from
    ``S<k>-<run>.dat``, the nominal rate, per-channel counts of NaN samples and the column quirks.

    Raises :class:`FileFormatError` (file, 1-based line, field) for a wrong number of columns, a non-numeric
    token, a NaN/non-increasing MILLISEC, a NaN/non-integer label code, or a value beyond what its unit can
    physically be. NaN sensor samples (lost) stay NaN, counted in an :class:`InertiaWarning` and the quirks.
    """
    p = Path(path)
    if column_names is None:
        cn = _find_beside(p, "column_names.txt")
        if cn is None:
            raise ValidationError(f"{p}: no column_names.txt beside it; pass column_names=")
        column_names = cn
    cols = column_names if isinstance(column_names, OpportunityColumns) else read_opportunity_column_names(
        column_names)
    if label_legend is None:
        base = Path(cols.source) if cols.source else p
        lg = _find_beside(base, "label_legend.txt") or _find_beside(p, "label_legend.txt")
        legend = read_opportunity_label_legend(lg) if lg is not None else {}
    elif isinstance(label_legend, dict):
        legend = label_legend
    else:
        legend = read_opportunity_label_legend(label_legend)

    text = read_text(p, encoding="latin-1")
    names = cols.names
    data = parse_numeric(p, text, delimiter=None, n_columns=len(cols), names=names)
    t_ms = data[:, 0]
    check_increasing(p, t_ms, first_line=1, field="MILLISEC")
    if np.isnan(t_ms).any():
        r = int(np.flatnonzero(np.isnan(t_ms))[0])
        raise FileFormatError(p, "MILLISEC is NaN; expected a time stamp in ms", line=r + 1, field="MILLISEC")
    time = t_ms * 1e-3

    channels: dict[str, Channel] = {}
    nan_counts: dict[str, int] = {}
    for ch, members in cols.channels().items():
        idx = [c.index - 1 for c in members]
        first = members[0]
        vals = data[:, idx] * np.array([c.factor for c in members])
        comps = tuple(c.component or "v" for c in members)
        if len(members) == 1 and members[0].component is None:
            vals, comps = vals[:, 0], ()
        channels[ch] = Channel(vals, first.unit, frame=first.frame, components=comps, kind=first.kind)
        nan_counts[ch] = int(np.isnan(vals).any(axis=-1).sum()) if vals.ndim == 2 else int(np.isnan(vals).sum())
    quirks = Quirks(p, cols.quirks)  # the column names' quirks, warned about when that file was read
    # NaN is a lost wireless sample (the data set's convention): kept, counted in a warning and the quirks
    check_channels(p, channels, missing=True, first_line=1, quirks=quirks)
    intervals: list[Interval] = []
    label_cols = [c for c in cols if c.role == "label"]
    if label_cols:
        idx = [c.index - 1 for c in label_cols]
        require_integral(p, data[:, idx], first_line=1, names=names, columns=idx)
        for c, j in zip(label_cols, idx, strict=True):
            codes = data[:, j].astype(np.int64)
            channels[c.channel] = Channel(codes, "1", frame="none", kind="label")
            names_of = legend.get(c.name, {})
            for a, b, code in _runs(codes):
                intervals.append(Interval(time[a], time[b - 1], names_of.get(code, str(code)), c.name,
                                          {"code": code}))
    meta: dict[str, Any] = {"source": str(p), "format": "opportunity_dat", "dataset": "opportunity",
                            "nominal_rate_hz": NOMINAL_RATE, "column_names": cols.source,
                            "nan_samples": nan_counts, "quirks": quirks.as_metadata()}
    m = re.match(r"^S(\d+)-(ADL\d+|Drill)\.dat$", p.name, re.IGNORECASE)
    if m:
        meta["subject"] = int(m.group(1))
        meta["run"] = m.group(2)
    return SensorStream(time, channels, rate=None, intervals=intervals, metadata=meta)
