"""Reader for RepoIMU CSV files (Szczesna et al. 2016, github agnieszkaszczesna/RepoIMU).

Layout (``;``-separated text, two header lines, 14 columns per data row)::

    Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;
    ;W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;
    0.08;1;0;1.6232e-035;0;-0.071594;0.21157;9.7958;0.002314;-0.00634;0.001322;-0.33533;0.19856;-0.88708

Columns: time (s); Vicon reference quaternion ``W X Y Z``; accelerometer ``X Y Z`` (m/s^2); gyroscope ``X Y Z``
(rad/s); magnetometer ``X Y Z`` (no unit stated by the dataset -> ``"a.u."``). The IMU axes are the sensor frame.
The Vicon quaternion is sensor-to-world, but its "world" is the marker frame at the first sample (the quaternion is
identity there in every T-stick trial), not a levelled lab frame: its +Z is the stick's starting z axis, 1.2-1.8 deg
from vertical; its heading is arbitrary (not magnetic north); and the marker frame is about 2.8 deg from the IMU
axes. Measured on all 28 T-stick trials (``docs/orientation.md``, "RepoIMU"); the stream keeps the file's values
(frame ``"world"`` in that sense) and :mod:`inertia.orientation.alignment` converts them, once, for comparisons. The
gyroscope saturates at about 7.3-7.4 rad/s (Test05, Test06, Test07_Trial3, Test10), where the Vicon shows up to
16 rad/s: no filter can follow those trials.

:func:`read_repoimu` returns a :class:`SensorStream` with channels ``"imu.acc"``, ``"imu.gyr"``, ``"imu.mag"`` and
``"opt.quat"`` (kind ``quat``, frame ``"world"``). T-stick files are regular at 100 Hz; pendulum files have
irregular time stamps (``rate=None``).

Quirks of the published files, each handled, warned about (:class:`InertiaWarning`) and recorded in
``metadata["quirks"]`` (none is hidden):

- header lines end in ``;`` (data rows do not); the six Test02a/02b pendulum files have a variant header
  (``Time``/``s``, no trailing ``;``) and CRLF line ends. Both variants are accepted; CRLF is not a quirk to warn
  about (any line end is read).
- a decimal comma (``-8,00E-05`` in ``Pendulum_Test02a_Trial1_Segment_3.csv``) is read as a decimal point.
- the Vicon quaternion is all zeros (7 static files: no reference) or not of unit norm (38 rows; norm down to
  0.006). Rows whose norm differs from 1 by more than :data:`QUAT_NORM_TOL` become NaN in ``"opt.quat"``;
  ``metadata["reference_zero_rows"]`` and ``metadata["reference_nonunit_rows"]`` count them. The accepted rows
  (|norm - 1| <= 0.01; the file prints 5 significant digits) are renormalised to unit norm.
- repeated time stamps (dt = 0; 18 in the pendulum files, time printed with 10 ms resolution): the container
  needs strictly increasing time, so the **later row of a repeated time stamp is dropped** (the first is kept).
  ``metadata["duplicate_time_rows"]`` lists the dropped 1-based line numbers and ``"duplicate_time_identical"``
  how many of them were identical copies. ``on_duplicate="raise"`` refuses such files instead.

Time stamps that go back are an error (:class:`FileFormatError`), as are wrong column counts, non-numeric fields,
inf, NaN outside the Vicon quaternion, values beyond what their unit can physically be (:mod:`inertia.io._checks`)
and a missing or unexpected header; each error names the file, the 1-based line and the field.
"""

from __future__ import annotations

import re
from os import PathLike
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_samples
from inertia.io._quirks import Quirks, drop_repeated_times
from inertia.io._sniff import head_bytes, read_bytes

__all__ = ["COLUMNS", "QUAT_NORM_TOL", "TSTICK_RATE_HZ", "can_read", "parse_repoimu_name", "read_repoimu"]

COLUMNS = ("time", "opt.w", "opt.x", "opt.y", "opt.z", "acc.x", "acc.y", "acc.z", "gyr.x", "gyr.y", "gyr.z",
           "mag.x", "mag.y", "mag.z")
