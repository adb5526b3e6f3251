"""VQF (Laidig & Seel 2023) through the ``vqf`` package: online (:class:`vqf.VQF`) and offline (:func:`vqf.offlineVQF`).

Frames: the package's 9D earth frame is ENU (x east, y north, z up, heading from the magnetometer), so its 9D
quaternions are returned unchanged; 6D quaternions are Z-up with the heading of the start (not observable).
Quaternions are ``[w, x, y, z]`` sensor-to-earth, the project's convention.

Parameters are :class:`VQFParams` (our snake_case names; the package's camelCase names are accepted and mapped, e.g.
``tau_acc`` <- ``tauAcc``; non-SI ones carry their unit, ``rest_th_gyr_deg_s`` <- ``restThGyr``), checked against
:data:`VQF_PARAMS` before any call: vqf's C++ code asserts some ranges and an out-of-range value would abort the
interpreter. The ranges come from the package's documentation (``VQFParams`` in ``vqf.hpp``) and from how
``VQF::setup`` uses each value (a division, an ``assert``, a gain where a negative time constant silently disables
the update, which is therefore refused unless documented).

:func:`vqf_batch` returns every output of the package (:class:`~inertia.orientation.methods._result.BatchResult`):
the 9D and 6D quaternions, the gyroscope bias estimate and its uncertainty, rest detection, magnetic disturbance
detection and the 6D-to-9D heading difference.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.orientation._params import MethodParams, Param, check_rate, params_dataclass
from inertia.orientation.methods._result import BatchResult

__all__ = ["VQF_PARAMS", "VQFFilter", "VQFParams", "VQFState", "check_vqf_params", "vqf_batch"]


def _pos(name: str, alias: str, default: float, unit: str, doc: str) -> Param:
    return Param(name, "real", default, low=0.0, low_open=True, unit=unit, doc=doc, alias=alias)


def _nonneg(name: str, alias: str, default: float, unit: str, doc: str) -> Param:
    return Param(name, "real", default, low=0.0, unit=unit, doc=doc, alias=alias)


def _flag(name: str, alias: str, doc: str) -> Param:
    return Param(name, "bool", True, doc=doc, alias=alias)


VQF_PARAMS: dict[str, Param] = {p.name: p for p in (
    Param("offline", "bool", False, doc="offline (forward-backward) vqf, batch only"),
    _pos("tau_acc", "tauAcc", 3.0, "s", "accelerometer low-pass time constant (C++ asserts > 0)"),
    _nonneg("tau_mag", "tauMag", 9.0, "s", "magnetometer correction time constant (0: full correction each sample)"),
    _flag("motion_bias_est_enabled", "motionBiasEstEnabled", "gyroscope bias estimation during motion"),
    _flag("rest_bias_est_enabled", "restBiasEstEnabled", "rest detection and bias estimation at rest"),
    _flag("mag_dist_rejection_enabled", "magDistRejectionEnabled", "magnetic disturbance detection and rejection"),
    _nonneg("bias_sigma_init_deg_s", "biasSigmaInit", 0.5, "deg/s", "initial bias uncertainty"),
    _pos("bias_forgetting_time", "biasForgettingTime", 100.0, "s",
         "time for the bias uncertainty to grow by 0.1 deg/s (a divisor)"),
    _nonneg("bias_clip_deg_s", "biasClip", 2.0, "deg/s", "largest expected gyroscope bias"),
    _pos("bias_sigma_motion_deg_s", "biasSigmaMotion", 0.1, "deg/s",
         "converged bias uncertainty in motion (a Kalman weight)"),
    _nonneg("bias_vertical_forgetting_factor", "biasVerticalForgettingFactor", 0.0001, "",
            "weight of the zero vertical-bias pseudo-measurement"),
    _pos("bias_sigma_rest_deg_s", "biasSigmaRest", 0.03, "deg/s",
         "converged bias uncertainty at rest (a Kalman weight)"),
    _nonneg("rest_min_t", "restMinT", 1.5, "s", "time before rest is detected"),
    _pos("rest_filter_tau", "restFilterTau", 0.5, "s", "rest-detection low-pass time constant (C++ asserts > 0)"),
    _pos("rest_th_gyr_deg_s", "restThGyr", 2.0, "deg/s", "rest threshold of the gyroscope (a divisor)"),
    _pos("rest_th_acc", "restThAcc", 0.5, "m/s^2", "rest threshold of the accelerometer (a divisor)"),
    Param("mag_current_tau", "real", 0.05, unit="s", doc="magnetic norm/dip low-pass time constant (<= 0: none)",
          alias="magCurrentTau"),
    _nonneg("mag_ref_tau", "magRefTau", 20.0, "s", "time constant of the magnetic reference adjustment"),
    _nonneg("mag_norm_th", "magNormTh", 0.1, "", "relative field-norm threshold of disturbance detection"),
    _nonneg("mag_dip_th_deg", "magDipTh", 10.0, "deg", "dip-angle threshold of disturbance detection"),
    _nonneg("mag_new_time", "magNewTime", 20.0, "s", "time to accept a new homogeneous field"),
    _nonneg("mag_new_first_time", "magNewFirstTime", 5.0, "s", "time to accept the first homogeneous field"),
    _nonneg("mag_new_min_gyr_deg_s", "magNewMinGyr", 20.0, "deg/s", "angular rate needed for that time to count"),
    _nonneg("mag_min_undisturbed_time", "magMinUndisturbedTime", 0.5, "s",
            "time within thresholds to end a disturbance"),
    _nonneg("mag_max_rejection_time", "magMaxRejectionTime", 60.0, "s", "longest full magnetic disturbance rejection"),
    _pos("mag_rejection_factor", "magRejectionFactor", 2.0, "",
         "slow-down of heading correction in long disturbances (a divisor)"),
)}
"""vqf's parameters by our name (``alias``: the package's name, as in ``vqf.VQF``/``offlineVQF``) with the values
each accepts; defaults are the package's. ``offline`` is ours: the forward-backward :func:`vqf.offlineVQF`."""

