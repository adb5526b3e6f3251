"""BROAD's orientation error metric (Laidig et al. 2021), exactly as the dataset's own evaluation computes it.

Both orientations are unit quaternions ``[w, x, y, z]``, sensor-to-earth, in the same earth frame (ENU for BROAD):

- error quaternion in the earth frame: ``q_err = q_est ⊗ q_ref⁻¹`` (both normalised first, then ``q_err`` too);
- total error ``2 acos(|w|)``, heading error ``2 atan(|z / w|)``, inclination error ``2 acos(sqrt(w² + z²))``;
- each reported as an RMS over the samples where ``movement`` is true, in degrees.

Samples where the reference is NaN (untracked markers) are left out and counted (``reference_nan``); NaN in the
estimate is reported with its sample ranges (``estimate_nan_ranges``) and left out as well, never filled.
A 6D estimate has no observable heading: compare it on ``inclination_rmse_deg`` only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.masks import runs
from inertia.core.results import ResultMixin

__all__ = ["ErrorAngles", "OrientationErrors", "broad_errors", "error_angles", "nan_ranges"]


@dataclass(frozen=True)
class ErrorAngles(ResultMixin):
    """Per-sample error angles (rad), shape ``(n,)`` each (NaN where either input is NaN)."""

    total: NDArray[np.float64]
    heading: NDArray[np.float64]
    inclination: NDArray[np.float64]


def error_angles(q_est: ArrayLike, q_ref: ArrayLike) -> ErrorAngles:
    """Per-sample total/heading/inclination error angles (rad) of ``q_est`` against ``q_ref`` (both ``(n, 4)``)."""
    qe = np.asarray(q_est, dtype=np.float64)
    qr = np.asarray(q_ref, dtype=np.float64)
    if qe.shape != qr.shape or qe.ndim != 2 or qe.shape[1] != 4:
        raise ValidationError(f"q_est and q_ref must both have shape (n, 4); got {qe.shape} and {qr.shape}")
    with np.errstate(invalid="ignore", divide="ignore"):
        qe = qe / np.linalg.norm(qe, axis=1, keepdims=True)
        qr = qr / np.linalg.norm(qr, axis=1, keepdims=True)
        e = rotations.multiply(qe, rotations.inverse(qr))
        e = e / np.linalg.norm(e, axis=1, keepdims=True)
        w, z = e[:, 0], e[:, 3]
        total = 2.0 * np.arccos(np.clip(np.abs(w), 0.0, 1.0))
        head = 2.0 * np.arctan(np.abs(z / w))
        incl = 2.0 * np.arccos(np.clip(np.sqrt(w**2 + z**2), 0.0, 1.0))
    return ErrorAngles(total, head, incl)


def nan_ranges(a: ArrayLike) -> list[tuple[int, int]]:
    """Runs of rows of ``a`` containing NaN, as ``(start, stop)`` sample index pairs (stop exclusive)."""
    arr = np.asarray(a, dtype=np.float64)
    return runs(~np.all(np.isfinite(arr.reshape(arr.shape[0], -1)), axis=1))


@dataclass
class OrientationErrors(ResultMixin):
    """BROAD's RMSE figures (degrees) of one estimate over the movement phase, with the bookkeeping of what counted.

    ``samples_used`` samples entered the RMS; ``reference_nan`` movement samples were left out because the
    reference was NaN; ``estimate_nan_ranges`` are the sample ranges where the estimate was NaN (also left out).
    """

    total_rmse_deg: float
    heading_rmse_deg: float
    inclination_rmse_deg: float
    samples_used: int
    movement_samples: int
    reference_nan: int
    estimate_nan_ranges: list[tuple[int, int]] = field(default_factory=list)


def _rms_deg(x: NDArray[np.float64]) -> float:
    return float(np.rad2deg(np.sqrt(np.mean(x**2)))) if x.size else float("nan")


def broad_errors(q_est: ArrayLike, q_ref: ArrayLike, movement: ArrayLike | None = None) -> OrientationErrors:
    """BROAD's total/heading/inclination RMSE (deg) of ``q_est`` vs ``q_ref`` over the ``movement`` samples.

    ``q_est``, ``q_ref``: ``(n, 4)`` ``[w, x, y, z]`` sensor-to-earth in the same earth frame; ``movement``: ``(n,)``
    bool (default: every sample). NaN reference rows are excluded and counted; NaN estimate rows are excluded
    and reported by sample range. The dataset's own code takes ``nanmean`` of the squared errors over the
    movement samples, which is the same as excluding the NaN rows.
    """
    qe = np.asarray(q_est, dtype=np.float64)
    qr = np.asarray(q_ref, dtype=np.float64)
    n = qe.shape[0]
    mov = np.ones(n, dtype=bool) if movement is None else np.asarray(movement).astype(bool).reshape(-1)
    if mov.shape != (n,):
        raise ValidationError(f"movement must have shape ({n},), got {mov.shape}")
    ang = error_angles(qe, qr)
    ref_ok = np.all(np.isfinite(qr), axis=1) & (np.linalg.norm(np.nan_to_num(qr), axis=1) > 0)
    est_ok = np.all(np.isfinite(qe), axis=1)
    use = mov & ref_ok & est_ok
    return OrientationErrors(
        total_rmse_deg=_rms_deg(ang.total[use]),
        heading_rmse_deg=_rms_deg(ang.heading[use]),
        inclination_rmse_deg=_rms_deg(ang.inclination[use]),
        samples_used=int(use.sum()),
        movement_samples=int(mov.sum()),
        reference_nan=int((mov & ~ref_ok).sum()),
        estimate_nan_ranges=nan_ranges(qe),
    )