"""The 14 columns of a data row (names used in error messages as the field)."""

QUAT_NORM_TOL = 0.01
"""Vicon quaternions with ``|norm - 1|`` above this are not a valid reference (NaN rows)."""

TSTICK_RATE_HZ = 100.0
"""The T-stick files are sampled at 100 Hz (dt = 0.01 s in every file)."""

_NAME_RE = re.compile(
    r"^(?P<kit>TStick|Pendulum)_(?P<test>Test\d+[a-z]?)_(?P<trial>Static|Trial\d+)(?:_Segment_(?P<segment>\d+))?$",
    re.IGNORECASE,
)


def parse_repoimu_name(path: str | PathLike[str]) -> dict[str, Any]:
    """Dataset facts from a RepoIMU file name: ``kit`` (``"TStick"``/``"Pendulum"``), ``test`` (``"Test02a"``),
    ``trial`` (``"Trial1"`` or ``"Static"``), ``segment`` (pendulum segment 1-3). ``{}`` for other names."""
    m = _NAME_RE.match(Path(path).stem)
    if not m:
        return {}
    kit = "TStick" if m["kit"].lower() == "tstick" else "Pendulum"
    out: dict[str, Any] = {"kit": kit, "test": m["test"][0].upper() + m["test"][1:], "trial": m["trial"]}
    if m["segment"] is not None:
        out["segment"] = int(m["segment"])
    return out


def can_read(path: Path) -> bool:
    """True for a ``.csv`` whose first line is a RepoIMU header (``Time...;Vicon Orientation;...``). Never raises."""
    try:
        path = Path(path)
        head = head_bytes(path, 256) if path.suffix.lower() == ".csv" else None
        if head is None:
            return False
        first = head.split(b"\n", 1)[0].rstrip(b"\r")
        return first.startswith(b"Time") and b";Vicon Orientation;" in first and b"IMU Acceleration" in first
    except Exception:
        return False


def _check_header(path: Path, lines: list[str]) -> None:
    if len(lines) < 2:
        raise FileFormatError(path, f"expected 2 header lines, the file has {len(lines)} line(s)",
                              line=len(lines) + 1)
    h1 = lines[0].split(";")
    if not (h1[0].strip().startswith("Time") and "Vicon Orientation" in lines[0]
            and "IMU Acceleration" in lines[0] and "IMU Gyroscope" in lines[0] and "IMU Magnetometer" in lines[0]):
        raise FileFormatError(path, "expected the RepoIMU header 'Time (s);Vicon Orientation;;;;IMU Acceleration;;;"
                                    f"IMU Gyroscope;;;IMU Magnetometer;;;', got {lines[0][:80]!r}", line=1)
    h2 = lines[1].rstrip(";").split(";")
    want = ["W", "X", "Y", "Z", "X", "Y", "Z", "X", "Y", "Z", "X", "Y", "Z"]
    if len(h2) != 14 or [c.strip().upper() for c in h2[1:]] != want:
        raise FileFormatError(path, f"expected the second header line ';W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;', got "
                                    f"{lines[1][:80]!r}", line=2)


_PLAIN_CHARS = b"0123456789.eE+-;\n"


def _parse_plain_rows(lines: list[str]) -> NDArray[np.float64] | None:
    """Fast path of :func:`_parse_rows`: ``numpy.loadtxt`` on data lines made only of digits, ``.eE+-`` and
    ``;`` (no decimal comma, blank, letter or trailing ``;``), when every line gives 14 numbers; else None.

    On such lines both paths parse every token with the same correctly rounded decimal conversion, so the
    values are identical; anything else (or any doubt) goes to the line-by-line path, which names the line.
    """
    if not lines:
        return None
    block = "\n".join(lines)
    if not block.isascii() or block.encode("ascii").translate(None, _PLAIN_CHARS):
        return None
    try:
        data = np.loadtxt(lines, delimiter=";", comments=None, ndmin=2, dtype=np.float64)
    except (ValueError, TypeError, IndexError):
        return None
    if data.shape != (len(lines), 14):
        return None
    return data


