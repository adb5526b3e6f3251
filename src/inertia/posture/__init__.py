"""Arm posture recognition (thesis ch. 2): RSS fingerprinting fused with accelerometer pitch.

Re-exports only; see ``docs/posture.md``.
"""

from inertia.posture._fingerprint import KNNFingerprint, ProbabilisticKNN, shepard_weights

__all__ = ["KNNFingerprint", "ProbabilisticKNN", "shepard_weights"]
