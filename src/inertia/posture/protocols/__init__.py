"""Evaluations of one dataset each (the only modules of ``inertia.posture`` that import ``inertia.datasets``)."""

from inertia.posture.protocols.ujiindoorloc import FingerprintGrid, run_fingerprint_benchmark

__all__ = ["FingerprintGrid", "run_fingerprint_benchmark"]
