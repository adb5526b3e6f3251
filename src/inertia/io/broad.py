"""Reader for BROAD trials (Laidig et al. 2021, "BROAD - A Benchmark for Robust Inertial Orientation Estimation").

Each ``data_mat/NN_name.mat`` (MATLAB 5) holds one trial of one IMU (myon aktos-t) inside an optical motion-capture
volume, all sampled at ``sampling_rate`` (285.714 Hz):

=============  ============================  ==================================================================
field          shape                          channel of the returned stream
=============  ============================  ==================================================================
imu_gyr        (n, 3) rad/s                   ``imu.gyr`` (kind gyr, frame sensor)
imu_acc        (n, 3) m/s^2                   ``imu.acc`` (kind acc, frame sensor)
imu_mag        (n, 3) uT                      ``imu.mag`` (kind mag, frame sensor)
opt_quat       (n, 4) [w, x, y, z]            ``opt.quat`` (kind quat, frame ENU; sensor-to-ENU; NaN = untracked)
opt_pos        (n, 3) m                       ``opt.pos`` (kind pos, frame ENU)
movement       (n, 1) 0/1                     ``trial.movement`` (kind mask: samples that count for the errors)
sampling_rate  (1, 1) Hz                      ``rate``
info           text                           ``metadata["info"]``
=============  ============================  ==================================================================

The optical reference is already synchronised with the IMU and aligned to an ENU earth frame by the dataset
authors; nothing is estimated here. ``metadata`` holds ``trial`` (the number), ``name``, ``group``
("undisturbed"/"disturbed", from the file name) and, when ``trials.json`` lies beside the file, its ``description``
and ``groups``.
"""

from __future__ import annotations

import json
import re
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from inertia.core.errors import FileFormatError
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_rate, check_samples, note_missing
from inertia.io._mat import MatFile, is_mat5
from inertia.io._quirks import Quirks

__all__ = ["BROAD_RATE_HZ", "can_read", "read_broad_trial"]

BROAD_RATE_HZ = 2000.0 / 7.0
"""BROAD's sampling rate, 285.714... Hz (as stored in every file's ``sampling_rate``)."""

_NAME_RE = re.compile(r"^(\d{2})_(undisturbed|disturbed)_.+\.mat$", re.IGNORECASE)


def can_read(path: Path) -> bool:
    """Cheap sniff: a ``NN_(un)disturbed_*.mat`` name and a MATLAB 5 header. Never raises."""
    try:
        path = Path(path)
        return bool(_NAME_RE.match(path.name)) and is_mat5(path)
    except Exception:  # a sniff never raises
        return False


def _trial_info(path: Path, name: str) -> dict[str, Any]:
    tj = path.parent / "trials.json"
    if not tj.is_file():
        return {}
    try:
        info = json.loads(tj.read_text(encoding="utf-8"))["trials"][name]
        return {"description": str(info.get("description", "")), "groups": list(info.get("groups", []))}
    except Exception:
        return {}


def read_broad_trial(path: str | PathLike[str]) -> SensorStream:
    """Read one BROAD trial ``.mat`` file into a :class:`SensorStream` at 285.714 Hz (see the module docstring).

    Raises :class:`FileFormatError` for a missing or misshapen variable, a non-numeric field, a non-positive
    sampling rate, and (naming the field and the sample) inf anywhere, NaN in an IMU field or a value beyond what
    its unit can physically be (:mod:`inertia.io._checks`). NaN in the optical reference (untracked) stays NaN,
    counted in an :class:`InertiaWarning` and ``metadata["quirks"]``; rows of ``opt_quat`` that are not unit norm
    (beyond 1e-3) are set to NaN with an :class:`InertiaWarning` and counted in ``metadata["quirks"]``.
    """
    path = Path(path)
    mat = MatFile.load(path, squeeze_me=False)  # keep MATLAB's 2-D shapes: (n, 3), (n, 1), (1, 1)
    # every field has the n rows of imu_gyr (MatFile binds "n" at the first field and checks the others)
    gyr = mat.array("imu_gyr", ("n", 3))
    n = gyr.shape[0]
    if n == 0:
        raise FileFormatError(path, "imu_gyr has no samples", field="imu_gyr")
    acc = mat.array("imu_acc", ("n", 3))
    mag = mat.array("imu_mag", ("n", 3))
    quat = mat.array("opt_quat", ("n", 4))
    pos = mat.array("opt_pos", ("n", 3))
    movement = mat.array("movement", ("n", 1))[:, 0]
    rate = check_rate(path, "sampling_rate", mat.scalar("sampling_rate", positive=True))
    if not np.all(np.isin(movement[np.isfinite(movement)], (0.0, 1.0))) or not np.all(np.isfinite(movement)):
        raise FileFormatError(path, "expected only 0/1 values", field="movement")

    quirks = Quirks(path)
    # NaN marks an untracked sample of the optical reference only; the IMU fields have none
    nan_counts = {name: check_samples(path, name, values, unit, missing=name.startswith("opt_"))
                  for name, values, unit in (("imu_gyr", gyr, "rad/s"), ("imu_acc", acc, "m/s^2"),
                                             ("imu_mag", mag, "uT"), ("opt_quat", quat, "1"), ("opt_pos", pos, "m"))}
    note_missing(quirks, nan_counts)
    with np.errstate(over="ignore", invalid="ignore"):  # absurd values (a corrupt file) overflow to inf
        norm = np.linalg.norm(quat, axis=1)
    bad = np.all(np.isfinite(quat), axis=1) & ~(np.abs(norm - 1.0) <= 1e-3)  # NaN rows stay as they are
    if bad.any():
        quat = quat.copy()
        quat[bad] = np.nan
        quirks.note(f"{int(bad.sum())} opt_quat rows not unit norm set to NaN")

    try:
        info_text = mat.string("info") if mat.has("info") else ""
    except FileFormatError:  # a non-text info is not needed for the stream
        info_text = ""
    stem = path.stem
    m = _NAME_RE.match(path.name)
    meta: dict[str, Any] = {
        "source": str(path),
        "format": "broad-mat",
        "dataset": "broad",
        "name": stem,
        "trial": int(m.group(1)) if m else None,
        "group": m.group(2).lower() if m else None,
        "info": info_text,
        "reference_nan_samples": int((~np.all(np.isfinite(quat), axis=1)).sum()),
        "quirks": quirks.as_metadata(),
    }
    meta.update(_trial_info(path, stem))
    channels = {
        "imu.gyr": Channel(gyr, "rad/s", frame="sensor", kind="gyr"),
        "imu.acc": Channel(acc, "m/s^2", frame="sensor", kind="acc"),
        "imu.mag": Channel(mag, "uT", frame="sensor", kind="mag"),
        "opt.quat": Channel(quat, "1", frame="ENU", kind="quat"),
        "opt.pos": Channel(pos, "m", frame="ENU", kind="pos"),
        "trial.movement": Channel(movement.astype(bool), "1", frame="none", kind="mask"),
    }
    return SensorStream.regular(rate, channels, metadata=meta)
