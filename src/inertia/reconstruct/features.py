"""The runtime features of thesis ch. 5.5.2: relative orientations (eq. 5.16), relative ranges (eqs. 5.17-5.18) and
relative heights (eqs. 5.19-5.20) of ``B`` body-worn sensors, the first of which (the pelvis) is the reference.

A :class:`Features` holds what the sensors measure per frame, in SI: the orientation of each sensor's segment
(segment-to-world ``[w, x, y, z]``, i.e. after sensor-to-segment calibration), the ranges between every pair of
sensors (m) and the heights of the other sensors above the reference sensor (m, world Z up). Feature sources:

- :func:`ideal_features`: from motion capture, as the thesis does (ch. 5.6.1: orientations from the suit, ranges and
  heights computed from the positions);
- :func:`inertia.reconstruct.database.ShapeDatabase.features`: ideal features of database rows (the LOTO study);
- :func:`inertia.reconstruct.recording.read_recording`: a user's own recording file.

Sensor names are the code's: ``pelvis``, ``wrist_left``, ``wrist_right``, ``ankle_left``, ``ankle_right``
(:func:`inertia.sensors.thesis_sites`, fig. 5.2). Pairs are in :func:`itertools.combinations` order of the sensors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.sensors import Placement, sensor_pose, thesis_sites

__all__ = ["FEATURES", "SENSORS", "Features", "check_features", "check_sensors", "ideal_features", "sensor_pairs",
           "sensor_configurations"]

SENSORS = ("pelvis", "wrist_left", "wrist_right", "ankle_left", "ankle_right")
"""The five sensors of fig. 5.2, the reference (pelvis) first."""

FEATURES = ("ro", "rr", "rh")
"""Feature types: relative orientations, relative ranges, relative heights."""


def check_sensors(sensors: Sequence[str] | str | None) -> tuple[str, ...]:
    """A sensor subset in canonical order (:data:`SENSORS` order): the pelvis reference and at least one more.

    ``sensors`` may be a comma-separated string. Raises :class:`ValidationError` naming what is wrong."""
    if sensors is None:
        return SENSORS
    names = [s.strip() for s in sensors.split(",")] if isinstance(sensors, str) else [str(s) for s in sensors]
    unknown = [s for s in names if s not in SENSORS]
    if unknown:
        raise ValidationError(f"unknown sensor(s) {unknown}: choose from {', '.join(SENSORS)}")
    if len(set(names)) != len(names):
        raise ValidationError(f"a sensor is listed twice in {names}")
    if "pelvis" not in names:
        raise ValidationError("the pelvis sensor is the reference (ch. 5.5.1) and must be in the sensor set")
    if len(names) < 2:
        raise ValidationError("at least one sensor besides the pelvis is needed")
    return tuple(s for s in SENSORS if s in names)


def check_features(features: Sequence[str] | str | None) -> tuple[str, ...]:
    """A feature combination in canonical order (``ro``, ``rr``, ``rh``); comma-separated strings accepted."""
    if features is None:
        return FEATURES
    names = [s.strip().lower() for s in features.split(",")] if isinstance(features, str) else list(features)
    bad = [f for f in names if f not in FEATURES]
    if bad or not names:
        raise ValidationError(f"features must be a non-empty subset of {', '.join(FEATURES)}, got {names}")
    return tuple(f for f in FEATURES if f in names)


def sensor_pairs(sensors: Sequence[str]) -> list[tuple[str, str]]:
    """The ``C(B, 2)`` unordered sensor pairs of eq. 5.17, in :func:`itertools.combinations` order."""
    return list(combinations(sensors, 2))


def sensor_configurations() -> list[tuple[str, ...]]:
    """The 15 sensor sets of ch. 5.6.1: the pelvis with every non-empty subset of the other four (5, 4, 3, 2
    sensors), largest first."""
    others = SENSORS[1:]
    out = []
    for r in range(len(others), 0, -1):
        out.extend(("pelvis", *c) for c in combinations(others, r))
    return out


@dataclass(frozen=True, eq=False)
class Features(ResultMixin):
    """Per-frame measurements of ``B`` sensors (thesis eq. 5.16-5.20 inputs).

    Attributes
    ----------
    sensors : sensor names, canonical order, ``"pelvis"`` first (the reference).
    orientations : ``(n, B, 4)`` segment-to-world orientation of each sensor's segment; ``[:, 0]`` is the
        reference orientation ``q~`` of eq. 5.32.
    ranges : ``(n, C(B, 2))`` m, eq. 5.18, pairs as :func:`sensor_pairs`; None when not measured.
    heights : ``(n, B - 1)`` m, eq. 5.20 (sensor z minus reference sensor z, world Z up); None when not measured.
    """

    sensors: tuple[str, ...]
    orientations: NDArray[np.float64]
    ranges: NDArray[np.float64] | None = None
    heights: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        s = check_sensors(self.sensors)
        if s != tuple(self.sensors):
            raise ValidationError(f"sensors must be in the order {s}, got {tuple(self.sensors)}")
        q = np.asarray(self.orientations, dtype=np.float64)
        b = len(s)
        if q.ndim != 3 or q.shape[1:] != (b, 4):
            raise ValidationError(f"orientations must have shape (n, {b}, 4), got {q.shape}")
        object.__setattr__(self, "sensors", s)
        object.__setattr__(self, "orientations", q)
        for name, width in (("ranges", b * (b - 1) // 2), ("heights", b - 1)):
            v = getattr(self, name)
            if v is None:
                continue
            v = np.asarray(v, dtype=np.float64)
            if v.shape != (q.shape[0], width):
                raise ValidationError(f"{name} must have shape ({q.shape[0]}, {width}), got {v.shape}")
            object.__setattr__(self, name, v)

    @property
    def n_frames(self) -> int:
        return int(self.orientations.shape[0])

    @property
    def reference(self) -> NDArray[np.float64]:
        """``(n, 4)`` the reference (pelvis) orientation ``q~``."""
        return self.orientations[:, 0]

    def relative_orientations(self) -> NDArray[np.float64]:
        """``(n, B - 1, 4)`` eq. 5.16: ``q^{j,~} = q~⁻¹ ⊗ q^j`` of the non-reference sensors."""
        return rot.relative(self.orientations[:, 1:], self.reference[:, None, :])

    def has(self, feature: str) -> bool:
        """Whether ``feature`` (``ro``, ``rr``, ``rh``) can be computed from what was measured."""
        return feature == "ro" or (feature == "rr" and self.ranges is not None) or (
            feature == "rh" and self.heights is not None)

    def subset(self, sensors: Sequence[str] | str) -> Features:
        """The same measurements for a subset of the sensors (the pelvis kept as reference)."""
        sub = check_sensors(sensors)
        missing = [s for s in sub if s not in self.sensors]
        if missing:
            raise ValidationError(f"these features have no sensor(s) {missing} (they have {self.sensors})")
        idx = [self.sensors.index(s) for s in sub]
        pairs = sensor_pairs(self.sensors)
        r = None if self.ranges is None else self.ranges[:, [pairs.index(p) for p in sensor_pairs(sub)]]
        h = None if self.heights is None else self.heights[:, [i - 1 for i in idx[1:]]]
        return Features(sub, self.orientations[:, idx], r, h)

    def slice(self, start: int | None = None, stop: int | None = None) -> Features:
        """Frames ``start:stop``."""
        sl = slice(start, stop)
        return Features(self.sensors, self.orientations[sl], None if self.ranges is None else self.ranges[sl],
                        None if self.heights is None else self.heights[sl])

    def to_dict(self) -> dict[str, Any]:
        return {"sensors": list(self.sensors), "orientations": self.orientations.tolist(),
                "ranges": None if self.ranges is None else self.ranges.tolist(),
                "heights": None if self.heights is None else self.heights.tolist()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Features:
        n = len(d["orientations"])

        def arr(v: Any, w: int) -> NDArray[np.float64] | None:
            return None if v is None else np.asarray(v, dtype=np.float64).reshape(n, w)

        b = len(d["sensors"])
        return cls(tuple(d["sensors"]), np.asarray(d["orientations"], dtype=np.float64).reshape(n, b, 4),
                   arr(d.get("ranges"), b * (b - 1) // 2), arr(d.get("heights"), b - 1))


def features_from_positions(sensors: Sequence[str], orientations: NDArray[np.float64],
                            positions: NDArray[np.float64]) -> Features:
    """Ideal features from sensor orientations ``(n, B, 4)`` and sensor positions ``(n, B, 3)`` m (world, Z up):
    ranges by eq. 5.18, heights by eq. 5.20."""
    pairs = list(combinations(range(len(sensors)), 2))
    a = np.array([i for i, _ in pairs], dtype=np.int64)
    b = np.array([j for _, j in pairs], dtype=np.int64)
    ranges = np.linalg.norm(positions[:, a] - positions[:, b], axis=2)
    heights = positions[:, 1:, 2] - positions[:, :1, 2]
    return Features(tuple(sensors), orientations, ranges, heights)


def ideal_features(motion: Any, sensors: Sequence[str] | str | None = None,
                   placements: Sequence[Placement] | None = None) -> Features:
    """Ideal features of a motion (thesis ch. 5.6.1): each sensor's segment orientation from the mocap, ranges and
    heights from the sensor positions (m, world Z up).

    Parameters
    ----------
    motion : an :class:`inertia.body.Motion` with body-model segment names.
    sensors : the sensor subset (default all five).
    placements : where the sensors sit; default :func:`inertia.sensors.thesis_sites` of ``motion``.
    """
    sub = check_sensors(sensors)
    by_name = {p.name: p for p in (placements if placements is not None else thesis_sites(motion))}
    missing = [s for s in sub if s not in by_name]
    if missing:
        raise ValidationError(f"no placement for sensor(s) {missing}")
    quats, pos = [], []
    for s in sub:
        p = by_name[s]
        i = motion.segment_index(p.segment)
        pos.append(sensor_pose(motion.positions[:, i], motion.orientations[:, i], p.offset)[0])
        quats.append(motion.orientations[:, i])
    return features_from_positions(sub, np.stack(quats, axis=1), np.stack(pos, axis=1))
