"""What a method's ``batch`` returns: every output it has, not only the orientation."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.results import ResultMixin

__all__ = ["BatchResult"]


@dataclass(frozen=True, eq=False)
class BatchResult(ResultMixin):
    """The outputs of one orientation method over ``n`` samples; ``None`` where the method has no such output.

    Attributes
    ----------
    quat : ndarray, shape (n, 4)
        Sensor-to-earth ``[w, x, y, z]``: 9D (ENU) when a magnetometer was used, else 6D (Z up, heading unobservable).
    quat_6d : ndarray, shape (n, 4), or None
        vqf: the 6D estimate (for a 9D run next to it; for a 6D run the same array as ``quat``).
    gyr_bias : ndarray, shape (n, 3), or None
        vqf: the gyroscope bias estimate, rad/s, sensor frame.
    gyr_bias_sigma : ndarray, shape (n,), or None
        vqf: the uncertainty (standard deviation) of that estimate, rad/s.
    rest : ndarray of bool, shape (n,), or None
        vqf: rest detected (gyroscope and accelerometer still for ``rest_min_t`` s).
    mag_disturbed : ndarray of bool, shape (n,), or None
        vqf 9D: a magnetic disturbance detected (the magnetometer is not used for heading then).
    heading_delta : ndarray, shape (n,), or None
        vqf 9D: heading of the 9D estimate minus that of the 6D one, rad (``quat = Rz(delta) ⊗ quat_6d``).

    Madgwick and the accelerometer inclination have only ``quat``.
    """

    quat: NDArray[np.float64]
    quat_6d: NDArray[np.float64] | None = None
    gyr_bias: NDArray[np.float64] | None = None
    gyr_bias_sigma: NDArray[np.float64] | None = None
    rest: NDArray[np.bool_] | None = None
    mag_disturbed: NDArray[np.bool_] | None = None
    heading_delta: NDArray[np.float64] | None = None

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.quat.shape[0])

    def outputs(self) -> dict[str, NDArray[Any]]:
        """The outputs this method gave, by field name (``quat`` first)."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
