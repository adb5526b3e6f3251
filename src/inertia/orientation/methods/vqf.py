"""VQF (Laidig & Seel 2023) through the ``vqf`` package: online (:class:`vqf.VQF`) and offline (:func:`vqf.offlineVQF`).

Frames: the package's 9D earth frame is ENU (x east, y north, z up, heading from the magnetometer), so its 9D
quaternions are returned unchanged; 6D quaternions are Z-up with the heading of the start (not observable).
Quaternions are ``[w, x, y, z]`` sensor-to-earth, the project's convention. ``params`` use the package's names
(``tauAcc``, ``tauMag``, ``motionBiasEstEnabled``, ``magDistRejectionEnabled``, ...; ``{}`` means the package
defaults) and are checked against :data:`VQF_PARAMS` before the call: vqf's C++ code asserts some ranges and an
out-of-range value would abort the interpreter. The ranges come from the package's documentation (``VQFParams``
in ``vqf.hpp``) and from how ``VQF::setup`` uses each value (a division, an ``assert``, a gain where a negative
time constant silently disables the update, which is therefore refused unless documented).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.orientation._params import Param, check_params, check_rate

__all__ = ["VQF_PARAMS", "VQFFilter", "VQFFilterParams", "VQFFilterState", "check_vqf_params", "vqf_batch"]


def _pos(name: str, default: float, unit: str, doc: str) -> Param:
    return Param(name, "real", default, low=0.0, low_open=True, unit=unit, doc=doc)


def _nonneg(name: str, default: float, unit: str, doc: str) -> Param:
    return Param(name, "real", default, low=0.0, unit=unit, doc=doc)


def _flag(name: str, doc: str) -> Param:
    return Param(name, "bool", True, doc=doc)


VQF_PARAMS: dict[str, Param] = {p.name: p for p in (
    _pos("tauAcc", 3.0, "s", "accelerometer low-pass time constant (C++ asserts > 0)"),
    _nonneg("tauMag", 9.0, "s", "magnetometer correction time constant (0: full correction each sample)"),
    _flag("motionBiasEstEnabled", "gyroscope bias estimation during motion"),
    _flag("restBiasEstEnabled", "rest detection and bias estimation at rest"),
    _flag("magDistRejectionEnabled", "magnetic disturbance detection and rejection"),
    _nonneg("biasSigmaInit", 0.5, "deg/s", "initial bias uncertainty"),
    _pos("biasForgettingTime", 100.0, "s", "time for the bias uncertainty to grow by 0.1 deg/s (a divisor)"),
    _nonneg("biasClip", 2.0, "deg/s", "largest expected gyroscope bias"),
    _pos("biasSigmaMotion", 0.1, "deg/s", "converged bias uncertainty in motion (a Kalman weight)"),
    _nonneg("biasVerticalForgettingFactor", 0.0001, "", "weight of the zero vertical-bias pseudo-measurement"),
    _pos("biasSigmaRest", 0.03, "deg/s", "converged bias uncertainty at rest (a Kalman weight)"),
    _nonneg("restMinT", 1.5, "s", "time before rest is detected"),
    _pos("restFilterTau", 0.5, "s", "rest-detection low-pass time constant (C++ asserts > 0)"),
    _pos("restThGyr", 2.0, "deg/s", "rest threshold of the gyroscope (a divisor)"),
    _pos("restThAcc", 0.5, "m/s^2", "rest threshold of the accelerometer (a divisor)"),
    Param("magCurrentTau", "real", 0.05, unit="s", doc="magnetic norm/dip low-pass time constant (<= 0: none)"),
    _nonneg("magRefTau", 20.0, "s", "time constant of the magnetic reference adjustment"),
    _nonneg("magNormTh", 0.1, "", "relative field-norm threshold of disturbance detection"),
    _nonneg("magDipTh", 10.0, "deg", "dip-angle threshold of disturbance detection"),
    _nonneg("magNewTime", 20.0, "s", "time to accept a new homogeneous field"),
    _nonneg("magNewFirstTime", 5.0, "s", "time to accept the first homogeneous field"),
    _nonneg("magNewMinGyr", 20.0, "deg/s", "angular rate needed for that time to count"),
    _nonneg("magMinUndisturbedTime", 0.5, "s", "time within thresholds to end a disturbance"),
    _nonneg("magMaxRejectionTime", 60.0, "s", "longest full magnetic disturbance rejection"),
    _pos("magRejectionFactor", 2.0, "", "slow-down of heading correction in long disturbances (a divisor)"),
)}
"""vqf's parameters (``vqf.VQF``/``offlineVQF``) with the values each accepts; defaults are the package's."""


def check_vqf_params(params: Mapping[str, Any] | None, *, owner: str = "vqf") -> dict[str, Any]:
    """``params`` checked against :data:`VQF_PARAMS` (see :func:`inertia.orientation._params.check_params`)."""
    return check_params(VQF_PARAMS, params, owner=owner)


def vqf_batch(
    gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None, rate: float, *, offline: bool = False,
    params: Mapping[str, Any] | None = None,
) -> NDArray[np.float64]:
    """Run VQF over a whole recording: ``gyr`` (rad/s), ``acc`` (m/s^2), ``mag`` (any unit, or ``None`` for 6D),
    each ``(n, 3)`` at ``rate`` Hz. Returns sensor-to-earth quaternions ``(n, 4)`` (9D: ENU; 6D: Z up)."""
    from vqf import VQF, offlineVQF

    p = check_vqf_params(params)
    ts = 1.0 / check_rate(rate, owner="vqf")
    g = np.ascontiguousarray(gyr, dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    m = None if mag is None else np.ascontiguousarray(mag, dtype=np.float64)
    if g.ndim != 2 or g.shape[1:] != (3,) or a.shape != g.shape or (m is not None and m.shape != g.shape):
        raise ValidationError(f"vqf needs gyr, acc (and mag) of one shape (n, 3); got {g.shape}, {a.shape}"
                              + ("" if m is None else f", {m.shape}"))
    if g.shape[0] == 0:
        raise ValidationError("vqf: the input has no samples")
    if not (ts > 0 and np.isfinite(ts)):
        raise ValidationError(f"vqf: rate {rate} Hz gives a sampling time 1/rate = {ts} s, not a positive number")
    key = "quat6D" if m is None else "quat9D"
    out = offlineVQF(g, a, m, ts, p or None) if offline else VQF(ts, **p).updateBatch(g, a, m)
    return np.asarray(out[key], dtype=np.float64)


@dataclass
class VQFFilterParams:
    """Online VQF parameters: ``rate`` (Hz), ``use_mag`` (9D when true) and the package's ``params`` by name."""

    rate: float
    use_mag: bool = True
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class VQFFilterState:
    """The package's full state (``vqf.VQF.state``, a dict of lists/floats), restorable exactly."""

    vqf_state: dict[str, Any]


