"""Where a virtual sensor sits on a body segment.

A :class:`Placement` names a sensor, the segment it is strapped to, its position ``offset`` in the segment's frame
(m) and its mounting ``rotation`` (sensor-to-segment quaternion ``[w, x, y, z]``). With the segment's pose
(origin position ``p_seg`` in the world, orientation ``q_seg`` segment-to-world) the sensor's pose is

- position ``p_sensor = p_seg + q_seg ⊗ offset ⊗ q_seg*`` (world, m),
- orientation ``q_sensor = q_seg ⊗ q_mount`` (sensor-to-world).

The thesis's sensor sites (fig. 5.2: pelvis, wrists, ankles) are built by :func:`thesis_sites` from a skeleton.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["Placement", "sensor_pose", "thesis_sites"]


def _tuple3(v: ArrayLike, name: str) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValidationError(f"{name} must be 3 finite numbers (m, segment frame), got {v!r}")
    return (float(a[0]), float(a[1]), float(a[2]))


def _tuple4(q: ArrayLike, name: str) -> tuple[float, float, float, float]:
    a = np.asarray(q, dtype=np.float64).reshape(-1)
    n = float(np.linalg.norm(a)) if a.shape == (4,) else 0.0
    if a.shape != (4,) or not np.all(np.isfinite(a)) or n == 0.0:
        raise ValidationError(f"{name} must be a non-zero quaternion [w, x, y, z], got {q!r}")
    a = a / n
    return (float(a[0]), float(a[1]), float(a[2]), float(a[3]))


@dataclass(frozen=True)
class Placement(ResultMixin):
    """A sensor strapped to a segment.

    Parameters
    ----------
    name : sensor name, used for the channel names ``"<name>.acc"``, ``"<name>.gyr"``, ...
    segment : the segment it is attached to (a name of the motion's skeleton).
    offset : sensor origin in the segment frame, m (default: at the segment origin).
    rotation : mounting rotation, sensor-to-segment quaternion ``[w, x, y, z]`` (normalised; default identity).
    """

    name: str
    segment: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    attrs: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or "." in self.name:
            raise ValidationError(f"sensor name must be a non-empty string without '.', got {self.name!r}")
        object.__setattr__(self, "offset", _tuple3(self.offset, "offset"))
        object.__setattr__(self, "rotation", _tuple4(self.rotation, "rotation"))

    def pose(self, positions: ArrayLike, orientations: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Sensor position (``(n, 3)``, m, world) and orientation (``(n, 4)``, sensor-to-world) from the
        segment's origin positions ``(n, 3)`` and orientations ``(n, 4)`` (segment-to-world)."""
        return sensor_pose(positions, orientations, self.offset, self.rotation)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "segment": self.segment, "offset": list(self.offset),
                "rotation": list(self.rotation), "attrs": dict(self.attrs)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Placement:
        return cls(d["name"], d["segment"], tuple(d.get("offset", (0, 0, 0))),
                   tuple(d.get("rotation", (1, 0, 0, 0))), dict(d.get("attrs", {})))


def sensor_pose(
    positions: ArrayLike,
    orientations: ArrayLike,
    offset: ArrayLike = (0.0, 0.0, 0.0),
    rotation: ArrayLike = (1.0, 0.0, 0.0, 0.0),
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pose of a sensor at ``offset`` (m, segment frame) with mounting ``rotation`` (sensor-to-segment) on a
    segment with origin ``positions`` (``(n, 3)`` m, world) and ``orientations`` (``(n, 4)`` segment-to-world).

    Returns ``(p_sensor (n, 3), q_sensor (n, 4))``; NaN rows stay NaN.
    """
    p = np.asarray(positions, dtype=np.float64)
    q = np.asarray(orientations, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or q.shape != (p.shape[0], 4):
        raise ValidationError(f"need positions (n, 3) and orientations (n, 4), got {p.shape} and {q.shape}")
    off = np.asarray(_tuple3(offset, "offset"))
    mount = np.asarray(_tuple4(rotation, "rotation"))
    p_s = p + rotations.rotate(q, np.broadcast_to(off, p.shape))
    q_s = rotations.multiply(q, mount)
    return p_s, q_s


def thesis_sites(motion: Any, *, fraction: float = 1.0) -> list[Placement]:
    """The five sensor sites of the thesis's fig. 5.2 on a motion's skeleton: pelvis, wrists and ankles.

    The pelvis sensor sits at the pelvis origin; a wrist sensor rides on the forearm and an ankle sensor on the
    shank, at ``fraction`` of the way from the segment origin to the child joint (hand/foot origin; default 1.0:
    at the wrist/ankle joint, the same points as :func:`inertia.body.naming.sensor_sites`), measured on the first
    finite frame of ``motion`` in the segment's own frame (so it rides rigidly with the segment). Mounting
    rotations are identity (sensor axes = segment axes). Needs segment names of the thesis model
    (``pelvis``, ``forearm_left``, ``hand_left``, ``shank_left``, ``foot_left``, ...) via ``segment_index``.
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValidationError(f"fraction must be in [0, 1], got {fraction}")
    out = [Placement("pelvis", "pelvis")]
    sites = (("wrist_left", "forearm_left", "hand_left"), ("wrist_right", "forearm_right", "hand_right"),
             ("ankle_left", "shank_left", "foot_left"), ("ankle_right", "shank_right", "foot_right"))
    for site, seg, child in sites:
        i, j = motion.segment_index(seg), motion.segment_index(child)
        frame = _first_finite_frame(motion.positions[:, [i, j]], motion.orientations[:, i])
        d_world = motion.positions[frame, j] - motion.positions[frame, i]
        d_seg = rotations.rotate_inverse(motion.orientations[frame, i], d_world)
        out.append(Placement(site, seg, tuple(fraction * d_seg)))
    return out


def _first_finite_frame(p: NDArray[np.float64], q: NDArray[np.float64]) -> int:
    ok = np.all(np.isfinite(p.reshape(p.shape[0], -1)), axis=1) & np.all(np.isfinite(q), axis=1)
    if not ok.any():
        raise ValidationError("no frame with finite poses to place the sensor")
    return int(np.flatnonzero(ok)[0])


def placements_by_name(placements: Sequence[Placement]) -> dict[str, Placement]:
    """``{name: placement}``, refusing duplicate sensor names."""
    out: dict[str, Placement] = {}
    for p in placements:
        if p.name in out:
            raise ValidationError(f"two placements are named {p.name!r}")
        out[p.name] = p
    return out
