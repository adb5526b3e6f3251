"""Non-line-of-sight (NLOS) UWB ranging when the body blocks the path between two body-worn sensors.

Geometry: the body is a set of capsules (a segment of a bone axis, from a body-model segment's origin to its
child's, with a radius in m): the trunk in two pieces (pelvis to chest, chest to head), upper arms, forearms,
thighs and shanks (:data:`BODY_CAPSULES`). The straight path between two sensors is **blocked** at a frame when
one of its interior points (``path_points`` points evenly spaced over the middle ``1 - 2 end_margin`` of the path)
lies inside a capsule that is not the capsule of a segment one of the two sensors is strapped to (a sensor sits on
its own segment's surface, so the path always starts inside that one). Radii are round numbers for an adult
(trunk 0.13-0.14 m, thigh 0.07 m, shank and upper arm 0.05 m, forearm 0.04 m), not fitted.

Ranging error (:func:`body_blocked_ranges`): every sample gets the :class:`~inertia.sensors.uwb.UwbModel`'s
constant ``bias`` and white noise ``noise_std``; a blocked sample gets in addition a positive bias drawn from an
exponential of mean ``nlos_bias_mean`` (the pulse goes around or through the body, so the first path arrives late
and the range is never shorter). Unlike :func:`inertia.sensors.uwb.uwb_range`, whose NLOS episodes are random per
sample (``nlos_probability``), the bias here appears exactly where the geometry says the path is blocked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.sensors.uwb import UwbModel

__all__ = ["BODY_CAPSULES", "Capsule", "blocked_path", "body_blocked_ranges", "capsule_points"]


@dataclass(frozen=True)
class Capsule(ResultMixin):
    """A body part as a capsule: the axis from ``start`` to ``end`` (body-model segment names, their origins) and
    ``radius_m`` (m). ``segment`` is the segment it belongs to (a sensor on it does not block its own paths)."""

    segment: str
    start: str
    end: str
    radius_m: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValidationError(f"capsule {self.segment}: radius_m must be > 0 m, got {self.radius_m}")


BODY_CAPSULES: tuple[Capsule, ...] = (
    Capsule("pelvis", "pelvis", "chest", 0.13),
    Capsule("chest", "chest", "head", 0.14),
    *(Capsule(f"upper_arm_{s}", f"upper_arm_{s}", f"forearm_{s}", 0.05) for s in ("left", "right")),
    *(Capsule(f"forearm_{s}", f"forearm_{s}", f"hand_{s}", 0.04) for s in ("left", "right")),
    *(Capsule(f"thigh_{s}", f"thigh_{s}", f"shank_{s}", 0.07) for s in ("left", "right")),
    *(Capsule(f"shank_{s}", f"shank_{s}", f"foot_{s}", 0.05) for s in ("left", "right")),
)
"""The default body: trunk (two pieces), upper arms, forearms, thighs, shanks (see the module docstring)."""


def capsule_points(motion: Any, capsules: Sequence[Capsule] = BODY_CAPSULES
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Axis end points ``(n, C, 3)`` and ``(n, C, 3)`` (m, world) of ``capsules`` on a motion (anything with
    ``positions`` ``(n, S, 3)`` and ``segment_index(name)``)."""
    pos = np.asarray(motion.positions, dtype=np.float64)
    a = np.stack([pos[:, motion.segment_index(c.start)] for c in capsules], axis=1)
    b = np.stack([pos[:, motion.segment_index(c.end)] for c in capsules], axis=1)
    return a, b


def _point_segment_distance(p: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]
                            ) -> NDArray[np.float64]:
    """Distance (m) of points ``p`` ``(n, m, 1, 3)`` to segments ``a``-``b`` ``(n, 1, C, 3)``: ``(n, m, C)``."""
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=-1), 1e-12)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / den, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def blocked_path(pos_a: ArrayLike, pos_b: ArrayLike, axis_start: ArrayLike, axis_end: ArrayLike,
                 radii: ArrayLike, *, path_points: int = 17, end_margin: float = 0.1) -> NDArray[np.bool_]:
    """``(n,)`` True where the straight path ``pos_a``-``pos_b`` (``(n, 3)`` m) passes through a capsule.

    ``axis_start``, ``axis_end``: ``(n, C, 3)`` m, the capsules' axes (leave out those of the two sensors' own
    segments); ``radii``: ``(C,)`` m. Interior points at fractions ``linspace(end_margin, 1 - end_margin,
    path_points)`` of the path are tested."""
    a = np.asarray(pos_a, dtype=np.float64)
    b = np.asarray(pos_b, dtype=np.float64)
    s0 = np.asarray(axis_start, dtype=np.float64)
    s1 = np.asarray(axis_end, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValidationError(f"sensor positions must be (n, 3) each, got {a.shape} and {b.shape}")
    if s0.shape != s1.shape or s0.shape[:1] != a.shape[:1] or s0.shape[1:] != (r.size, 3):
        raise ValidationError(f"capsule axes must be (n, {r.size}, 3), got {s0.shape} and {s1.shape}")
    if not 0.0 <= end_margin < 0.5 or path_points < 1:
        raise ValidationError("end_margin must be in [0, 0.5) and path_points >= 1")
    if r.size == 0:
        return np.zeros(a.shape[0], dtype=bool)
    s = np.linspace(end_margin, 1.0 - end_margin, path_points)
    p = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    d = _point_segment_distance(p[:, :, None, :], s0[:, None], s1[:, None])
    return np.any(d < r[None, None, :], axis=(1, 2))


def body_blocked_ranges(distance_m: ArrayLike, blocked: ArrayLike, model: UwbModel,
                        rng: np.random.Generator | int | None = None) -> NDArray[np.float64]:
    """Measured ranges (m, ``(n,)``) from the true distances and the blocked mask (see the module docstring);
    never below 0. ``model.nlos_probability`` and ``dropout_probability`` are not used (the geometry decides
    NLOS; the reconstruction needs every sample)."""
    d = np.asarray(distance_m, dtype=np.float64).reshape(-1)
    blk = np.asarray(blocked, dtype=bool).reshape(-1)
    if blk.shape != d.shape:
        raise ValidationError(f"blocked must have the shape of the distances {d.shape}, got {blk.shape}")
    g = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    r = d + model.bias + model.noise_std * g.standard_normal(d.shape)
    extra = g.exponential(1.0, d.shape) * model.nlos_bias_mean
    r = r + np.where(blk, extra, 0.0)
    return np.maximum(r, 0.0)
