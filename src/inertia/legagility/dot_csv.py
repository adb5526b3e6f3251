"""Movella DOT CSV export of a thigh IMU, exactly as :mod:`inertia.io.movella_dot` (and ``open_recording``) reads it:
the app's preamble (``sep=,``, ``DeviceTag``, ``FirmwareVersion``, ``AppVersion``, ``SyncStatus``, ``OutputRate``,
``FilterProfile``, ``Measurement Mode``, ``StartTime``, the copyright line, an empty line), then
``PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z`` with ``Acc`` in m/s², ``Gyr`` in deg/s and
``SampleTimeFine`` in µs stepping 16667 (the device's 60 Hz), as in the qmt/imt recordings of the data home.
"""

from __future__ import annotations

import io
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from inertia.core.atomic import write_text
from inertia.core.errors import ValidationError

__all__ = ["STEP_US", "write_dot_csv"]

STEP_US = 16667


def write_dot_csv(path: str | PathLike[str], acc: ArrayLike, gyr: ArrayLike, *, device_tag: str = "thigh",
                  first_sample_time_us: int = 1_000_000_000, first_packet: int = 1,
                  start_time: str = "2026-01-01_10:00:00_000 CET") -> Path:
    """Write ``acc`` (m/s², ``(n, 3)``) and ``gyr`` (rad/s, ``(n, 3)``, written as deg/s) sampled every 16667 µs."""
    a = np.asarray(acc, dtype=np.float64)
    g = np.rad2deg(np.asarray(gyr, dtype=np.float64))
    if a.ndim != 2 or a.shape[1] != 3 or g.shape != a.shape or not np.all(np.isfinite(a)) or not np.all(
            np.isfinite(g)):
        raise ValidationError(f"acc and gyr must be finite (n, 3) arrays of one length, got {a.shape}, {g.shape}")
    n = a.shape[0]
    pc = (first_packet + np.arange(n)) % 2**16
    stf = (first_sample_time_us + STEP_US * np.arange(n, dtype=np.int64)) % 2**32
    buf = io.StringIO()
    buf.write(f"sep=,\nDeviceTag:,{device_tag}\nFirmwareVersion:,3.0.0\nAppVersion:,2023.6.0\nSyncStatus:,Synced\n"
              "OutputRate:,60Hz\nFilterProfile:,General\nMeasurement Mode:,Inertial data Mode - Rate Quantities\n"
              f"StartTime: ,{start_time}\n© Movella Technologies B. V. 2005-2024\n\n"
              "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n")
    rows = np.column_stack([a, g])
    for k in range(n):
        buf.write(f"{pc[k]},{stf[k]}," + ",".join(f"{x:.6f}" for x in rows[k]) + "\n")
    return write_text(path, buf.getvalue())
