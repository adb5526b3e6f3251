"""Bringing an optical reference into the estimate's world: the one place where RepoIMU-like references are converted.

A reference such as RepoIMU's Vicon quaternion is sensor-to-"Vicon world", and that world is not the project's
(Z up, ENU when a heading reference exists): in RepoIMU it is the marker frame at the first sample (the quaternion
is identity there), so its Z axis is the stick's initial z axis (1.2-1.8 deg from vertical on the T-stick files)
and its heading is arbitrary. The marker frame may also differ from the IMU's axes by a fixed rotation. Two fixed,
method-independent corrections, applied alike to every method and trial (never chosen per method):

1. ``marker_to_imu`` (optional): the fixed IMU/marker-frame rotation fitted from angular velocities
   (:func:`inertia.orientation.calibration.imu_to_marker_rotation`, thesis ch. 4.2.3): ``q_imu = q_ref ⊗ X⁻¹``.
2. **levelling**: the IMU's accelerometer during a rest window at the start (``window_s``, checked still) gives
   the up direction in the reference world; the smallest rotation taking it onto +Z is applied on the left
   (``q = L ⊗ q_ref``). Heading is left as it is (still arbitrary).

:func:`align_heading_once` then (optionally) removes the constant heading offset between an estimate's world and
the reference's, measured once over the first seconds; the same window for every method and trial.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.units import STANDARD_GRAVITY

__all__ = ["AlignedReference", "HeadingAlignment", "align_heading_once", "align_reference", "fit_marker_to_imu"]


@dataclass
class AlignedReference(ResultMixin):
    """A reference converted to a levelled Z-up world.

    ``quat``: ``(n, 4)`` sensor(IMU)-to-levelled-world ``[w, x, y, z]`` (NaN where the input was NaN);
    ``level_quat``: the levelling rotation ``L`` (reference world -> levelled world); ``world_tilt_deg``: angle
    between the reference world's +Z and the measured up direction; ``marker_to_imu``: the rotation ``X`` used
    (identity if none), ``marker_to_imu_deg`` its angle and ``marker_fit_residual`` (rad/s RMS, ``None`` if not
    fitted); ``rest_samples``: samples of the rest window used; ``rest_max_gyr``: largest ``|gyr|`` there (rad/s).
    """

    quat: NDArray[np.float64]
    level_quat: list[float]
    world_tilt_deg: float
    marker_to_imu: list[float]
    marker_to_imu_deg: float
    marker_fit_residual: float | None
    rest_samples: int
    rest_max_gyr: float

    def summary(self) -> dict[str, Any]:
        d = asdict(self)
        del d["quat"]
        return d


def align_reference(
    q_ref: ArrayLike,
    acc: ArrayLike,
    gyr: ArrayLike,
    time: ArrayLike,
    *,
    window_s: float = 1.0,
    marker_to_imu: ArrayLike | str | None = None,
    max_rest_gyr: float = 0.1,
    max_rest_acc_dev: float = 0.5,
) -> AlignedReference:
    """Level a reference orientation series (and optionally rotate it from the marker to the IMU frame).

    Parameters
    ----------
    q_ref : ``(n, 4)`` sensor(marker)-to-reference-world quaternions, NaN rows allowed (left NaN).
    acc, gyr : ``(n, 3)`` the IMU's accelerometer (m/s^2) and gyroscope (rad/s), sensor frame, same samples.
    time : ``(n,)`` s.
    window_s : length of the rest window at the start (s from ``time[0]``) that gives the up direction.
    marker_to_imu : ``None`` (marker frame = IMU frame), a quaternion ``X`` (``ω_imu = R(X) ω_marker``), or
        ``"fit"`` to fit it on this recording with
        :func:`~inertia.orientation.calibration.imu_to_marker_rotation`.
    max_rest_gyr, max_rest_acc_dev : the window must be still: ``|gyr| <= max_rest_gyr`` rad/s and
        ``| |acc| - g | <= max_rest_acc_dev`` m/s^2 on every sample, else :class:`ValidationError`.
    """
    from inertia.orientation.calibration import imu_to_marker_rotation

    q = np.asarray(q_ref, dtype=np.float64)
    a = np.asarray(acc, dtype=np.float64)
    g = np.asarray(gyr, dtype=np.float64)
    t = np.asarray(time, dtype=np.float64)
    n = q.shape[0]
    if q.shape != (n, 4) or a.shape != (n, 3) or g.shape != (n, 3) or t.shape != (n,):
        raise ValidationError(f"need q_ref (n, 4), acc and gyr (n, 3), time (n,); got {q.shape}, {a.shape}, "
                              f"{g.shape}, {t.shape}")
    ok = np.all(np.isfinite(q), axis=1)
    residual: float | None = None
    if isinstance(marker_to_imu, str):
        if marker_to_imu != "fit":
            raise ValidationError(f"marker_to_imu must be None, a quaternion or 'fit', got {marker_to_imu!r}")
        fit = imu_to_marker_rotation(g[ok], q[ok], t[ok])
        x = np.asarray(fit.quat, dtype=np.float64)
        residual = float(fit.residual)
    elif marker_to_imu is None:
        x = rotations.identity()
    else:
        x = rotations.normalize(np.asarray(marker_to_imu, dtype=np.float64))
    q_imu = rotations.multiply(q, rotations.inverse(x))
    win = (t - t[0] <= window_s) & ok & np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(g), axis=1)
    if win.sum() < 3:
        raise ValidationError(f"only {int(win.sum())} valid samples in the first {window_s} s; cannot level")
    gmax = float(np.linalg.norm(g[win], axis=1).max())
    adev = float(np.abs(np.linalg.norm(a[win], axis=1) - STANDARD_GRAVITY).max())
    if gmax > max_rest_gyr or adev > max_rest_acc_dev:
        raise ValidationError(f"the first {window_s} s are not at rest (max |gyr| {gmax:.3g} rad/s, max | |acc| - g | "
                              f"{adev:.3g} m/s^2); cannot level the reference")
    up = rotations.rotate(q_imu[win], a[win] / np.linalg.norm(a[win], axis=1, keepdims=True)).mean(axis=0)
    up /= np.linalg.norm(up)
    lev = rotations.from_two_vectors(up, [0.0, 0.0, 1.0])
    out = rotations.multiply(lev, q_imu)
    out[~ok] = np.nan
    return AlignedReference(
        quat=out, level_quat=lev.tolist(), world_tilt_deg=float(np.rad2deg(np.arccos(np.clip(up[2], -1, 1)))),
        marker_to_imu=x.tolist(), marker_to_imu_deg=float(np.rad2deg(rotations.angle_between(rotations.identity(), x))),
        marker_fit_residual=residual, rest_samples=int(win.sum()), rest_max_gyr=gmax,
    )


def fit_marker_to_imu(
    recordings: list[tuple[ArrayLike, ArrayLike, ArrayLike]], *, min_rate: float = 0.2, max_gyr: float | None = None,
) -> Any:
    """One fixed marker-to-IMU rotation ``X`` (``ω_imu ≈ R(X) ω_marker``) fitted over several recordings pooled.

    ``recordings``: ``(gyr (n, 3) rad/s, q_marker (n, 4) marker-to-world, time (n,) s)`` each; samples where a
    norm is below ``min_rate`` rad/s, where a value is NaN, or (``max_gyr``) where an axis of the gyroscope or of the
    marker's angular velocity reaches ``max_gyr`` rad/s (saturation, reference jumps) are left out. Returns an
    :class:`~inertia.orientation.calibration.AxisFit` (quaternion, RMS residual in rad/s, samples used).
    """
    from inertia.orientation.calibration import AxisFit, kabsch

    a_all, b_all = [], []
    for gyr, qm, t in recordings:
        g = np.asarray(gyr, dtype=np.float64)
        q = np.asarray(qm, dtype=np.float64)
        ok_q = np.all(np.isfinite(q), axis=1)
        w = np.full_like(g, np.nan)
        if ok_q.sum() >= 2:
            w[ok_q] = rotations.angular_velocity(q[ok_q], np.asarray(t, dtype=np.float64)[ok_q])
        ok = np.all(np.isfinite(g), axis=1) & np.all(np.isfinite(w), axis=1)
        ok &= (np.linalg.norm(np.nan_to_num(g), axis=1) > min_rate) & (np.linalg.norm(np.nan_to_num(w), axis=1)
                                                                        > min_rate)
        if max_gyr is not None:  # saturated gyroscope, or a reference turning faster than the gyroscope can show
            ok &= np.all(np.abs(np.nan_to_num(g)) < max_gyr, axis=1) & np.all(np.abs(np.nan_to_num(w)) < max_gyr,
                                                                             axis=1)
        a_all.append(w[ok])
        b_all.append(g[ok])
    a = np.concatenate(a_all) if a_all else np.empty((0, 3))
    b = np.concatenate(b_all) if b_all else np.empty((0, 3))
    if a.shape[0] < 10:
        raise ValidationError(f"only {a.shape[0]} usable samples rotate faster than {min_rate} rad/s")
    r, res = kabsch(a, b)
    return AxisFit(rotations.from_matrix(r).tolist(), res, int(a.shape[0]))


@dataclass
class HeadingAlignment(ResultMixin):
    """``quat``: the estimate rotated about world Z by ``-offset_deg`` (``Rz(-δ) ⊗ q_est``); ``offset_deg``: the
    heading of ``q_est ⊗ q_ref⁻¹`` (circular mean over ``samples`` samples of the first ``window_s`` s)."""

    quat: NDArray[np.float64]
    offset_deg: float
    samples: int
    window_s: float


def align_heading_once(q_est: ArrayLike, q_ref: ArrayLike, time: ArrayLike, *, window_s: float = 1.0
                       ) -> HeadingAlignment:
    """Remove the constant heading offset between an estimate's world and the reference's, measured once.

    ``q_est``, ``q_ref``: ``(n, 4)`` sensor-to-world, both Z up; ``time`` ``(n,)`` s. The offset ``δ`` is the
    circular mean of ``2 atan2(z, w)`` of ``q_est ⊗ q_ref⁻¹`` (BROAD's heading error with its sign) over the
    samples with both finite in ``time - time[0] <= window_s``; the whole estimate is then rotated by ``Rz(-δ)``.
    Nothing else is fitted, so drift and later heading errors stay in the error.
    """
    qe = np.asarray(q_est, dtype=np.float64)
    qr = np.asarray(q_ref, dtype=np.float64)
    t = np.asarray(time, dtype=np.float64)
    if qe.shape != qr.shape or qe.ndim != 2 or qe.shape[1] != 4 or t.shape != (qe.shape[0],):
        raise ValidationError(f"need q_est, q_ref (n, 4) and time (n,); got {qe.shape}, {qr.shape}, {t.shape}")
    e = rotations.multiply(qe, rotations.inverse(qr))
    psi = 2.0 * np.arctan2(e[:, 3], e[:, 0])
    win = (t - t[0] <= window_s) & np.isfinite(psi)
    if not win.any():
        raise ValidationError(f"no sample with both orientations finite in the first {window_s} s")
    d = float(np.angle(np.mean(np.exp(1j * psi[win]))))
    return HeadingAlignment(rotations.multiply(rotations.from_axis_angle([0.0, 0.0, 1.0], -d), qe),
                            float(np.rad2deg(d)), int(win.sum()), float(window_s))