VQFParams = params_dataclass(
    "VQFParams", VQF_PARAMS, owner="vqf", module=__name__,
    doc="VQF's parameters (validated on construction; ``VQFParams.from_mapping`` also takes the package's names).")


def check_vqf_params(params: Mapping[str, Any] | None, *, owner: str = "vqf") -> dict[str, Any]:
    """``params`` (our or the package's names) checked against :data:`VQF_PARAMS`, under our names (see
    :func:`inertia.orientation._params.check_params`)."""
    from inertia.orientation._params import check_params

    return check_params(VQF_PARAMS, params, owner=owner)


def _package_params(p: MethodParams) -> dict[str, Any]:
    """The non-default parameters under the package's names (``offline`` is not the package's)."""
    return {k: v for k, v in p.changed().items() if k != "offline"}


def vqf_batch(
    gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None, rate: float, *, offline: bool = False,
    params: MethodParams | Mapping[str, Any] | None = None,
) -> BatchResult:
    """Run VQF over a whole recording and return every output of the package.

    Parameters
    ----------
    gyr, acc : array_like, shape (n, 3)
        Angular rate (rad/s) and specific force (m/s^2), sensor frame.
    mag : array_like, shape (n, 3), or None
        Magnetic field (any unit; ``None`` for 6D).
    rate : float
        Sampling rate, Hz.
    offline : bool
        The forward-backward :func:`vqf.offlineVQF` (also set by ``params.offline``; either is enough).
    params : VQFParams or mapping, optional
        Our or the package's names (``{"tau_acc": 1.5}`` or ``{"tauAcc": 1.5}``); default the package's defaults.

    Returns
    -------
    BatchResult
        ``quat`` (n, 4) sensor-to-earth (9D: ENU; 6D: Z up, heading of the start), ``quat_6d`` (n, 4, the 6D
        estimate, the same array as ``quat`` for 6D), ``gyr_bias`` (n, 3) rad/s, ``gyr_bias_sigma`` (n,) rad/s,
        ``rest`` (n,) bool, and for 9D ``mag_disturbed`` (n,) bool and ``heading_delta`` (n,) rad.
    """
    from vqf import VQF, offlineVQF

    vp = VQFParams.coerce(params)
    if not isinstance(offline, bool | np.bool_):
        raise ValidationError(f"vqf: offline must be True or False, got {offline!r}")
    p = _package_params(vp)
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
    if offline or vp.offline:  # type: ignore[attr-defined]
        out = offlineVQF(g, a, m, ts, p or None)
    else:
        out = VQF(ts, **p).updateBatch(g, a, m)
    q6 = out["quat6D"]
    nine = m is not None
    return BatchResult(quat=out["quat9D"] if nine else q6, quat_6d=q6, gyr_bias=out["bias"],
                       gyr_bias_sigma=out["biasSigma"], rest=out["restDetected"],
                       mag_disturbed=out["magDistDetected"] if nine else None,
                       heading_delta=out["delta"] if nine else None)


