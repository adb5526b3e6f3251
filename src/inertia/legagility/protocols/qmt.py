"""The pipeline on the real thigh IMUs of the data home's ``qmt-fullbody`` (not a leg-agility task): the full-body
example's upper legs (``upper_leg_left``, ``upper_leg_right``: 100 Hz, a walk) and the DOT femur recordings
(``knee_tracking1``/``2``: 60 Hz). The point is that real data run through without error and that the output says
what it found (repetitions or none, and the issues), not a score: nobody performed the task."""

from __future__ import annotations

from typing import Any

from inertia.datasets import items, load_item
from inertia.legagility.analyze import analyze_leg
from inertia.legagility.pipeline import leg_kinematics, sensors_of

__all__ = ["THIGH_SENSORS", "run_qmt_thighs"]

THIGH_SENSORS = ("upper_leg_left", "upper_leg_right", "femur")


def run_qmt_thighs(home: Any = None) -> list[dict[str, Any]]:
    """One row per thigh sensor: item, sensor, repetitions found, UPDRS estimate (or None) and the issues."""
    rows = []
    for it in items("qmt-fullbody", home):
        loaded = load_item(it)
        streams = loaded if isinstance(loaded, dict) else {"stream": loaded}
        for st in streams.values():
            for sensor in sensors_of(st):
                if sensor not in THIGH_SENSORS:
                    continue
                stream = st if st.rate is not None else st.resample(100.0)
                leg = analyze_leg(leg_kinematics(stream, sensor))
                rows.append({"item": it.key, "sensor": sensor, "n_repetitions": len(leg.repetitions),
                             "updrs": leg.updrs.score if leg.updrs else None, "issues": leg.issues,
                             "Theta_mean_deg": leg.variables.get("Theta_mean_deg")})
    return rows
