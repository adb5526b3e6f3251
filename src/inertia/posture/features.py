"""Pure functions from signals to arrays (thesis ch. 2.3.2): accelerometer pitch and RSS representations.

- :func:`pitch_from_acc`: segment pitch ``θ = arcsin(a_bs / |a|)`` (eqs. 2.5-2.7; eq. 2.6's normalisation keeps
  the arcsin argument in [-1, 1] while the device moves), radians, in [-π/2, π/2].
- :func:`magnitude_gate`: the thesis's discrimination of static from dynamic acceleration, keeping samples with
  ``|a|`` in ``[g - ξ, g + ξ]``; :func:`low_pass` its alternative (a zero-lag Butterworth filter, scipy).
- :func:`rssi_representation`: WiFi RSS (dBm, NaN = not heard) as ``dbm`` (NaN -> floor), ``positive``
  (``rss - floor``), ``exponential`` (``exp((rss - floor) / 24) / exp(-floor / 24)``) or ``powed``
  (``((rss - floor) / -floor) ** e``), the representations of Torres-Sospedra et al. 2015 (Expert Syst. Appl. 42,
  9263-9278) that the UJIIndoorLoc protocol chooses among; :func:`not_heard_value` is each one's value for an
  access point not heard.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import butter, sosfiltfilt

from inertia.core.errors import ValidationError
from inertia.core.units import as_vectors

__all__ = ["EXPONENTIAL_ALPHA", "G", "POWED_BETA", "REPRESENTATIONS", "low_pass", "magnitude_gate", "not_heard_value",
           "pitch_from_acc", "rssi_representation"]

G = 9.80665
"""Standard gravity (m/s²)."""

REPRESENTATIONS = ("dbm", "positive", "exponential", "powed")

EXPONENTIAL_ALPHA = 24.0
"""Torres-Sospedra et al. (2015)'s α of the exponential representation (dB)."""

POWED_BETA = float(np.e)
"""Torres-Sospedra et al. (2015)'s β of the powed representation."""


def _acc(acc: ArrayLike, name: str = "acc") -> NDArray[np.float64]:
    return as_vectors(acc, name, "m/s^2")


def pitch_from_acc(acc: ArrayLike, axis: int = 0, sign: float = 1.0) -> NDArray[np.float64]:
    """Pitch of the sensor axis ``axis`` (0 = x) above the horizontal, rad (eqs. 2.5-2.7).

    Parameters
    ----------
    acc : ``(n, 3)`` specific force in the sensor frame (m/s²); NaN rows give NaN.
    axis : sensor axis aligned with the body segment (eq. 2.7's ``a_bs``).
    sign : +1 if that axis points away from the proximal joint *up* when the accelerometer reads +g on it (a still
        accelerometer reads +g on an axis pointing up), -1 to flip.

    Returns
    -------
    ``(n,)`` pitch in [-π/2, π/2] (rad): ``arcsin(sign · a_axis / |a|)``.
    """
    a = _acc(acc)
    norm = np.linalg.norm(a, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.arcsin(np.clip(sign * a[:, axis] / norm, -1.0, 1.0))


def magnitude_gate(acc: ArrayLike, xi: float, g: float = G) -> NDArray[np.bool_]:
    """``(n,)`` mask: True where ``|a|`` lies in ``[g - ξ, g + ξ]`` (m/s²), i.e. the sample is near-static."""
    if not (np.isfinite(xi) and xi >= 0):
        raise ValidationError(f"xi must be >= 0 m/s^2, got {xi!r}")
    n = np.linalg.norm(_acc(acc), axis=1)
    return (n >= g - xi) & (n <= g + xi)


def low_pass(acc: ArrayLike, rate_hz: float, cutoff_hz: float, order: int = 2) -> NDArray[np.float64]:
    """Zero-lag Butterworth low-pass of ``(n, k)`` samples at ``rate_hz`` (offline; NaN rows are not allowed)."""
    a = np.asarray(acc, dtype=np.float64)
    if not (0 < cutoff_hz < rate_hz / 2):
        raise ValidationError(f"cutoff_hz must be in (0, rate_hz / 2 = {rate_hz / 2}), got {cutoff_hz!r}")
    if not np.isfinite(a).all():
        raise ValidationError("low_pass needs finite samples: fill or drop NaN rows first")
    sos = butter(order, cutoff_hz, fs=rate_hz, output="sos")
    return sosfiltfilt(sos, a, axis=0) if len(a) > 3 * (2 * order + 1) else a.copy()


def rssi_representation(rssi_dbm: ArrayLike, kind: str = "positive", floor_dbm: float = -105.0) -> NDArray[np.float64]:
    """RSS (dBm, NaN = not heard) as a finite feature matrix; readings below ``floor_dbm`` are clipped to it.

    ``dbm``: NaN -> ``floor_dbm``; ``positive``: ``rss - floor_dbm`` (0 = not heard); ``exponential``:
    ``exp(positive / α) / exp(-floor_dbm / α)`` with α = 24 dB; ``powed``: positive scaled to [0, 1] and raised to
    β = e (both weigh strong signals more).
    """
    if kind not in REPRESENTATIONS:
        raise ValidationError(f"representation must be one of {REPRESENTATIONS}, got {kind!r}")
    if not (np.isfinite(floor_dbm) and floor_dbm < 0):
        raise ValidationError(f"floor_dbm must be a negative RSS in dBm, got {floor_dbm!r}")
    x = np.asarray(rssi_dbm, dtype=np.float64)
    x = np.where(np.isnan(x), floor_dbm, np.maximum(x, floor_dbm))
    if kind == "dbm":
        return x
    pos = x - floor_dbm
    if kind == "positive":
        return pos
    if kind == "exponential":
        return np.exp((pos + floor_dbm) / EXPONENTIAL_ALPHA)
    return (pos / -floor_dbm) ** POWED_BETA


def not_heard_value(kind: str = "positive", floor_dbm: float = -105.0) -> float:
    """The value :func:`rssi_representation` gives an access point not heard (every other value is larger)."""
    return float(rssi_representation(np.array([[np.nan]]), kind, floor_dbm)[0, 0])