class VQFFilter:
    """Online VQF (:class:`~inertia.orientation.online.OrientationFilter` protocol).

    ``update(gyr, acc, mag=None)`` takes one sample and returns the current quaternion (9D ENU if a magnetometer
    sample was given and ``use_mag``; else 6D). ``state`` reads/restores the package's full state.
    """

    def __init__(self, rate: float, use_mag: bool = True, **params: Any) -> None:
        from vqf import VQF

        p = check_vqf_params(params)
        rate = check_rate(rate, owner="vqf")
        if not isinstance(use_mag, bool | np.bool_):
            raise ValidationError(f"vqf: use_mag must be True or False, got {use_mag!r}")
        self._params = VQFFilterParams(rate, bool(use_mag), p)
        self._vqf = VQF(1.0 / rate, **p)

    @property
    def params(self) -> VQFFilterParams:
        return VQFFilterParams(self._params.rate, self._params.use_mag, dict(self._params.params))

    @property
    def state(self) -> VQFFilterState:
        return VQFFilterState(_copy_state(self._vqf.state))

    @state.setter
    def state(self, st: VQFFilterState) -> None:
        self._vqf.state = _copy_state(st.vqf_state)

    def reset(self) -> None:
        self._vqf.resetState()

    @property
    def quat(self) -> NDArray[np.float64]:
        return np.asarray(self._vqf.getQuat9D() if self._params.use_mag else self._vqf.getQuat6D(), dtype=np.float64)

    def update(self, gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None = None) -> NDArray[np.float64]:
        g = np.ascontiguousarray(gyr, dtype=np.float64).reshape(3)
        a = np.ascontiguousarray(acc, dtype=np.float64).reshape(3)
        if mag is not None and self._params.use_mag:
            self._vqf.update(g, a, np.ascontiguousarray(mag, dtype=np.float64).reshape(3))
        else:
            self._vqf.update(g, a)
        return self.quat


def _copy_state(st: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in st.items():
        out[k] = np.array(v, copy=True) if isinstance(v, np.ndarray) else (list(v) if isinstance(v, list) else v)
    return out
