"""A user's recording for the reconstruction: per-sensor orientations, ranges and pressures in one
:class:`~inertia.core.stream.SensorStream` file (``.npz`` or ``.parquet``, :meth:`SensorStream.save`).

Format (the channels :func:`inertia.sensors.virtual_imu` writes with ``truth=True`` and ``uwb_pairs``, so a
simulated or a real recording reads the same way; issue 21 writes it from estimated orientations):

================================  ======  =====  ==========================================================
channel                           kind    unit   content
================================  ======  =====  ==========================================================
``<sensor>.quat``                 quat    1      orientation of the sensor's *segment*, segment-to-world
                                                 ``[w, x, y, z]`` (after sensor-to-segment calibration),
                                                 world Z up; required for every sensor, the pelvis included
``<a>-<b>.range`` (or ``<b>-<a>``)  range   m      distance between sensors ``a`` and ``b`` (eq. 5.18); needed
                                                 for every pair when relative ranges are used
``<sensor>.baro``                 baro    Pa     static pressure; heights above the pelvis sensor (eq. 5.20)
                                                 are ``isa_altitude(p_j) - isa_altitude(p_pelvis)``
================================  ======  =====  ==========================================================

Sensor names are :data:`inertia.reconstruct.features.SENSORS`. NaN samples are refused (the reconstruction needs
every feature at every frame): cut or fill the recording first and say how.
"""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path

import numpy as np

from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.reconstruct.features import SENSORS, Features, check_sensors, sensor_pairs
from inertia.sensors import isa_altitude, isa_pressure

__all__ = ["features_from_stream", "features_to_stream", "read_recording", "write_recording"]


def features_from_stream(stream: SensorStream, sensors: Sequence[str] | str | None = None, *,
                         path: str | PathLike[str] | None = None) -> Features:
    """The :class:`Features` of a recording stream (see the module docstring). ``sensors`` default: those of the
    five with a ``.quat`` channel. Ranges / heights are None when any of their channels is missing."""
    have = [s for s in SENSORS if f"{s}.quat" in stream]
    sub = check_sensors(sensors if sensors is not None else have)
    where = Path(path) if path is not None else None

    def bad(reason: str, field: str) -> FileFormatError | ValidationError:
        return FileFormatError(where, reason, field=field) if where else ValidationError(f"{field}: {reason}")

    quats = []
    for s in sub:
        name = f"{s}.quat"
        if name not in stream:
            raise bad(f"no channel {name!r} (channels: {', '.join(stream.channel_names)})", name)
        q = np.asarray(stream[name], dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != 4 or not np.isfinite(q).all():
            raise bad("must be finite [w, x, y, z] quaternions, one per sample", name)
        quats.append(q / np.linalg.norm(q, axis=1, keepdims=True))
    ranges = []
    for a, b in sensor_pairs(sub):
        name = next((n for n in (f"{a}-{b}.range", f"{b}-{a}.range") if n in stream), None)
        if name is None:
            ranges = None
            break
        r = np.asarray(stream[name], dtype=np.float64).reshape(-1)
        if not np.isfinite(r).all():
            raise bad("ranges must be finite metres", name)
        ranges.append(r)
    heights = None
    if all(f"{s}.baro" in stream for s in sub):
        alt = []
        for s in sub:
            p = np.asarray(stream[f"{s}.baro"], dtype=np.float64).reshape(-1)
            if not (np.isfinite(p).all() and (p > 0).all()):
                raise bad("pressures must be finite and positive Pa", f"{s}.baro")
            alt.append(isa_altitude(p))
        heights = np.stack([a - alt[0] for a in alt[1:]], axis=1)
    return Features(sub, np.stack(quats, axis=1), None if ranges is None else np.stack(ranges, axis=1), heights)


def features_to_stream(features: Features, rate: float, *, altitude_m: float = 0.0) -> SensorStream:
    """A recording stream of ``features`` at ``rate`` Hz; heights become ISA pressures with the pelvis sensor at
    ``altitude_m``."""
    t = np.arange(features.n_frames) / float(rate)
    chans = {f"{s}.quat": Channel(features.orientations[:, b], "1", frame="world", kind="quat")
             for b, s in enumerate(features.sensors)}
    if features.ranges is not None:
        for i, (a, b) in enumerate(sensor_pairs(features.sensors)):
            chans[f"{a}-{b}.range"] = Channel(features.ranges[:, i], "m", "none", kind="range")
    if features.heights is not None:
        base = np.full(features.n_frames, float(altitude_m))
        chans[f"{features.sensors[0]}.baro"] = Channel(isa_pressure(base), "Pa", "none", kind="baro")
        for b, s in enumerate(features.sensors[1:]):
            chans[f"{s}.baro"] = Channel(isa_pressure(base + features.heights[:, b]), "Pa", "none", kind="baro")
    return SensorStream(t, chans, rate=float(rate), metadata={"format": "inertia.reconstruct.recording"})


def read_recording(path: str | PathLike[str], sensors: Sequence[str] | str | None = None
                   ) -> tuple[Features, SensorStream]:
    """Read a recording file (``.npz``/``.parquet`` stream) into features; returns them and the stream."""
    stream = SensorStream.load(path)
    return features_from_stream(stream, sensors, path=path), stream


def write_recording(features: Features, path: str | PathLike[str], rate: float) -> Path:
    """Write ``features`` as a recording file (atomic, through :meth:`SensorStream.save`)."""
    return features_to_stream(features, rate).save(path)