def _parse_rows(path: Path, lines: list[str]) -> tuple[NDArray[np.float64], list[int]]:
    """Parse the data lines (file lines 3...) into an ``(n, 14)`` float array; return it and the 1-based line
    numbers holding a decimal comma."""
    fast = _parse_plain_rows(lines)
    if fast is not None:
        return fast, []
    rows: list[list[str]] = []
    comma_lines: list[int] = []
    for k, line in enumerate(lines):
        lineno = k + 3
        fields = line.split(";")
        if len(fields) == 15 and fields[-1].strip() == "":
            fields.pop()  # a trailing ';' as in the header lines
        if len(fields) != 14:
            what = "an empty line" if not line.strip() else f"{len(fields)} field(s)"
            raise FileFormatError(path, f"expected 14 ';'-separated fields, found {what}", line=lineno)
        if "," in line:
            comma_lines.append(lineno)
            fields = [f.replace(",", ".", 1) if f.count(",") == 1 and "." not in f else f for f in fields]
        rows.append(fields)
    if not rows:
        return np.empty((0, 14)), comma_lines
    try:
        return np.array(rows, dtype=np.float64), comma_lines
    except ValueError:
        pass
    for k, fields in enumerate(rows):  # slow path only to locate the bad field
        for j, token in enumerate(fields):
            try:
                float(token)
            except ValueError:
                raise FileFormatError(path, f"expected a number, got {token[:40]!r}", line=k + 3,
                                      field=COLUMNS[j]) from None
    raise FileFormatError(path, "non-numeric data")  # pragma: no cover - the loop above always finds it


