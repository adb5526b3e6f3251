"""Fixed rotations: sensor-to-segment (static pose + optional functional movement) and IMU-to-marker frame (ch. 4.2.3).

Conventions: ``q_segment_to_sensor`` maps segment-frame vectors into the sensor frame, so a segment's orientation is
``q_segment_to_world = q_sensor_to_world ⊗ q_segment_to_sensor`` (:meth:`SensorToSegment.apply`).

- :class:`SensorToSegment` (sklearn-style): during a **static pose** a chosen segment axis is vertical (e.g. the
  femur axis while standing) and the mean accelerometer direction gives that axis in the sensor frame; a
  **functional movement** about a segment axis (e.g. hip flexion about the mediolateral axis) gives a second axis
  as the principal direction of the gyroscope samples (first right-singular vector). Without the functional
  movement the rotation about the vertical is undetermined and the smallest rotation is taken
  (``heading_determined_ = False``).
- :func:`imu_to_marker_rotation`: the fixed rotation between an IMU frame and an optical marker frame from
  angular velocities (the gyroscope vs the marker frame's differentiated orientation): a Wahba/Kabsch fit that needs
  no alignment of the two world frames; :func:`world_alignment` then gives the fixed rotation between the worlds.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation
from sklearn.base import BaseEstimator

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["AxisFit", "SensorToSegment", "imu_to_marker_rotation", "kabsch", "world_alignment"]

_AXES = {"x": 0, "y": 1, "z": 2}


def kabsch(a: ArrayLike, b: ArrayLike, weights: ArrayLike | None = None) -> tuple[NDArray[np.float64], float]:
    """Rotation ``R`` (3x3) minimising ``Σ w |R a_i - b_i|²`` for paired vectors ``a``, ``b`` (``(k, 3)``, not centred
    here), with the RMS residual. Rows with NaN are ignored; needs two non-parallel pairs."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    w = np.ones(a.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    ok = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1) & np.isfinite(w)
    a, b, w = a[ok], b[ok], w[ok]
    if a.shape[0] < 2:
        raise ValidationError("kabsch needs at least two finite vector pairs")
    # scipy's align_vectors is the weighted Kabsch solution (R b_frame -> a_frame: here R a ≈ b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "not uniquely defined" for parallel pairs, as documented
        rotation, _ = Rotation.align_vectors(b, a, weights=w)
    r = rotation.as_matrix()
    res = float(np.sqrt(np.average(np.sum((a @ r.T - b) ** 2, axis=1), weights=w)))
    return r, res


@dataclass
class AxisFit(ResultMixin):
    """A fixed rotation and how well the data fitted it (``residual``: RMS of the fit, in the data's unit)."""

    quat: list[float]
    residual: float
    samples: int


