"""Barometer errors for relative heights between body-worn sensors: white noise, a turn-on offset and a drift.

:class:`BaroModel` (Pa) applied to ideal pressures ``p`` at ``rate`` Hz (:meth:`BaroModel.apply`):
``p + offset + drift(t) + w``, with a constant ``offset ~ N(0, offset_std_pa²)`` per sensor, a random-walk
``drift`` of density ``drift_pa_sqrt_s`` (Pa/√s: its std grows as ``drift_pa_sqrt_s · √t``; the slow
temperature and ventilation changes one sensor sees and the other does not) and white noise of
``noise_pa`` rms per sample. Default figures: offset 8 Pa (the Bosch BMP388 datasheet's ±8 Pa relative accuracy,
BST-BMP388-DS001, the figure :mod:`inertia.sensors.noise` uses), noise 0.5 Pa rms (~ 4 cm; the order of the
BMP388/BMP390's RMS noise at a medium oversampling), drift 0.05 Pa/√s (~ 0.4 cm/√s; an assumption, not a datasheet
figure). A user removes the offsets with a calibration against known heights (e.g. a standing pose); drift and
noise stay (:mod:`inertia.reconstruct.realistic` does so over the first second).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["BaroModel"]


@dataclass(frozen=True)
class BaroModel(ResultMixin):
    """Barometer error model (Pa, Pa/√s); see the module docstring."""

    noise_pa: float = 0.5
    offset_std_pa: float = 8.0
    drift_pa_sqrt_s: float = 0.05

    def __post_init__(self) -> None:
        for nm in ("noise_pa", "offset_std_pa", "drift_pa_sqrt_s"):
            v = getattr(self, nm)
            if not (np.isfinite(v) and v >= 0):
                raise ValidationError(f"{nm} must be a finite number >= 0, got {v}")

    @property
    def is_ideal(self) -> bool:
        return self.noise_pa == 0 and self.offset_std_pa == 0 and self.drift_pa_sqrt_s == 0

    def apply(self, pressure_pa: ArrayLike, rate: float, rng: np.random.Generator | int | None = None
              ) -> NDArray[np.float64]:
        """Pressures ``(n,)`` Pa at ``rate`` Hz with offset, drift and noise (a new array)."""
        p = np.array(pressure_pa, dtype=np.float64, copy=True).reshape(-1)
        if not (np.isfinite(rate) and rate > 0):
            raise ValidationError(f"rate must be a positive number of Hz, got {rate}")
        g = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        offset = self.offset_std_pa * g.standard_normal()
        steps = self.drift_pa_sqrt_s * np.sqrt(1.0 / rate) * g.standard_normal(p.size)
        steps[0] = 0.0
        return p + offset + np.cumsum(steps) + self.noise_pa * g.standard_normal(p.size)
