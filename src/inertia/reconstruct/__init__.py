"""Motion reconstruction (thesis ch. 5): full-body pose from a few body-worn sensors by nearest-neighbour search in
a database of body shapes.

Quick start::

    from inertia.body import example_motion
    from inertia.reconstruct import Reconstructor, build_database, ideal_features
    db = build_database([example_motion(90, cadence_hz=c) for c in (0.7, 1.0, 1.3)])
    rec = Reconstructor(db, k=5).reconstruct(ideal_features(example_motion(30, cadence_hz=0.85)))
    rec.orientations.shape      # (30, 15, 4) segment-to-world
"""

from inertia.reconstruct._kernels import DistanceKernel, ThesisKernel
from inertia.reconstruct._runtime import Reconstruction, Reconstructor, gamma_for, interpolate_shapes
from inertia.reconstruct._search import ExhaustiveSearch, NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase, build_database
from inertia.reconstruct.families import FAMILIES, task_family
from inertia.reconstruct.features import (
    FEATURES,
    SENSORS,
    Features,
    ideal_features,
    sensor_configurations,
    sensor_pairs,
)

__all__ = [
    "FAMILIES",
    "FEATURES",
    "SENSORS",
    "DistanceKernel",
    "ExhaustiveSearch",
    "Features",
    "NeighbourSearch",
    "Reconstruction",
    "Reconstructor",
    "ShapeDatabase",
    "ThesisKernel",
    "build_database",
    "gamma_for",
    "ideal_features",
    "interpolate_shapes",
    "sensor_configurations",
    "sensor_pairs",
    "task_family",
]