class SensorToSegment(BaseEstimator):
    """Sensor-to-segment calibration from a static pose and an optional functional movement.

    Parameters
    ----------
    vertical_axis : segment axis (``"x"``, ``"y"``, ``"z"``, optionally ``"-"``-prefixed) that points **up** during
        the static pose (e.g. ``"y"`` for a femur axis pointing towards the hip while standing).
    functional_axis : segment axis about which the functional movement turns (``"x"``/``"y"``/``"z"``); its sign
        is fixed by ``functional_sign_hint`` (a sensor-frame vector the axis should point along, optional).

    Attributes
    ----------
    q_segment_to_sensor_ : ``(4,)`` ``[w, x, y, z]``, the segment-to-sensor rotation.
    heading_determined_ : whether a functional movement fixed the heading about the vertical axis.
    static_spread_deg_ : RMS angle (deg) of the static accelerations about their mean direction.
    functional_planarity_ : second / first singular value of the functional gyroscope samples (fitted with one).

    Notes
    -----
    A scikit-learn estimator for its conventions (``get_params``/``set_params``/``clone``, parameters stored
    untouched and checked in :meth:`fit`, which returns ``self``, learned state in ``*_``), but left out of
    scikit-learn's ``parametrize_with_checks``: ``fit`` takes two arrays of different lengths (a static pose and
    a functional movement) rather than ``X, y`` with one row per sample, and it has :meth:`apply` on orientations
    instead of ``predict``/``transform`` on rows of ``X``, so the checks' calling pattern does not apply.
    """

    def __init__(self, vertical_axis: str = "z", functional_axis: str = "x",
                 functional_sign_hint: ArrayLike | None = None) -> None:
        self.vertical_axis = vertical_axis
        self.functional_axis = functional_axis
        self.functional_sign_hint = functional_sign_hint

    @staticmethod
    def _axis(spec: str) -> tuple[int, float]:
        sign = -1.0 if spec.startswith("-") else 1.0
        key = spec.lstrip("+-")
        if key not in _AXES:
            raise ValidationError(f"axis must be x, y or z (optionally signed), got {spec!r}")
        return _AXES[key], sign

    def fit(self, static_acc: ArrayLike, functional_gyr: ArrayLike | None = None) -> SensorToSegment:
        """Estimate from ``static_acc`` (``(n, 3)`` m/s^2, segment still) and ``functional_gyr`` (``(m, 3)`` rad/s)."""
        acc = np.asarray(static_acc, dtype=np.float64)
        if acc.ndim != 2 or acc.shape[1] != 3:
            raise ValidationError(f"static_acc must have shape (n, 3), got {acc.shape}")
        acc = acc[np.all(np.isfinite(acc), axis=1)]
        if acc.shape[0] == 0:
            raise ValidationError("static_acc has no finite samples")
        up = acc.mean(axis=0)
        up /= np.linalg.norm(up)
        self.static_spread_deg_ = float(np.rad2deg(np.sqrt(np.mean(np.arccos(np.clip(
            (acc / np.linalg.norm(acc, axis=1, keepdims=True)) @ up, -1, 1)) ** 2))))
        vi, vs = self._axis(self.vertical_axis)
        seg_axes = np.full((3, 3), np.nan)  # columns: segment axes in sensor coordinates
        seg_axes[:, vi] = vs * up
        self.heading_determined_ = functional_gyr is not None
        if functional_gyr is not None:
            g = np.asarray(functional_gyr, dtype=np.float64)
            g = g[np.all(np.isfinite(g), axis=1)]
            if g.shape[0] < 3:
                raise ValidationError("functional_gyr needs at least 3 finite samples")
            _, sv, vt = np.linalg.svd(g, full_matrices=False)
            fa = vt[0]
            hint = self.functional_sign_hint
            if hint is not None and float(np.dot(fa, np.asarray(hint, dtype=np.float64))) < 0:
                fa = -fa
            fi, fs = self._axis(self.functional_axis)
            if fi == vi:
                raise ValidationError("functional_axis must differ from vertical_axis")
            fa = fa - np.dot(fa, seg_axes[:, vi]) * seg_axes[:, vi]
            fa = fs * fa / np.linalg.norm(fa)
            self.functional_planarity_ = float(sv[1] / sv[0]) if sv[0] > 0 else float("nan")
            seg_axes[:, fi] = fa
            k = 3 - vi - fi
            # right-handed: e_k = e_i x e_j with (i, j, k) cyclic
            if (vi + 1) % 3 == fi:
                seg_axes[:, k] = np.cross(seg_axes[:, vi], seg_axes[:, fi])
            else:
                seg_axes[:, k] = np.cross(seg_axes[:, fi], seg_axes[:, vi])
            self.q_segment_to_sensor_ = rotations.from_matrix(seg_axes)
        else:
            e = np.zeros(3)
            e[vi] = vs
            # smallest rotation taking the segment's vertical axis onto the measured up direction
            self.q_segment_to_sensor_ = rotations.from_two_vectors(e, up)
        return self

    def apply(self, q_sensor_to_world: ArrayLike) -> NDArray[np.float64]:
        """Segment-to-world orientations ``q ⊗ q_segment_to_sensor_`` for sensor-to-world ``q`` (``(n, 4)``)."""
        if not hasattr(self, "q_segment_to_sensor_"):
            raise ValidationError("SensorToSegment is not fitted; call fit() first")
        return rotations.multiply(np.asarray(q_sensor_to_world, dtype=np.float64), self.q_segment_to_sensor_)

    def to_dict(self) -> dict[str, Any]:
        return {"vertical_axis": self.vertical_axis, "functional_axis": self.functional_axis,
                "q_segment_to_sensor": getattr(self, "q_segment_to_sensor_", np.full(4, np.nan)).tolist(),
                "heading_determined": getattr(self, "heading_determined_", None)}


def imu_to_marker_rotation(
    gyr: ArrayLike, q_marker: ArrayLike, time: ArrayLike, *, min_rate: float = 0.2
) -> AxisFit:
    """Fixed rotation ``q_marker_to_imu`` between an optical marker frame and an IMU frame from angular velocities.

    ``gyr``: ``(n, 3)`` rad/s in the IMU frame; ``q_marker``: ``(n, 4)`` marker-to-world on the same ``time`` (s).
    The marker frame's angular velocity (its own frame) is differentiated from ``q_marker``; samples where either
    norm is below ``min_rate`` rad/s are skipped. Returns ``q`` with ``ω_imu ≈ R(q) ω_marker`` and the residual
    (rad/s, RMS). The IMU's orientation in the optical world is then ``q_marker ⊗ q⁻¹``.
    """
    g = np.asarray(gyr, dtype=np.float64)
    w_m = rotations.angular_velocity(np.asarray(q_marker, dtype=np.float64), time, frame="sensor")
    ok = (np.linalg.norm(np.nan_to_num(g), axis=1) > min_rate) & (np.linalg.norm(np.nan_to_num(w_m), axis=1) > min_rate)
    ok &= np.all(np.isfinite(g), axis=1) & np.all(np.isfinite(w_m), axis=1)
    if ok.sum() < 10:
        raise ValidationError(f"only {int(ok.sum())} samples rotate faster than {min_rate} rad/s; need a movement")
    r, res = kabsch(w_m[ok], g[ok])
    return AxisFit(rotations.from_matrix(r).tolist(), res, int(ok.sum()))


def world_alignment(q_imu: ArrayLike, q_marker: ArrayLike, q_marker_to_imu: ArrayLike) -> AxisFit:
    """Fixed rotation ``W`` (IMU earth -> optical world) with ``q_marker ≈ W ⊗ q_imu ⊗ q_marker_to_imu``.

    Averaged (Markley) over the finite samples; ``residual`` is the RMS angle (rad) left after alignment."""
    qi = np.asarray(q_imu, dtype=np.float64)
    qm = np.asarray(q_marker, dtype=np.float64)
    x = np.asarray(q_marker_to_imu, dtype=np.float64)
    pred = rotations.multiply(qi, x)
    w_all = rotations.multiply(qm, rotations.inverse(pred))
    ok = np.all(np.isfinite(w_all), axis=1)
    if not ok.any():
        raise ValidationError("no finite sample pairs to align")
    w = rotations.average(w_all[ok])
    err = rotations.angle_between(rotations.multiply(w, pred[ok]), qm[ok])
    return AxisFit(w.tolist(), float(np.sqrt(np.mean(err**2))), int(ok.sum()))
