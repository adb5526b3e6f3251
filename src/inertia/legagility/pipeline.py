"""Thigh IMU -> θ(t), ω(t) for the leg-agility task (thesis ch. 4.3.1), with a sensor-to-segment alignment that
assumes nothing about the sensor's axes.

Seated, the femur is horizontal, so the seated rest alone cannot tell the femur axis from the other horizontal
axis. The alignment therefore takes (1) **gravity from the rest**: the mean accelerometer direction ``g`` over the
still run at the start of the recording (a recording that starts mid-movement uses its longest still run, and
says so), and (2) **the rotation axis from the first repetitions**: the principal axis ``a`` of the gyroscope (first
right-singular vector of the moving samples of the first half of the movement), projected orthogonal to ``g``:
hip flexion turns the thigh about the lateral axis. The femur axis is ``f = a × g`` (horizontal, perpendicular
to the lateral axis), signed so that θ grows as the knee rises (the task's first motion is a lift), and ω is the
gyroscope component about ``a``, signed so that it is θ's rate. No axis, sign or left/right mirroring is assumed.

θ is the thesis's inclination: ``angle(f, vertical) - 90°`` (0 seated), from
:func:`inertia.orientation.segment.thigh_inclination` on the orientation of
:func:`inertia.orientation.estimate_orientation` (VQF by default, Madgwick as in the thesis); ω is
:func:`inertia.orientation.segment.angular_velocity_about`. Before the orientation, the gyroscope bias measured on
the seated rest is removed (a consumer gyroscope's turn-on bias is 0.5-5 °/s).

Bad input, reported in :attr:`LegKinematics.issues` and never silently analysed: a gyroscope whose peak exceeds
30 rad/s (1700 °/s, beyond a thigh's motion and a consumer part's full scale) is taken as deg/s labelled rad/s and
converted; no still run at the start (mid-movement start); no movement (the 95th percentile of ``|gyr|`` below
0.08 rad/s (4.6 °/s): the sensor is not on a moving thigh).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.masks import runs
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, SensorStream
from inertia.orientation import estimate_orientation
from inertia.orientation.segment import angular_velocity_about, thigh_inclination
from inertia.sensors.stillness import detect_still

__all__ = ["LegKinematics", "leg_kinematics", "sensors_of"]

DEG_S_AS_RAD_S = 30.0
"""rad/s: a thigh gyroscope peak above this is taken as deg/s labelled rad/s."""
NO_MOVEMENT = 0.08
"""rad/s: a 95th percentile of ``|gyr|`` below this means the sensor is not on a moving thigh."""


@dataclass
class LegKinematics(ResultMixin):
    """θ (rad) and ω (rad/s) of one thigh on ``time`` (s from the first sample), the alignment found (sensor-frame
    unit vectors ``femur_axis``, ``omega_axis``, ``gravity``; ``gyr_bias`` rad/s; the rest used) and the issues."""

    sensor: str
    time: NDArray[np.float64]
    theta: NDArray[np.float64]
    omega: NDArray[np.float64]
    rate: float
    alignment: dict[str, Any] = field(default_factory=dict)
    issues: list[str] = field(default_factory=list)
    moving: bool = True


def sensors_of(stream: SensorStream) -> list[str]:
    """Sensors of ``stream`` with both ``.acc`` and ``.gyr``."""
    names = stream.channel_names
    return sorted({n.rsplit(".", 1)[0] for n in names if n.endswith(".gyr") and n[:-4] + ".acc" in names})


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


def _rest(gyr: NDArray[np.float64], acc: NDArray[np.float64], rate: float, issues: list[str]) -> tuple[int, int]:
    still = detect_still(gyr - np.nanmedian(gyr, axis=0), acc, rate, window_s=0.5, gyr_threshold=0.15,
                         acc_threshold=0.3, gyr_norm_threshold=0.35)
    found = runs(still, min_length=max(2, int(0.5 * rate)))
    if found and found[0][0] <= int(0.3 * rate):
        return found[0]
    if found:
        best = max(found, key=lambda r: r[1] - r[0])
        issues.append(f"the recording starts mid-movement (no seated rest in its first 0.3 s): gravity and the gyro "
                      f"bias are taken from the still run at {best[0] / rate:.2f}-{best[1] / rate:.2f} s")
        return best
    issues.append("no still run of 0.5 s anywhere: gravity is taken as the median accelerometer direction and the "
                  "gyroscope bias is not removed")
    return (0, 0)


def leg_kinematics(stream: SensorStream, sensor: str | None = None, *, method: str = "vqf",
                   rotation_axis: NDArray[np.float64] | None = None) -> LegKinematics:
    """θ(t) and ω(t) of the thigh sensor ``sensor`` of a regular ``stream`` (``<sensor>.acc``, ``.gyr``).

    Parameters
    ----------
    stream : a regular stream (``rate`` set); acc and gyr in any convertible units (SI inside).
    sensor : the thigh sensor; default the only one with acc and gyr.
    method : ``"vqf"`` (default) or ``"madgwick"`` (the thesis's gradient-descent filter), 6D.
    rotation_axis : the hip-flexion axis in the sensor frame when known (skips the principal-axis step).

    Returns
    -------
    LegKinematics with θ in rad (0 seated, positive as the knee rises) and ω in rad/s about the lateral axis.
    """
    if stream.rate is None:
        raise ValidationError("leg_kinematics needs a regular stream (rate set): resample it first")
    found = sensors_of(stream)
    if sensor is None:
        if len(found) != 1:
            raise ValidationError(f"pick the thigh sensor: sensors with acc and gyr: {found}")
        sensor = found[0]
    elif sensor not in found:
        raise ValidationError(f"sensor {sensor!r} has no acc and gyr channels; sensors with both: {found}")
    rate = float(stream.rate)
    acc = np.asarray(stream.channel(f"{sensor}.acc").to_si().data, dtype=np.float64)
    gyr = np.array(stream.channel(f"{sensor}.gyr").to_si().data, dtype=np.float64)
    if acc.shape[0] < int(2 * rate):
        raise ValidationError(f"{sensor}: {acc.shape[0]} samples ({acc.shape[0] / rate:.1f} s): too short for a "
                              "leg-agility exercise (at least 2 s)")
    issues: list[str] = []
    peak = float(np.nanmax(np.linalg.norm(gyr, axis=1)))
    if peak > DEG_S_AS_RAD_S:
        gyr = np.deg2rad(gyr)
        issues.append(f"gyroscope peak {peak:.0f} rad/s is beyond a thigh's motion: taken as deg/s labelled rad/s "
                      "and converted")
    i0, i1 = _rest(gyr, acc, rate, issues)
    bias = np.nanmean(gyr[i0:i1], axis=0) if i1 > i0 else np.zeros(3)
    g = _unit(np.nanmean(acc[i0:i1], axis=0) if i1 > i0 else np.nanmedian(acc, axis=0))
    gyr_c = gyr - bias
    norm = np.linalg.norm(gyr_c, axis=1)
    p95 = float(np.nanpercentile(norm, 95))
    moving = p95 >= NO_MOVEMENT
    if not moving:
        issues.append(f"no movement: the 95th percentile of |gyr| is {np.rad2deg(p95):.1f} deg/s (< "
                      f"{np.rad2deg(NO_MOVEMENT):.0f}): the sensor is not on a moving thigh")
    if rotation_axis is not None:
        a = _unit(np.asarray(rotation_axis, dtype=np.float64))
    else:
        mov = np.flatnonzero(norm > 0.3 * max(p95, 1e-9))
        first = mov[: max(3, mov.size // 2)] if mov.size else np.arange(min(3, norm.size))
        _, _, vt = np.linalg.svd(gyr_c[first], full_matrices=False)
        a = vt[0]
    a = a - np.dot(a, g) * g
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(g, [1.0, 0.0, 0.0] if abs(g[0]) < 0.9 else [0.0, 1.0, 0.0])
        issues.append("the rotation axis is vertical: no hip flexion seen; an arbitrary horizontal axis is used")
    a = _unit(a)
    f = _unit(np.cross(a, g))
    clean = SensorStream(stream.time, {f"{sensor}.acc": Channel(acc, "m/s^2", "sensor", kind="acc"),
                                       f"{sensor}.gyr": Channel(gyr_c, "rad/s", "sensor", kind="gyr")}, rate=rate)
    q = np.asarray(estimate_orientation(clean, method, sensor=sensor, use_mag=False)[f"{sensor}.quat"])
    theta = thigh_inclination(q, f)
    big = np.abs(theta) >= np.nanpercentile(np.abs(theta), 95)
    if np.nanmean(theta[big]) < 0:
        f, theta = -f, -theta
    omega = angular_velocity_about(gyr_c, a)
    if np.nansum(omega * np.gradient(theta)) < 0:
        a, omega = -a, -omega
    align = {"femur_axis": f.tolist(), "omega_axis": a.tolist(), "gravity": g.tolist(), "gyr_bias": bias.tolist(),
             "rest_s": [i0 / rate, i1 / rate], "method": method,
             "how": "gravity from the seated rest; rotation axis = principal axis of the gyroscope over the first "
                    "repetitions; femur = rotation axis x gravity, signed so that theta rises with the knee"}
    t = np.asarray(stream.time, dtype=np.float64)
    return LegKinematics(sensor, t - t[0], theta, omega, rate, align, issues, moving)