@dataclass
class VQFState(ResultMixin):
    """The online filter's full state: the package's ``vqf.VQF.state`` (a dict of lists and floats, keys as
    ``vqf.pyvqf.PyVQFState``'s fields), copied; assigning it back restores the filter exactly."""

    package: dict[str, Any] = field(default_factory=dict)



class VQFFilter:
    """Online VQF (:class:`~inertia.orientation.online.OrientationFilter` protocol).

    Parameters
    ----------
    rate : float
        Sampling rate, Hz.
    params : VQFParams or mapping, optional
        As for :func:`vqf_batch` (``offline`` must stay False: offline VQF has no online form). Keywords are taken as
        parameters too (``VQFFilter(100.0, tau_acc=1.5)``).
    use_mag : bool
        9D when a magnetometer sample is given to ``update``; else 6D.

    ``update(gyr, acc, mag=None)`` takes one sample and returns the current quaternion (9D ENU if a magnetometer
    sample was given and ``use_mag``; else 6D). ``state`` reads/restores the package's full state (:class:`VQFState`);
    ``rest``, ``mag_disturbed`` and ``gyr_bias`` (rad/s) are the package's current detections and bias estimate.
    """

    def __init__(self, rate: float, params: MethodParams | Mapping[str, Any] | None = None, *,
                 use_mag: bool = True, **kw: Any) -> None:
        from vqf import VQF

        if kw:
            if params is not None:
                raise ValidationError("vqf: give the parameters either as params= or as keywords, not both")
            params = kw
        p = VQFParams.coerce(params)
        if p.offline:  # type: ignore[attr-defined]
            raise ValidationError("vqf: offline=True is the forward-backward batch filter; it has no online form")
        self.rate = check_rate(rate, owner="vqf")
        if not isinstance(use_mag, bool | np.bool_):
            raise ValidationError(f"vqf: use_mag must be True or False, got {use_mag!r}")
        self.use_mag = bool(use_mag)
        self._params = p
        self._vqf = VQF(1.0 / self.rate, **_package_params(p))

    @property
    def params(self) -> MethodParams:
        """The filter's :class:`VQFParams` (frozen)."""
        return self._params

    @property
    def state(self) -> VQFState:
        return VQFState(_copy_state(self._vqf.state))

    @state.setter
    def state(self, st: VQFState) -> None:
        self._vqf.state = _copy_state(st.package)

    def reset(self) -> None:
        self._vqf.resetState()

    @property
    def quat(self) -> NDArray[np.float64]:
        return np.asarray(self._vqf.getQuat9D() if self.use_mag else self._vqf.getQuat6D(), dtype=np.float64)

    @property
    def gyr_bias(self) -> NDArray[np.float64]:
        """Current gyroscope bias estimate, rad/s, shape (3,)."""
        return np.asarray(self._vqf.getBiasEstimate()[0], dtype=np.float64)

    @property
    def rest(self) -> bool:
        """Whether the package detects rest now."""
        return bool(self._vqf.getRestDetected())

    @property
    def mag_disturbed(self) -> bool:
        """Whether the package detects a magnetic disturbance now."""
        return bool(self._vqf.getMagDistDetected())

    def update(self, gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None = None) -> NDArray[np.float64]:
        g = np.ascontiguousarray(gyr, dtype=np.float64).reshape(3)
        a = np.ascontiguousarray(acc, dtype=np.float64).reshape(3)
        if mag is not None and self.use_mag:
            self._vqf.update(g, a, np.ascontiguousarray(mag, dtype=np.float64).reshape(3))
        else:
            self._vqf.update(g, a)
        return self.quat


def _copy_state(st: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in st.items():
        out[k] = np.array(v, copy=True) if isinstance(v, np.ndarray) else (list(v) if isinstance(v, list) else v)
    return out
