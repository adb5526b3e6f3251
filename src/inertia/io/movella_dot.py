"""Movella (Xsens) DOT CSV exports (Movella DOT app / SDK, "Inertial data" or "Sensor fusion" modes).

Layout: a preamble of ``Key:,value`` lines (``sep=,``, ``DeviceTag``, ``FirmwareVersion``, ``OutputRate``,
``FilterProfile``, ``Measurement Mode``, ``StartTime``, a copyright line and an empty line: 11 lines in the
qmt/imt recordings), then the header ``PacketCounter,SampleTimeFine,Acc_X,...`` and one comma-separated row per
sample. Units: ``Acc_*`` m/s^2, ``Gyr_*`` deg/s (converted to rad/s), ``Mag_*`` arbitrary units (kept ``a.u.``),
``FreeAcc_*`` m/s^2 (ENU), ``Quat_*`` (unit quaternion [w, x, y, z], sensor-to-ENU), ``Euler_*`` deg (-> rad;
components ``x, y, z`` in the file's column order ``Euler_X, Euler_Y, Euler_Z``, i.e. roll, pitch, yaw as Movella
names them: the reverse of :func:`inertia.core.rotations.to_ypr`'s ``[yaw, pitch, roll]``; no export here holds
them, so this is not checked on real data).

Time: ``SampleTimeFine`` is the sensor's microsecond clock, an unsigned 32-bit counter that wraps after
2^32 us (71.6 min); it is unwrapped, and ``time = SampleTimeFine / 1e6`` s on the unwrapped clock (sensors of one
synchronised recording usually share it, so their streams line up; :func:`read_movella_dot_recording` checks
this against the ``StartTime`` lines and fixes a disagreement, as in qmt ``shoulder_tracking``).
``PacketCounter`` (16 bit, may wrap) counts packets; a skip means lost packets.
"""

from __future__ import annotations

import re
from datetime import UTC, datetime
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.recording import Recording
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_samples
from inertia.io._quirks import Quirks
from inertia.io._text import header_fields, parse_numeric, read_text, require_integral, sniff_text, split_header

__all__ = ["NOMINAL_RATE", "can_read", "read_movella_dot_csv", "read_movella_dot_recording"]

NOMINAL_RATE = 60.0
"""The DOT's usual output rate (Hz); the file's ``OutputRate`` line is used when present."""

_MAX_PREAMBLE = 64
_WRAP_STF = 2**32
_WRAP_PC = 2**16
_WRAP_S = _WRAP_STF * 1e-6

# column prefix -> (quantity, unit in file, kind, frame, components)
_GROUPS: dict[str, tuple[str, str, str, str, tuple[str, ...]]] = {
    "Acc": ("acc", "m/s^2", "acc", "sensor", ("X", "Y", "Z")),
    "Gyr": ("gyr", "deg/s", "gyr", "sensor", ("X", "Y", "Z")),
    "Mag": ("mag", "a.u.", "mag", "sensor", ("X", "Y", "Z")),
    "FreeAcc": ("free_acc", "m/s^2", "acc", "ENU", ("X", "Y", "Z")),
    "Quat": ("quat", "1", "quat", "ENU", ("W", "X", "Y", "Z")),
    "Euler": ("euler", "deg", "angle", "ENU", ("X", "Y", "Z")),
}


def _find_header(lines: list[str]) -> int | None:
    for i, line in enumerate(lines):
        if line.lstrip().startswith("PacketCounter"):
            return i
    return None


def can_read(path: Path) -> bool:
    """True for a ``.csv`` whose first lines include ``PacketCounter,SampleTimeFine``. Never raises."""
    try:
        path = Path(path)
        if path.suffix.lower() != ".csv":
            return False
        head = sniff_text(path, 4096)
        return bool(head) and "PacketCounter" in head and "SampleTimeFine" in head
    except Exception:
        return False


def _segment_name(stem: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_\-]+", "_", stem.strip()).strip("_").lower()
    return name or "dot"