def read_repoimu(
    path: str | PathLike[str],
    *,
    on_duplicate: Literal["drop", "raise"] = "drop",
) -> SensorStream:
    """Read one RepoIMU CSV file (T-stick or pendulum segment) into a :class:`SensorStream`.

    Parameters
    ----------
    path : the ``.csv`` file.
    on_duplicate : what to do with a repeated time stamp: ``"drop"`` (default) keeps the first row and drops the
        later one, with an :class:`InertiaWarning` and the dropped lines in ``metadata["duplicate_time_rows"]``;
        ``"raise"`` raises :class:`FileFormatError` naming the line.

    Returns
    -------
    SensorStream with time (s, as in the file), ``"imu.acc"`` (m/s^2, sensor), ``"imu.gyr"`` (rad/s, sensor),
    ``"imu.mag"`` (a.u., sensor), ``"opt.quat"`` (``[w, x, y, z]`` sensor-to-Vicon-world, NaN rows where the
    reference is zero or not of unit norm). ``rate`` is 100 Hz for T-stick files (and for a file with another
    name whose time stamps are regular at 100 Hz); ``None`` for pendulum files (irregular by design) and for
    irregular time stamps. Metadata: ``source``, ``format`` ``"repoimu-csv"``, ``dataset``
    ``"repoimu"``, ``kit``, ``test``, ``trial``, ``segment`` (pendulum), counts of invalid reference rows, and the
    handled ``quirks``.
    """
    path = Path(path)
    if on_duplicate not in ("drop", "raise"):
        raise ValidationError(f"on_duplicate must be 'drop' or 'raise', got {on_duplicate!r}")
    raw = read_bytes(path)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise FileFormatError(path, f"not UTF-8/ASCII text (byte {exc.start})", line=line) from None
    if "\0" in text:
        line = text[: text.index("\0")].count("\n") + 1
        raise FileFormatError(path, "NUL byte in a text file", line=line)
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()  # blank lines at the end of the file
    _check_header(path, lines)
    data, comma_lines = _parse_rows(path, lines[2:])
    if data.shape[0] == 0:
        raise FileFormatError(path, "no data rows after the 2 header lines", line=3)
    # the Vicon quaternion's invalid rows (NaN among them) become NaN below; the IMU columns have no missing samples
    for j, unit in ((1, "1"), (2, "1"), (3, "1"), (4, "1"), (5, "m/s^2"), (6, "m/s^2"), (7, "m/s^2"),
                    (8, "rad/s"), (9, "rad/s"), (10, "rad/s"), (11, "a.u."), (12, "a.u."), (13, "a.u.")):
        check_samples(path, COLUMNS[j], data[:, j], unit, missing=j < 5, first_line=3)

    quirks = Quirks(path)
    meta: dict[str, Any] = {"source": str(path), "format": "repoimu-csv", "dataset": "repoimu"}
    meta.update(parse_repoimu_name(path))
    meta["header_variant"] = "trailing ';'" if lines[0].endswith(";") else "Time/s, no trailing ';'"
    if b"\r\n" in raw:
        meta["line_ends"] = "CRLF"
    if comma_lines:
        quirks.note(f"decimal comma read as a decimal point on line(s) "
                    f"{', '.join(map(str, comma_lines[:10]))}{' ...' if len(comma_lines) > 10 else ''}")
        meta["decimal_comma_lines"] = comma_lines

    dup = drop_repeated_times(quirks, data[:, 0], first_line=3, what="row", refuse=on_duplicate == "raise",
                              rows=data)
    if dup.size:
        meta["duplicate_time_rows"] = [int(i) + 3 for i in dup]
        meta["duplicate_time_identical"] = int(sum(np.array_equal(data[i], data[i - 1], equal_nan=True)
                                                   for i in dup))
        data = np.delete(data, dup, axis=0)
    time = data[:, 0]
    meta["samples_in_file"] = int(time.size + dup.size)

    quat = data[:, 1:5].copy()
    norm = np.linalg.norm(quat, axis=1)
    zero = np.all(quat == 0.0, axis=1)
    nonunit = ~zero & ~(np.abs(norm - 1.0) <= QUAT_NORM_TOL)  # NaN norms count as invalid as well
    bad_ref = zero | nonunit
    good = ~bad_ref
    quat[good] /= norm[good, None]
    quat[bad_ref] = np.nan
    meta["reference_zero_rows"] = int(zero.sum())
    meta["reference_nonunit_rows"] = int(nonunit.sum())
    meta["reference_valid_rows"] = int(good.sum())
    if zero.all():
        quirks.note("no reference: the Vicon quaternion is all zeros (opt.quat is NaN)")
    elif bad_ref.any():
        finite = norm[nonunit][np.isfinite(norm[nonunit])]
        lowest = f", norm down to {float(finite.min()):.3g}" if finite.size else ""
        quirks.note(f"{int(bad_ref.sum())} of {bad_ref.size} reference quaternion row(s) are zero or not of unit "
                    f"norm; set to NaN in opt.quat ({int(zero.sum())} all zeros, {int(nonunit.sum())} with "
                    f"|norm - 1| > {QUAT_NORM_TOL}{lowest})")

    chans = {
        "imu.acc": Channel(data[:, 5:8], "m/s^2", "sensor", kind="acc"),
        "imu.gyr": Channel(data[:, 8:11], "rad/s", "sensor", kind="gyr"),
        "imu.mag": Channel(data[:, 11:14], "a.u.", "sensor", kind="mag"),
        "opt.quat": Channel(quat, "1", "world", kind="quat"),
    }
    rate: float | None = None
    if meta.get("kit") == "Pendulum":
        pass  # the pendulum files are irregular by design; never claim a rate even for a regular excerpt
    elif time.size > 1:
        err = float(np.max(np.abs(time - (time[0] + np.arange(time.size) / TSTICK_RATE_HZ))))
        if err <= 1e-6:
            rate = TSTICK_RATE_HZ
        elif meta.get("kit") == "TStick":
            quirks.note(f"T-stick time stamps are not regular at {TSTICK_RATE_HZ:g} Hz (off by up to {err:.3g} s); "
                        "read as irregular (rate=None)")
    elif meta.get("kit") == "TStick":
        rate = TSTICK_RATE_HZ
    meta["quirks"] = quirks.as_metadata()
    try:
        return SensorStream(time, chans, rate=rate, metadata=meta)
    except ValidationError as exc:  # pragma: no cover - the checks above should catch everything
        raise FileFormatError(path, str(exc)) from None
