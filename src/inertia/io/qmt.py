"""Reader for qmt's full-body example (``full_body_example_data.mat``, github dlaidig/qmt, MIT).

A MATLAB 5 file with a time vector ``t`` (s, 100 Hz; 40.00 ... 139.99 s in the published file) and one struct per
body-worn IMU (16 segments), each with

- ``acc`` ``(n, 3)``: specific force, m/s^2, sensor frame;
- ``gyr`` ``(n, 3)``: angular velocity, rad/s, sensor frame;
- ``quat`` ``(n, 4)``: an orientation output ``[w, x, y, z]`` to a Z-up world (headings of different segments not
  necessarily aligned) of a frame rigidly attached to the sensor, but **not the frame of acc/gyr**: fitting
  ``gyr`` against the angular velocity of ``quat``
  (:func:`inertia.orientation.calibration.imu_to_marker_rotation`) gives a fixed rotation ``X`` of 89-162 deg per
  segment, and only ``quat ⊗ X⁻¹`` maps the accelerometer at rest onto world +Z (within 0.3-2.8 deg; with ``quat``
  as it is, 68-119 deg off). Measured on the published file; ``tests/test_frames.py`` checks it. Do not rotate
  ``acc``/``gyr`` by ``quat`` directly.

No magnetometer. :func:`read_qmt_fullbody` returns one :class:`SensorStream` at 100 Hz with channels
``"<segment>.acc"``, ``"<segment>.gyr"`` and ``"<segment>.quat"`` for the segments of :data:`SEGMENTS` (qmt's names,
kept as they are: ``upper_leg_left`` is the thesis's ``thigh_left``, ``lower_leg_left`` its ``shank_left``).
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_channels
from inertia.io._mat import MatFile, mat_variables

__all__ = ["RATE_HZ", "SEGMENTS", "can_read", "read_qmt_fullbody"]

RATE_HZ = 100.0
"""Sampling rate of the example (qmt's tests/conftest.py uses rate=100; the file's ``t`` has dt = 0.01 s)."""

SEGMENTS = (
    "hip", "lower_back", "upper_back", "head",
    "upper_arm_left", "forearm_left", "hand_left", "upper_arm_right", "forearm_right", "hand_right",
    "upper_leg_left", "lower_leg_left", "foot_left", "upper_leg_right", "lower_leg_right", "foot_right",
)
"""The 16 segment structs of the file, in channel order."""


def can_read(path: Path) -> bool:
    """True for a MATLAB 5 file holding ``t`` and the 16 qmt segment structs (a cheap header scan; never raises)."""
    try:
        path = Path(path)
        if path.suffix.lower() != ".mat":
            return False
        names = mat_variables(path)
        return "t" in names and all(s in names for s in SEGMENTS)
    except Exception:
        return False


def read_qmt_fullbody(path: str | PathLike[str]) -> SensorStream:
    """Read qmt's full-body example into one 100 Hz stream (see the module docstring for units and frames).

    Raises :class:`FileFormatError` naming the variable/field (``"hip.acc"``) when a segment or field is missing,
    has the wrong shape, or holds inf, NaN or a value beyond what its unit can physically be (naming the sample),
    or when ``t`` is not regular at 100 Hz.
    """
    path = Path(path)
    mat = MatFile.load(path)
    t = mat.array("t", ("n",), finite=True)
    chans: dict[str, Channel] = {}
    for seg in SEGMENTS:
        acc = mat.array(f"{seg}.acc", ("n", 3))
        gyr = mat.array(f"{seg}.gyr", ("n", 3))
        quat = mat.array(f"{seg}.quat", ("n", 4))
        chans[f"{seg}.acc"] = Channel(acc, "m/s^2", "sensor", kind="acc")
        chans[f"{seg}.gyr"] = Channel(gyr, "rad/s", "sensor", kind="gyr")
        chans[f"{seg}.quat"] = Channel(quat, "1", "world", kind="quat")
    if t.size > 1:
        dt = np.diff(t)
        if np.any(dt <= 0):
            bad = int(np.flatnonzero(dt <= 0)[0])
            raise FileFormatError(path, f"time must increase strictly; sample {bad + 2} is {float(t[bad + 1])!r} s "
                                        f"after {float(t[bad])!r} s", field="t")
    check_channels(path, chans)  # no missing samples in this format: NaN and inf are refused
    extra = sorted(set(mat.variables) - set(SEGMENTS) - {"t"})
    meta = {"source": str(path), "format": "qmt-fullbody-mat", "dataset": "qmt-fullbody",
            "segments": list(SEGMENTS), "mat_header": mat.header}
    if extra:
        meta["ignored_variables"] = extra
    try:
        return SensorStream(t, chans, rate=RATE_HZ, metadata=meta)
    except ValidationError as exc:
        raise FileFormatError(path, f"{exc} (the qmt example is sampled at {RATE_HZ:g} Hz)", field="t") from None