def _parse_preamble(lines: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in lines:
        if ":" not in line:
            continue
        key, _, value = line.partition(":")
        value = value.lstrip(",").strip().strip(",").strip()
        key = key.strip()
        if key and not key.startswith("sep"):
            out[key] = value
    return out


def read_movella_dot_csv(
    path: str | PathLike[str], *, segment: str | None = None, fill_skipped: bool = True
) -> SensorStream:
    """Read one Movella DOT CSV file into a stream (about 60 Hz).

    Channels ``"<segment>.acc"`` (m/s^2, sensor frame), ``"<segment>.gyr"`` (rad/s, converted from deg/s),
    ``"<segment>.mag"`` (``"a.u."``: the DOT gives no physical unit), plus ``.free_acc``, ``.quat``, ``.euler``
    when the export has them; each ``(n, 3)`` (``quat`` ``(n, 4)``). ``segment`` defaults to the file name
    (``head.csv`` -> ``head``); when the file's ``DeviceTag`` names another segment (both qmt ``head.csv`` files
    say ``upperarm``), the file name wins, an :class:`InertiaWarning` says so and ``metadata["quirks"]`` records it.

    Time is the unwrapped ``SampleTimeFine`` in seconds (wraps of the 32-bit microsecond counter are counted in
    ``metadata["sample_time_wraps"]``). When every step is a whole number of packets of one period (the DOT
    files step exactly 16667 us, so ``rate = 1e6 / 16667 = 59.9988`` Hz; ``metadata["nominal_rate_hz"]`` holds the
    file's ``OutputRate``), the stream is regular; packets that ``PacketCounter`` shows as skipped become NaN
    rows (``fill_skipped=True``, counted in ``metadata["skipped_packets"]``, with a warning). Otherwise the stream
    is irregular (``rate=None``) with the file's time stamps.

    Raises :class:`FileFormatError` (file, line, field) for a missing header, wrong column counts, non-numeric
    values, NaN, a value beyond what its unit can physically be, a repeated or decreasing
    ``SampleTimeFine``/``PacketCounter``.
    """
    p = Path(path)
    text = read_text(p)
    pre_lines, _ = split_header(text, _MAX_PREAMBLE)
    h = _find_header(pre_lines)
    if h is None:
        raise FileFormatError(p, f"no header line starting with 'PacketCounter' in the first {_MAX_PREAMBLE} lines")
    lines, body = split_header(text, h + 1)
    preamble = _parse_preamble(lines[:h])
    names = header_fields(lines[h], ",")
    if names and names[-1] == "" and len(names) > 1:
        raise FileFormatError(p, "header ends with an empty field name", line=h + 1, field=f"column {len(names)}")
    for req_i, req in enumerate(("PacketCounter", "SampleTimeFine")):
        if len(names) <= req_i or names[req_i] != req:
            raise FileFormatError(p, f"expected header field {req!r}", line=h + 1, field=f"column {req_i + 1}")
    dup = [n for n in set(names) if names.count(n) > 1]
    if dup:
        raise FileFormatError(p, f"header repeats the field {sorted(dup)[0]!r}", line=h + 1, field=sorted(dup)[0])
    first = h + 2
    data = parse_numeric(p, body, delimiter=",", n_columns=len(names), names=names, first_line=first)
    n = data.shape[0]
    require_integral(p, data[:, :2], first_line=first, names=names)
    pc = data[:, 0].astype(np.int64)
    stf = data[:, 1].astype(np.int64)
    for j, (vals, top) in enumerate(((pc, _WRAP_PC), (stf, _WRAP_STF))):
        out = np.flatnonzero((vals < 0) | (vals >= top))
        if out.size:
            r = int(out[0])
            raise FileFormatError(p, f"expected an unsigned counter below {top}, found {vals[r]}", line=first + r,
                                  field=names[j])

    for j, nm in enumerate(names):  # the export has no missing samples: NaN, inf and impossible values are refused
        group = _GROUPS.get(nm.rsplit("_", 1)[0])
        if group is not None:
            check_samples(p, nm, data[:, j], group[1], first_line=first)

    quirks = Quirks(p)
    seg = _segment_name(segment if segment is not None else p.stem)
    if segment is not None and seg != segment:
        raise ValidationError(f"segment {segment!r} must be letters, digits, '_' or '-'")
    tag = preamble.get("DeviceTag")
    if segment is None and tag is not None and _segment_name(tag) != seg:
        quirks.note(f"DeviceTag says {tag!r} but the file name says {seg!r}; the segment is taken from the file name")

    # --- time: unwrap SampleTimeFine, check against PacketCounter
    d_stf = np.diff(stf) % _WRAP_STF
    d_pc = np.diff(pc) % _WRAP_PC
    for r in map(int, np.flatnonzero(d_stf == 0)[:1]):
        raise FileFormatError(p, f"duplicate SampleTimeFine {stf[r + 1]} (same as line {first + r}); expected "
                              "strictly increasing", line=first + r + 1, field="SampleTimeFine")
    for r in map(int, np.flatnonzero(d_stf >= _WRAP_STF // 2)[:1]):
        raise FileFormatError(p, f"SampleTimeFine goes back from {stf[r]} (line {first + r}) to {stf[r + 1]}; "
                              "expected increasing (modulo the 32-bit wrap)", line=first + r + 1,
                              field="SampleTimeFine")
    for r in map(int, np.flatnonzero(d_pc == 0)[:1]):
        raise FileFormatError(p, f"PacketCounter {pc[r + 1]} repeats (line {first + r}); expected increasing",
                              line=first + r + 1, field="PacketCounter")
    for r in map(int, np.flatnonzero(d_pc >= _WRAP_PC // 2)[:1]):
        raise FileFormatError(p, f"PacketCounter goes back from {pc[r]} to {pc[r + 1]}", line=first + r + 1,
                              field="PacketCounter")
    wraps = int((np.diff(stf) < 0).sum())
    pc_wraps = int((np.diff(pc) < 0).sum())
    t_us = stf[0] + np.concatenate([[0], np.cumsum(d_stf)])
    k = np.concatenate([[0], np.cumsum(d_pc)])
    skipped = int((d_pc - 1).sum())

    m_rate = re.match(r"^\s*([\d.]+)\s*Hz", preamble.get("OutputRate", ""), re.IGNORECASE)
    nominal = float(m_rate.group(1)) if m_rate else NOMINAL_RATE
    rate: float | None = None
    index = np.arange(n)
    n_out = n
    if n > 1 and k[-1] > 0:
        base = float(t_us[-1] - t_us[0]) / float(k[-1])
        resid = np.abs((t_us - t_us[0]) - k * base)
        if base > 0 and float(resid.max()) <= 0.4e-3 * base and (fill_skipped or not skipped):
            rate = 1e6 / base
            if skipped:
                index = k
                n_out = int(k[-1]) + 1
    elif n == 1:
        rate = nominal
    if skipped:
        what = "filled with NaN rows" if rate is not None else "left as gaps in the (irregular) time stamps"
        quirks.note(f"PacketCounter skips {skipped} packet(s) at {int((d_pc > 1).sum())} place(s): {what}")

    if n_out != n:
        base_us = 1e6 / float(rate)  # type: ignore[arg-type]
        time_us = t_us[0] + np.arange(n_out) * base_us
        time_us[index] = t_us
        full = np.full((n_out, data.shape[1]), np.nan)
        full[index] = data
        data = full
    else:
        time_us = t_us.astype(np.float64)
    time = time_us * 1e-6

    channels: dict[str, Channel] = {}
    used = {"PacketCounter", "SampleTimeFine"}
    col = {nm: j for j, nm in enumerate(names)}
    for prefix, (qty, unit, kind, frame, comps) in _GROUPS.items():
        cols = [f"{prefix}_{c}" for c in comps]
        if not any(c in col for c in cols):
            continue
        missing = [c for c in cols if c not in col]
        if missing:
            raise FileFormatError(p, f"header has {prefix}_* but not {', '.join(missing)}", line=h + 1,
                                  field=missing[0])
        values = data[:, [col[c] for c in cols]]
        ch = Channel(values, unit, frame=frame, components=tuple(c.lower() for c in comps), kind=kind)
        channels[f"{seg}.{qty}"] = ch.to_si() if unit not in ("a.u.", "1") else ch
        used.update(cols)
    ignored = [nm for nm in names if nm not in used]
    meta: dict[str, Any] = {
        "source": str(p), "format": "movella_dot_csv", "segment": seg, "recording": p.parent.name,
        "device_tag": tag, "preamble": preamble, "nominal_rate_hz": nominal, "skipped_packets": skipped,
        "sample_time_wraps": wraps, "packet_counter_wraps": pc_wraps, "first_packet": int(pc[0]), "rows": n,
        "quirks": quirks.as_metadata(),
    }
    if ignored:
        meta["ignored_columns"] = ignored
    return SensorStream(time, channels, rate=rate, metadata=meta)


def _start_time_s(stream: SensorStream) -> float | None:
    """The preamble's ``StartTime`` (``2024-12-09_17:42:07_985 CET``) as seconds (naive local time), or None."""
    text = stream.metadata.get("preamble", {}).get("StartTime", "")
    m = re.match(r"^(\d{4})-(\d{2})-(\d{2})_(\d{2}):(\d{2}):(\d{2})_(\d{3})", text)
    if m is None:
        return None
    y, mo, d, h, mi, sec, ms = (int(g) for g in m.groups())
    try:
        return datetime(y, mo, d, h, mi, sec, tzinfo=UTC).timestamp() + ms / 1000.0
    except ValueError:
        return None


def read_movella_dot_recording(
    folder: str | PathLike[str], *, fill_skipped: bool = True, clock_tolerance: float = 0.1
) -> Recording:
    """Every DOT CSV of ``folder`` (one per segment, e.g. ``head_chest/{chest,head}.csv``) as a
    :class:`~inertia.core.recording.Recording` keyed by segment.

    The streams keep their ``SampleTimeFine`` clock, which synchronised DOTs share. When two files' clocks
    disagree with their preamble ``StartTime`` by more than ``clock_tolerance`` s (real case: qmt
    ``shoulder_tracking``, both "Synced", StartTime 8 ms apart but SampleTimeFine 4.18 s apart), the later files
    are shifted so that their start offsets follow ``StartTime`` (ms resolution: about one sample); an
    :class:`InertiaWarning` says so and ``metadata["quirks"]``/``metadata["clock_shift_s"]`` record the shift.
    Files whose first samples lie on either side of a 32-bit wrap are moved by whole wraps (2^32 us), quietly
    (recorded in ``clock_shift_s``).
    """
    d = Path(folder)
    files = sorted(f for f in d.glob("*.csv") if can_read(f)) if d.is_dir() else []
    if not files:
        raise FileFormatError(d, "no Movella DOT CSV files (PacketCounter,SampleTimeFine header) in this folder")
    streams: dict[str, SensorStream] = {}
    for f in files:
        s = read_movella_dot_csv(f, fill_skipped=fill_skipped)
        streams[s.metadata["segment"]] = s
    quirks = Quirks(d)
    shifts: dict[str, float] = {}
    names = list(streams)
    ref = streams[names[0]]
    ref_start = _start_time_s(ref)
    for nm in names[1:]:
        s = streams[nm]
        start = _start_time_s(s)
        if ref_start is None or start is None or s.n == 0 or ref.n == 0:
            continue
        expected = ref.time[0] + (start - ref_start)
        delta = float(s.time[0] - expected)
        n_wraps = round(delta / _WRAP_S)  # the two counters may sit on either side of a 32-bit wrap
        residual = delta - n_wraps * _WRAP_S
        shift = -delta if abs(residual) > clock_tolerance else -n_wraps * _WRAP_S
        if shift == 0:
            continue
        meta = s.metadata
        if abs(residual) > clock_tolerance:
            msg = (f"SampleTimeFine of {nm} is {residual:+.3f} s off {names[0]}'s clock given their StartTime "
                   f"lines; {nm} shifted to follow StartTime (about one sample accurate)")
            quirks.note(msg)
            meta["quirks"] = [*meta.get("quirks", []), msg]
        shifts[nm] = shift
        meta["clock_shift_s"] = shift
        streams[nm] = s.replace(time=s.time + shift, metadata=meta)
    return Recording(streams, metadata={"source": str(d), "format": "movella_dot_csv", "recording": d.name,
                                        "quirks": quirks.as_metadata(), "clock_shift_s": shifts})
