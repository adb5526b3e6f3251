"""A leg-agility session from thigh IMU streams to the variables table and the UPDRS estimate (thesis ch. 4), and the
same result built from a simulated session's ground truth (so any session is scored against its truth).

:func:`analyze_session` runs, per leg, :func:`~inertia.legagility.pipeline.leg_kinematics` (alignment,
orientation, θ, ω), :func:`~inertia.legagility.segmentation.detect_repetitions` (or manual labels),
:mod:`~inertia.legagility.features` (eqs. 4.5-4.8 and the per-leg variables) and
:func:`~inertia.legagility.updrs.score_leg` (Table 4.1); then the right-versus-left differences. Bad input is
reported in ``issues`` (of the leg and of the session): a missing leg, fewer than ten repetitions, a mid-movement
start, a sensor not on a moving thigh, a gyroscope in deg/s labelled rad/s.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from inertia.core.stream import SensorStream
from inertia.legagility.features import leg_variables, repetition_variables, right_left_difference
from inertia.legagility.pipeline import LegKinematics, leg_kinematics
from inertia.legagility.results import LegResult, SessionResult
from inertia.legagility.segmentation import Segmentation, detect_repetitions, repetitions_from_labels
from inertia.legagility.simulate import SimulatedLeg, SimulatedSession
from inertia.legagility.updrs import score_leg

__all__ = ["EXPECTED_REPETITIONS", "analyze_leg", "analyze_session", "session_truth"]

EXPECTED_REPETITIONS = 10


def _leg_result(sensor: str, seg: Segmentation, time: np.ndarray, theta: np.ndarray, issues: list[str],
                alignment: dict[str, Any], moving: bool) -> LegResult:
    reps = repetition_variables(seg.t_S, seg.t_P, seg.t_E, time, seg.theta_f, seg.hesitations)
    variables = leg_variables(reps)
    issues = list(issues) + list(seg.issues)
    if not reps:
        issues.append("no valid repetitions found")
    elif len(reps) != EXPECTED_REPETITIONS:
        issues.append(f"{len(reps)} repetitions found, {EXPECTED_REPETITIONS} expected: the variables are over "
                      f"the {len(reps)} found")
    task_like = True
    if reps:
        m = (time >= reps[0].t_S) & (time <= reps[-1].t_E)
        low = float(np.rad2deg(np.min(seg.theta_f[m]))) if m.any() else 0.0
        if low < -max(5.0, 0.3 * variables["Theta_mean_deg"]):
            task_like = False
            issues.append(f"theta goes {-low:.0f} deg below the seated rest between repetitions: not a seated "
                          "leg-agility movement; no UPDRS estimate")
        if len(reps) > 2 * EXPECTED_REPETITIONS:
            task_like = False
            issues.append(f"{len(reps)} movements, more than twice the task's {EXPECTED_REPETITIONS}: not a "
                          "leg-agility exercise; no UPDRS estimate")
    updrs = score_leg(variables) if moving and reps and task_like else None
    return LegResult(sensor, reps, variables, updrs, issues, alignment)


def analyze_leg(kin: LegKinematics, labels: Sequence[Sequence[float]] | None = None) -> LegResult:
    """Segment and score one leg's θ/ω (``labels``: manual ``(t_S, t_P, t_E)`` overriding the detection)."""
    if labels is not None:
        seg = repetitions_from_labels(kin.time, kin.theta, kin.omega, kin.rate, labels)
    else:
        seg = detect_repetitions(kin.time, kin.theta, kin.omega, kin.rate)
        if not kin.moving:
            seg = Segmentation(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int64), seg.theta_f,
                               seg.omega_f, seg.issues)
    return _leg_result(kin.sensor, seg, kin.time, kin.theta, kin.issues, kin.alignment, kin.moving)


def _difference(left: LegResult | None, right: LegResult | None) -> dict[str, Any]:
    if left is None or right is None or not left.repetitions or not right.repetitions:
        return {}
    return right_left_difference(left.repetitions, right.repetitions)


def analyze_session(left: SensorStream | None, right: SensorStream | None, *, left_sensor: str | None = None,
                    right_sensor: str | None = None, method: str = "vqf",
                    left_labels: Sequence[Sequence[float]] | None = None,
                    right_labels: Sequence[Sequence[float]] | None = None) -> SessionResult:
    """Analyse a session: the left thigh's stream (left-leg exercise) and the right's; one stream holding both
    thighs may be passed as both, with ``left_sensor``/``right_sensor`` naming them. A missing leg is ``None``
    and is reported. ``method``: the orientation filter (``"vqf"`` or ``"madgwick"``)."""
    issues: list[str] = []
    legs: dict[str, LegResult | None] = {}
    kins: dict[str, LegKinematics] = {}
    for side, stream, sensor, labels in (("left", left, left_sensor, left_labels),
                                         ("right", right, right_sensor, right_labels)):
        if stream is None:
            issues.append(f"the {side} leg is missing: only the other leg is analysed, no right-left difference")
            legs[side] = None
            continue
        kins[side] = leg_kinematics(stream, sensor, method=method)
        legs[side] = analyze_leg(kins[side], labels)
    res = SessionResult(legs["left"], legs["right"], _difference(legs["left"], legs["right"]), issues,
                        {"method": method, "source": "inertia.legagility.analyze_session"})
    res._kinematics = kins  # type: ignore[attr-defined]  # for the report's figures, not part of the JSON
    return res


def _truth_leg(leg: SimulatedLeg) -> LegResult:
    tr = leg.trajectory
    # the true Θ uses the voluntary movement: the tremor is not part of a repetition
    hes = [1 if r + 1 in tr.hesitation_reps else 0 for r in range(len(tr.t_S))]
    theta = tr.voluntary if tr.voluntary is not None else tr.theta
    reps = repetition_variables(tr.t_S, tr.t_P, tr.t_E, tr.time, theta, hes)
    variables = leg_variables(reps)
    return LegResult(f"thigh_{leg.side}", reps, variables, score_leg(variables), [],
                     {"mount": [float(x) for x in leg.mount]})


def session_truth(sim: SimulatedSession) -> SessionResult:
    """The ground truth of a simulated session in :class:`SessionResult`'s shape (``truth.json``): true events,
    eqs. 4.5-4.8 on the true hip flexion, and the Table 4.1 rules applied to the simulated events."""
    left, right = _truth_leg(sim.left), _truth_leg(sim.right)
    return SessionResult(left, right, _difference(left, right), [],
                         {"preset": sim.preset, "seed": sim.seed, "noise": sim.noise, "source": "ground truth",
                          "left_task": sim.left.trajectory.task, "right_task": sim.right.trajectory.task})
