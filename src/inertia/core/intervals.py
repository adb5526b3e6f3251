"""Labelled time intervals of a stream (activities, repetitions, events): :class:`Interval`.

Below :mod:`inertia.core.stream` (which re-exports it), so that the stream-file header
(:func:`inertia.core.npz.validate_header`) builds intervals without importing the stream.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["Interval"]


@dataclass(frozen=True, order=True)
class Interval(ResultMixin):
    """A labelled time interval ``[start, stop]`` in seconds (``stop == start`` for an instant event).

    ``track`` groups intervals (``"activity"``, ``"repetition"``, ``"event"``, ...); ``attrs`` holds extra
    JSON-serialisable facts (e.g. the original label code).
    """

    start: float
    stop: float
    label: str
    track: str = "activity"
    attrs: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.start) and np.isfinite(self.stop)) or self.stop < self.start:
            raise ValidationError(f"interval needs finite start <= stop, got [{self.start}, {self.stop}]")
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "stop", float(self.stop))

    def to_dict(self) -> dict[str, Any]:
        return {"start": self.start, "stop": self.stop, "label": self.label, "track": self.track,
                "attrs": dict(self.attrs)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Interval:
        return cls(d["start"], d["stop"], d["label"], d.get("track", "activity"), d.get("attrs", {}))
