"""Orientation estimation (vqf, Madgwick, accelerometer tilt: one registry, :mod:`.registry`), segment quantities,
sensor-to-segment calibration, optical-reference tools and the BROAD/RepoIMU benchmark.

Quaternions are ``[w, x, y, z]``, Hamilton, sensor-to-earth; the earth frame is ENU for 9D estimates and Z-up with an
unobservable heading for 6D ones (see ``docs/orientation.md``).
"""

from inertia.orientation.api import METHODS, estimate_orientation, run_batch
from inertia.orientation.methods._result import BatchResult
from inertia.orientation.methods.madgwick import MadgwickParams
from inertia.orientation.methods.vqf import VQFParams
from inertia.orientation.metrics import OrientationErrors, broad_errors, error_angles
from inertia.orientation.online import OrientationFilter, make_filter
from inertia.orientation.registry import REGISTRY, OrientationMethod, get_method

__all__ = [
    "METHODS",
    "REGISTRY",
    "BatchResult",
    "MadgwickParams",
    "OrientationErrors",
    "OrientationFilter",
    "OrientationMethod",
    "VQFParams",
    "broad_errors",
    "error_angles",
    "estimate_orientation",
    "get_method",
    "make_filter",
    "run_batch",
]
