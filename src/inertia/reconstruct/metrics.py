"""Reconstruction metrics: the thesis's position error e^P (eq. 5.33), orientation error e^O (eq. 5.34), the best and
worst errors achievable over the database m^P, M^P, m^O, M^O (eqs. 5.35-5.38) and the relative accuracy (eqs.
5.39-5.41); and the peers' metrics (TransPose-style: mean joint position error after root alignment, mean global
joint angle error, jitter).

Which segments count. The ``S`` segments of eqs. 5.33-5.34 are the body segments: every segment of the skeleton
except those above the reference in the tree (Bandai's ``joint_Root`` helper is not a body part; with it, a wrong
relative orientation of a 4.5 m "bone" would dominate e^P). Each segment counts once, by its origin joint for e^P
(the pelvis origin is the anchor, error 0, and counts as in the thesis's mean over S) and by its orientation for
e^O. Zero-length end segments (Bandai's head, hands and toes: their End Sites are ``0 0 0``) therefore count fully
in e^O (their orientation is reconstructed) and in e^P by their origin joint (neck top, wrists, toe joints, which
their parents' orientations place); they add no end point. e^O is reported over all body segments (as the thesis
does: the pelvis and the sensor segments then contribute 0, since they are measured) and over the non-sensor
segments only.

Text over print. Eqs. 5.35-5.38 are printed with the *reconstruction* ``p̂`` as the first argument, but the text
("the errors that would be made by choosing the best and the worst poses in the training dataset") means the
*true* pose: implemented with the truth. Eq. 5.39-5.40 print ``(M - m)/(M - m)``, identically 100; the text's
relative error is ``(M - e)/(M - m) × 100`` (100 % = as good as the best training pose, > 100 % = better,
through interpolation): implemented. The angle α is eq. 5.23 with ``|w|`` (see
:mod:`inertia.reconstruct._kernels`).

Units: positions in m and angles in rad in the arrays; result tables carry ``_cm`` / ``_deg`` names.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from inertia.body import Skeleton, pose_positions
from inertia.core import rotations as rot

__all__ = ["angle", "body_segments", "bounds", "jitter", "joint_position_error", "orientation_error",
           "position_error", "relative_accuracy"]


def angle(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eq. 5.23 with the absolute value, the smallest angle between orientations (rad, in ``[0, π]``), over the
    last axis; as ``2 atan2(|vec(p⁻¹ ⊗ q)|, |w|)`` (:func:`inertia.core.rotations.angle_between`), which keeps
    its accuracy near 0 where ``2 arccos |w|`` loses it (~3e-8 rad)."""
    return rot.angle_between(p, q)


def body_segments(skeleton: Skeleton, reference: int) -> NDArray[np.int64]:
    """Indices of the body segments: all but the strict ancestors of ``reference`` (mocap helper roots)."""
    above = set()
    p = int(skeleton.parents[reference])
    while p >= 0:
        above.add(p)
        p = int(skeleton.parents[p])
    return np.array([i for i in range(skeleton.n_segments) if i not in above], dtype=np.int64)


def position_error(positions_hat: NDArray[np.float64], positions: NDArray[np.float64],
                   segments: Sequence[int] | NDArray[np.int64]) -> NDArray[np.float64]:
    """Eq. 5.33 per frame (m): mean over ``segments`` of the distance between reconstructed and true segment
    origins, both ``(n, S, 3)`` with the reference at the origin."""
    s = np.asarray(segments)
    return np.linalg.norm(positions_hat[:, s] - positions[:, s], axis=2).mean(axis=1)


def orientation_error(q_hat: NDArray[np.float64], q: NDArray[np.float64],
                      segments: Sequence[int] | NDArray[np.int64]) -> NDArray[np.float64]:
    """Eq. 5.34 per frame (rad): mean over ``segments`` of α between reconstructed and true orientations
    ``(n, S, 4)``."""
    s = np.asarray(segments)
    return angle(q_hat[:, s], q[:, s]).mean(axis=1)


