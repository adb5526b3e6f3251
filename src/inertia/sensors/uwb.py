"""Virtual UWB ranging between two sensors (m), with noise, non-line-of-sight bias and dropouts.

A two-way-ranging UWB pair measures the distance between its antennas. :class:`UwbModel` adds

- white Gaussian noise of ``noise_std`` m (default 0.05 m: the order of the ±10 cm accuracy that Decawave/Qorvo
  state for the DW1000 in line of sight; taken as a 2 σ bound);
- non-line-of-sight (NLOS) episodes, e.g. the trunk between a wrist and the opposite ankle: with probability
  ``nlos_probability`` per sample a range gets a positive bias drawn from an exponential of mean
  ``nlos_bias_mean`` m (the signal goes around or through the body, so the range is never shorter);
- ``dropout_probability``: a sample is lost (NaN);
- ``bias`` m: a constant antenna-delay calibration error.

Ranges never go below 0. The RSS radio model of the arm-posture issue builds on :func:`distance`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["UwbModel", "distance", "uwb_range"]


@dataclass(frozen=True)
class UwbModel(ResultMixin):
    """Error model of a UWB range (all in m, probabilities per sample)."""

    noise_std: float = 0.05
    bias: float = 0.0
    nlos_probability: float = 0.0
    nlos_bias_mean: float = 0.3
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        for nm in ("noise_std", "nlos_bias_mean"):
            if not getattr(self, nm) >= 0:
                raise ValidationError(f"{nm} must be >= 0")
        for nm in ("nlos_probability", "dropout_probability"):
            if not 0.0 <= getattr(self, nm) <= 1.0:
                raise ValidationError(f"{nm} must be in [0, 1]")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


IDEAL_UWB = UwbModel(noise_std=0.0)


def distance(pos_a: ArrayLike, pos_b: ArrayLike) -> NDArray[np.float64]:
    """Euclidean distance (m, ``(n,)``) between world positions ``(n, 3)`` (or ``(3,)`` for a fixed anchor)."""
    a = np.asarray(pos_a, dtype=np.float64)
    b = np.asarray(pos_b, dtype=np.float64)
    if a.shape[-1:] != (3,) or b.shape[-1:] != (3,):
        raise ValidationError(f"positions must have shape (n, 3) or (3,), got {a.shape} and {b.shape}")
    return np.linalg.norm(a - b, axis=-1)


def uwb_range(
    pos_a: ArrayLike,
    pos_b: ArrayLike,
    model: UwbModel | None = None,
    *,
    rng: np.random.Generator | int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Measured ranges (m, ``(n,)``, NaN where dropped) and the NLOS mask (``(n,)`` bool) between two sensors.

    ``model=None`` gives the ideal range (no noise)."""
    d = np.atleast_1d(distance(pos_a, pos_b))
    if model is None:
        return d.copy(), np.zeros(d.shape, dtype=bool)
    g = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    r = d + model.bias + model.noise_std * g.standard_normal(d.shape)
    nlos = g.random(d.shape) < model.nlos_probability
    if nlos.any():
        r[nlos] += g.exponential(model.nlos_bias_mean, int(nlos.sum())) if model.nlos_bias_mean > 0 else 0.0
    r = np.maximum(r, 0.0)
    if model.dropout_probability > 0:
        r[g.random(d.shape) < model.dropout_probability] = np.nan
    return r, nlos
