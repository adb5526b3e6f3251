"""Result dataclasses of the reconstruction: one evaluation (means over frames, per-task breakdown) and the
leave-one-task-family-out study (per family and on average, with each fold's files). JSON through
:class:`inertia.core.results.ResultMixin`; non-SI names carry their unit (``_cm``, ``_deg``, ``_pct``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from inertia.core.results import ResultMixin

__all__ = ["METRIC_KEYS", "EvaluationResult", "FoldResult", "StudyResult"]

METRIC_KEYS = ("position_error_cm", "orientation_error_deg", "orientation_error_nonsensor_deg",
               "relative_accuracy_pct", "relative_position_pct", "relative_orientation_pct",
               "joint_position_error_cm", "global_angle_error_deg", "jitter", "jitter_truth")
"""The metrics of a summary: e^P (eq. 5.33), e^O (eq. 5.34, all body segments / non-sensor segments), relative
accuracy e^% (eq. 5.41) and its parts (eqs. 5.39-5.40, text version), the peers' joint position error after root
alignment, global joint angle error (= e^O over all body segments) and jitter (mean jerk, m/s³, of the
reconstruction and of the truth)."""


@dataclass(frozen=True)
class EvaluationResult(ResultMixin):
    """Reconstruction of a set of test frames against a database.

    Attributes
    ----------
    metrics : :data:`METRIC_KEYS` -> mean over frames (relative accuracy over the frames its bounds were computed
        on, ``bounds_frames``).
    frames : frames reconstructed.
    frames_per_s : reconstruction throughput (search + interpolation, metrics excluded).
    bounds_frames : frames on which m/M (eqs. 5.35-5.38) were computed.
    per_task : task -> metrics and ``frames``.
    settings : k, gamma, sensors, rows of the database, search.
    excluded : notes on database rows left out for their own queries (same file or same take).
    elapsed_s : wall time of the whole evaluation, s.
    """

    metrics: dict[str, float]
    frames: int
    frames_per_s: float
    bounds_frames: int = 0
    per_task: dict[str, dict[str, float]] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    excluded: list[str] = field(default_factory=list)
    elapsed_s: float = 0.0

    def flat(self) -> dict[str, Any]:
        """The issue's JSON layout: the metrics at the top level beside ``frames`` and ``frames_per_s``."""
        out: dict[str, Any] = dict(self.metrics)
        out.update({"frames": self.frames, "frames_per_s": self.frames_per_s, "bounds_frames": self.bounds_frames,
                    "per_task": self.per_task, "settings": self.settings, "excluded": self.excluded,
                    "elapsed_s": self.elapsed_s})
        return out


@dataclass(frozen=True)
class FoldResult(ResultMixin):
    """One held-out task family: its files, the number of training rows, and the evaluation."""

    family: str
    files: list[str]
    train_rows: int
    evaluation: EvaluationResult


@dataclass(frozen=True)
class StudyResult(ResultMixin):
    """A leave-one-task-family-out study (or one point of a sweep): folds and the mean over folds.

    ``average`` is the unweighted mean of the folds' metrics (each family counts once, as the thesis averages its
    tasks); ``pooled`` weights every frame equally."""

    name: str
    folds: list[FoldResult]
    average: dict[str, float]
    pooled: dict[str, float]
    settings: dict[str, Any] = field(default_factory=dict)
    elapsed_s: float = 0.0