def joint_position_error(positions_hat: NDArray[np.float64], positions: NDArray[np.float64],
                         segments: Sequence[int] | NDArray[np.int64], reference: int) -> NDArray[np.float64]:
    """The peers' mean joint position error after root alignment (m, per frame): like eq. 5.33 but over the
    joints other than the root (the pelvis, 0 by construction, is not averaged in)."""
    s = np.asarray([i for i in segments if i != reference])
    return np.linalg.norm(positions_hat[:, s] - positions[:, s], axis=2).mean(axis=1)


def jitter(positions: NDArray[np.float64], rate: float, segments: Sequence[int] | NDArray[np.int64]) -> float:
    """Mean jerk magnitude (m/s³) of the joint positions ``(n, S, 3)`` of one contiguous motion (third finite
    difference × rate³), over ``segments`` and frames; NaN with fewer than 4 frames (the peers' "jitter")."""
    p = positions[:, np.asarray(segments)]
    if p.shape[0] < 4:
        return float("nan")
    j = np.diff(p, n=3, axis=0) * rate**3
    return float(np.linalg.norm(j, axis=2).mean())


def bounds(truth_positions_pelvis: NDArray[np.float64], truth_shape: NDArray[np.float64],
           db_positions: NDArray[np.float64], db_shapes: NDArray[np.float64],
           position_segments: NDArray[np.int64], shape_columns: NDArray[np.int64], n_segments: int
           ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Eqs. 5.35-5.38 for a batch of true poses: ``(m^P, M^P, m^O, M^O)`` per frame (m, rad).

    Every database shape, rotated by the true ``q~``, is compared with the true pose (angles as ``2 arccos |p · q|``
    here, for speed: accurate to ~3e-8 rad). Rotating the shape by ``q~``
    and comparing in the world equals comparing in the pelvis frame, so the truth enters as its positions in the
    pelvis frame ``(n, S, 3)`` and its shape ``(n, S - 1, 4)``; the database as ``positions`` ``(N, S, 3)`` and
    ``shapes`` ``(N, S - 1, 4)``. ``position_segments`` are the body segments (eq. 5.33's S), ``shape_columns``
    the shape columns of the body segments other than the reference, ``n_segments`` = S (the reference's
    orientation is exact and adds 0 to the sum of eq. 5.34).
    """
    n = truth_positions_pelvis.shape[0]
    n_rows = db_positions.shape[0]
    ep = np.zeros((n, n_rows))
    for i in position_segments:
        sq = np.zeros((n, n_rows))
        for c in range(3):
            diff = db_positions[None, :, i, c] - truth_positions_pelvis[:, i, c : c + 1]
            sq += diff * diff
        ep += np.sqrt(sq)
    ep /= len(position_segments)
    eo = np.zeros((n, n_rows))
    for col in shape_columns:
        dot = np.abs(truth_shape[:, col] @ db_shapes[:, col].T)
        np.minimum(dot, 1.0, out=dot)
        eo += np.arccos(dot)
    eo *= 2.0 / n_segments
    return ep.min(axis=1), ep.max(axis=1), eo.min(axis=1), eo.max(axis=1)


def relative_accuracy(e: NDArray[np.float64], m: NDArray[np.float64], big_m: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
    """Eqs. 5.39-5.40 as the text defines them: ``(M - e)/(M - m) × 100`` per frame (NaN where ``M = m``)."""
    span = big_m - m
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(span > 0, (big_m - e) / np.where(span > 0, span, 1.0) * 100.0, np.nan)


def pose_positions_of(skeleton: Skeleton, orientations: NDArray[np.float64], reference: int) -> NDArray[np.float64]:
    """g^FK with the reference at the origin (world axes), ``(n, S, 3)`` m."""
    return pose_positions(skeleton, orientations, reference)


def to_pelvis_frame(positions: NDArray[np.float64], q_ref: NDArray[np.float64]) -> NDArray[np.float64]:
    """World-axes positions ``(n, S, 3)`` (reference at the origin) into the reference's frame."""
    return rot.rotate_inverse(q_ref[:, None, :], positions)
