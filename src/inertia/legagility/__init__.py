"""Leg agility for Parkinson's disease (thesis ch. 4): two thigh IMUs -> θ, ω, repetitions, the variables of
eqs. 4.5-4.8, a UPDRS estimate (Table 4.1), the optical comparison (eqs. 4.1-4.4), a simulator with ground truth
and a self-contained HTML report. See docs/legagility.md."""

from inertia.legagility.analyze import analyze_leg, analyze_session, session_truth
from inertia.legagility.pipeline import LegKinematics, leg_kinematics
from inertia.legagility.results import LegResult, Repetition, SessionResult, UpdrsEstimate
from inertia.legagility.segmentation import detect_repetitions, repetitions_from_labels
from inertia.legagility.simulate import PRESETS, simulate_session
from inertia.legagility.updrs import UpdrsScorer, score_leg

__all__ = ["PRESETS", "LegKinematics", "LegResult", "Repetition", "SessionResult", "UpdrsEstimate", "UpdrsScorer",
           "analyze_leg", "analyze_session", "detect_repetitions", "leg_kinematics", "repetitions_from_labels",
           "score_leg", "session_truth", "simulate_session"]
