"""The one registry of orientation methods: each method is one :class:`OrientationMethod` object.

A method has a validated Params dataclass (our snake_case names; a wrapped library's own names are accepted and
mapped, see :mod:`inertia.orientation._params`), ``batch(gyr, acc, mag, rate, params) -> BatchResult`` over one run
of finite samples, and, where it has one, ``online(rate, params) -> filter`` (an
:class:`~inertia.orientation.online.OrientationFilter` with Params/State dataclasses that restore exactly).
:func:`~inertia.orientation.api.estimate_orientation`, :func:`~inertia.orientation.online.make_filter` and the
benchmark all dispatch through :data:`REGISTRY`; nothing else names the methods.

=====================  ==================  ===================================================  =================
method                 Params              outputs besides ``quat``                             online filter
=====================  ==================  ===================================================  =================
``vqf``                ``VQFParams``       ``quat_6d``, ``gyr_bias``, ``gyr_bias_sigma``,        ``VQFFilter``
                                           ``rest``, ``mag_disturbed`` and ``heading_delta``
                                           (the last two 9D only)
``madgwick``           ``MadgwickParams``  none (Madgwick estimates no bias, detects no rest)    ``MadgwickFilter``
``accel_inclination``  ``TiltParams``      none (no parameters either)                          none
=====================  ==================  ===================================================  =================
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.orientation._params import MethodParams, params_dataclass
from inertia.orientation.methods._result import BatchResult
from inertia.orientation.methods.madgwick import MadgwickFilter, MadgwickParams, madgwick_ahrs, madgwick_batch
from inertia.orientation.methods.vqf import VQFFilter, VQFParams, vqf_batch

__all__ = ["REGISTRY", "BatchResult", "OrientationMethod", "TiltParams", "get_method"]

Array = NDArray[np.float64]

TiltParams = params_dataclass("TiltParams", {}, owner="accel_inclination", module=__name__,
                              doc="The accelerometer inclination has no parameters.")


@dataclass(frozen=True)
class OrientationMethod:
    """One orientation method: its name, Params dataclass, batch function and (optional) online filter.

    Attributes
    ----------
    name : str
        The key in :data:`REGISTRY` and the ``method`` of ``estimate_orientation``.
    params_type : type
        The method's Params dataclass (a :class:`~inertia.orientation._params.MethodParams`).
    run : callable
        ``run(gyr, acc, mag, rate, params) -> BatchResult``: the method over one run of finite samples (``gyr``
        rad/s ``(n, 3)`` or ``None`` when not needed, ``acc`` m/s^2 ``(n, 3)``, ``mag`` ``(n, 3)`` or ``None``).
    make_online : callable or None
        ``make_online(rate, params, use_mag) -> filter``; ``None`` when the method has no online filter.
    needs_gyr, uses_mag : bool
        Whether the method reads the gyroscope / can use a magnetometer.
    step_check : callable or None
        ``step_check(params, rate)`` raises :class:`ValidationError` when the method's own correction step is
        more than half a turn per sample (Madgwick's ``2 beta / rate``).
    doc : str
        One line on what the method is.
    """

    name: str
    params_type: type[MethodParams]
    run: Callable[[Array | None, Array, Array | None, float, Any], BatchResult]
    make_online: Callable[[float, Any, bool], Any] | None
    needs_gyr: bool
    uses_mag: bool
    step_check: Callable[[Any, float], None] | None
    doc: str

    def params(self, params: MethodParams | Mapping[str, Any] | None = None) -> MethodParams:
        """``params`` as this method's Params (an instance as it is; a mapping, our or the library's names, checked;
        ``None``: the defaults)."""
        return self.params_type.coerce(params)

    def batch(self, gyr: Array | None, acc: Array, mag: Array | None, rate: float,
              params: MethodParams | Mapping[str, Any] | None = None) -> BatchResult:
        """Run the method over one run of finite samples (no gap handling: see
        :func:`~inertia.orientation.api.run_batch`); returns every output it has."""
        return self.run(gyr, acc, mag, rate, self.params(params))

    def online(self, rate: float, params: MethodParams | Mapping[str, Any] | None = None, *,
               use_mag: bool = True) -> Any:
        """The method's online filter at ``rate`` Hz; :class:`ValidationError` if it has none."""
        if self.make_online is None:
            online = ", ".join(k for k, m in REGISTRY.items() if m.make_online is not None)
            raise ValidationError(f"no online filter {self.name!r}; online methods: {online}")
        return self.make_online(rate, self.params(params), use_mag)


def _vqf(gyr: Array | None, acc: Array, mag: Array | None, rate: float, p: Any) -> BatchResult:
    return vqf_batch(gyr, acc, mag, rate, params=p)  # type: ignore[arg-type]


def _madgwick(gyr: Array | None, acc: Array, mag: Array | None, rate: float, p: Any) -> BatchResult:
    if p.backend == "ahrs":
        return BatchResult(quat=madgwick_ahrs(gyr, acc, mag, rate, p.beta))  # type: ignore[arg-type]
    return BatchResult(quat=madgwick_batch(gyr, acc, mag, rate, p.beta, variant=p.variant))  # type: ignore[arg-type]


def _madgwick_step(p: Any, rate: float) -> None:
    step = 2.0 * p.beta / rate
    if not step <= np.pi:
        raise ValidationError(f"madgwick: beta={p.beta!r} rad/s at {rate:g} Hz corrects by up to {step:.3g} rad per "
                              "sample (more than half a turn); lower beta or check the stream's rate")


def _tilt(gyr: Array | None, acc: Array, mag: Array | None, rate: float, p: Any) -> BatchResult:
    from inertia.orientation.methods.inclination import tilt_quaternions

    return BatchResult(quat=tilt_quaternions(acc))


REGISTRY: dict[str, OrientationMethod] = {m.name: m for m in (
    OrientationMethod("vqf", VQFParams, _vqf, lambda rate, p, use_mag: VQFFilter(rate, p, use_mag=use_mag),
                      needs_gyr=True, uses_mag=True, step_check=None,
                      doc="VQF (Laidig & Seel 2023), online or offline (``offline=True``), through the vqf package"),
    OrientationMethod("madgwick", MadgwickParams, _madgwick,
                      lambda rate, p, use_mag: MadgwickFilter(rate, p, use_mag=use_mag),
                      needs_gyr=True, uses_mag=True, step_check=_madgwick_step,
                      doc="Madgwick gradient descent (our vectorised port, ``variant``; or ``backend='ahrs'``)"),
    OrientationMethod("accel_inclination", TiltParams, _tilt, None, needs_gyr=False, uses_mag=False,
                      step_check=None, doc="accelerometer-only tilt (thesis eqs. 2.5-2.7), Z up, no heading"),
)}
"""Every orientation method by name."""


def get_method(name: str) -> OrientationMethod:
    """The method ``name`` of :data:`REGISTRY`; :class:`ValidationError` listing the known ones otherwise."""
    m = REGISTRY.get(name) if isinstance(name, str) else None
    if m is None:
        raise ValidationError(f"unknown orientation method {name!r}; known: {', '.join(REGISTRY)}")
    return m
