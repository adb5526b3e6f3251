"""One orientation API over the project's :class:`~inertia.core.stream.SensorStream`.

``estimate_orientation(stream, method=...)`` reads ``<sensor>.gyr``, ``<sensor>.acc`` and (optionally) ``<sensor>.mag``,
checks their units at the boundary (converted to SI; a gyroscope in deg/s or an accelerometer in g that is declared
as rad/s or m/s^2 is refused with a :class:`UnitError`, see :func:`inertia.core.units.check_plausible`), and returns
a stream with one channel ``<sensor>.quat`` (kind ``quat``, sensor-to-earth ``[w, x, y, z]``):

==========================  ===============================================  ===============================
method                      what                                             frame of ``<sensor>.quat``
==========================  ===============================================  ===============================
``"vqf"`` (default)         VQF, online (``offline=False``) or offline       ``"ENU"`` (9D) / ``"world"`` (6D)
``"madgwick"``              Madgwick gradient descent (``beta``, ``variant``,  ``"ENU"`` (9D) / ``"world"`` (6D)
                            ``backend`` "numpy" or "ahrs")
``"accel_inclination"``     accelerometer-only tilt (thesis eqs. 2.5-2.7)    ``"world"`` (Z up, no heading)
==========================  ===============================================  ===============================

``"world"`` here means Z up with an unobservable heading: compare such estimates on inclination only.
The output's metadata says ``method``, ``params``, ``reference_frame`` and ``heading_observable``.

NaN input samples are never filled: the filter runs on each run of finite samples separately (restarting after a
gap), the output is NaN over the gap, an :class:`InertiaWarning` names the sample ranges and
``metadata["input_nan_ranges"]`` lists them. A finite sample beyond any sensor's range
(:data:`inertia.core.units.PHYSICAL_MAX`, e.g. ``|ω| > 1000 rad/s``) is corrupt, not a measurement: it is a gap
too (``metadata["input_implausible_ranges"]``). ``metadata["output_nan_ranges"]`` lists every NaN range of the result,
and a NaN the filter produced from finite input is warned about as well.

Refused with :class:`ValidationError` before any filter runs: an unknown method or parameter (the message lists the
known ones), a parameter of the wrong type, non-finite or out of range (each method declares its parameters, see
:mod:`inertia.orientation._params`), a stream with no samples or no rate, and a rate at which the gyroscope (or
Madgwick's correction step) turns by more than half a turn between two samples (no filter can integrate that).
A gyroscope whose reading at rest looks like deg/s declared as rad/s is warned about
(:func:`inertia.core.units.check_gyro_still`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import InertiaWarning, ValidationError
from inertia.core.masks import runs
from inertia.core.stream import Channel, SensorStream
from inertia.core.units import PHYSICAL_MAX, beyond_physical_range, check_gyro_still, check_plausible, row_norms
from inertia.orientation._params import Param, check_params
from inertia.orientation.methods.madgwick import MADGWICK_PARAMS, check_madgwick_params
from inertia.orientation.methods.vqf import VQF_PARAMS

__all__ = ["METHODS", "METHOD_PARAMS", "estimate_orientation", "imu_arrays"]

METHODS = ("vqf", "madgwick", "accel_inclination")
METHOD_PARAMS: dict[str, dict[str, Param]] = {
    "vqf": {"offline": Param("offline", "bool", False, doc="offline (forward-backward) vqf"), **VQF_PARAMS},
    "madgwick": MADGWICK_PARAMS,
    "accel_inclination": {},
}
"""The parameters each method accepts (through its keywords or ``params``), checked before the method runs."""
_KEYWORDS = ("offline", "beta", "variant", "backend")  # estimate_orientation's own keywords, each of one method


def _find_sensor(stream: SensorStream, sensor: str | None) -> str:
    if sensor is not None:
        return sensor
    cands = [s for s in stream.sensors if f"{s}.gyr" in stream and f"{s}.acc" in stream]
    if not cands:
        cands = [s for s in stream.sensors if f"{s}.acc" in stream]
    if len(cands) != 1:
        raise ValidationError(
            f"pick the sensor: {'several' if cands else 'no'} sensors with .gyr/.acc channels "
            f"({', '.join(cands) or 'none'}); name one (sensor=NAME, CLI --sensor NAME)"
        )
    return cands[0]


def imu_arrays(
    stream: SensorStream, sensor: str, *, need_gyr: bool = True, use_mag: bool = True
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64] | None]:
    """``(gyr rad/s, acc m/s^2, mag or None)`` of ``sensor`` as ``(n, 3)`` arrays, units converted and checked."""
    out: list[NDArray[np.float64] | None] = []
    for q, unit, need in (("gyr", "rad/s", need_gyr), ("acc", "m/s^2", True), ("mag", None, use_mag)):
        name = f"{sensor}.{q}"
        if name not in stream:
            if need and q != "mag":
                raise ValidationError(f"estimate_orientation needs channel {name!r}; the stream has "
                                      f"{', '.join(stream.channel_names)}")
            out.append(None)
            continue
        if not need:
            out.append(None)
            continue
        ch = stream.channel(name).to_si()
        if ch.width != 3:
            raise ValidationError(f"{name} must have 3 components, has {ch.width}")
        if unit is not None and ch.unit != unit:
            raise ValidationError(f"{name} has unit {ch.unit!r}; expected {unit!r} (or one convertible to it)")
        check_plausible(ch.data, ch.unit, name=name)
        out.append(np.asarray(ch.data, dtype=np.float64))
    return out[0], out[1], out[2]  # type: ignore[return-value]


def _method_params(method: str, params: Mapping[str, Any] | None, keywords: Mapping[str, Any]) -> dict[str, Any]:
    """The method's parameters from ``params`` and the keywords, checked against :data:`METHOD_PARAMS`."""
    if params is not None and not isinstance(params, Mapping):
        raise ValidationError(f"params must be a mapping of parameter names to values, got {type(params).__name__}")
    spec = METHOD_PARAMS[method]
    given = dict(params or {})
    for name, value in keywords.items():
        owner = next(m for m, sp in METHOD_PARAMS.items() if name in sp)
        default = METHOD_PARAMS[owner][name].default
        is_default = isinstance(value, type(default)) and value == default
        if name not in spec:
            if not is_default:
                raise ValidationError(f"{name}={value!r} applies to method {owner!r}, not {method!r}")
        elif name not in given:
            given[name] = value
        elif not is_default:
            raise ValidationError(f"{method}: {name} given twice (keyword {value!r}, params {given[name]!r})")
    checked = check_params(spec, given, owner=method)
    return check_madgwick_params(checked) if method == "madgwick" else checked


def _run(method: str, gyr: NDArray[np.float64] | None, acc: NDArray[np.float64], mag: NDArray[np.float64] | None,
         rate: float, opts: Mapping[str, Any]) -> NDArray[np.float64]:
    if method == "vqf":
        from inertia.orientation.methods.vqf import vqf_batch

        pkg = {k: v for k, v in opts.items() if k != "offline"}
        return vqf_batch(gyr, acc, mag, rate, offline=bool(opts.get("offline", False)), params=pkg)
    if method == "madgwick":
        from inertia.orientation.methods.madgwick import madgwick_ahrs, madgwick_batch

        beta = float(opts.get("beta", 0.1))
        if opts.get("backend", "numpy") == "ahrs":
            return madgwick_ahrs(gyr, acc, mag, rate, beta)
        return madgwick_batch(gyr, acc, mag, rate, beta, variant=str(opts.get("variant", "original_c")))
    from inertia.orientation.methods.inclination import tilt_quaternions

    return tilt_quaternions(acc)


def _fmt(ranges: list[tuple[int, int]]) -> str:
    return ", ".join(f"{a}-{b - 1}" for a, b in ranges)


def _check_steps(method: str, gyr: NDArray[np.float64] | None, use: NDArray[np.bool_], rate: float,
                 opts: Mapping[str, Any]) -> None:
    """Refuse a rate at which a typical sample turns by more than half a turn (pi rad): no filter integrates that."""
    if gyr is not None and use.any():
        turn = float(np.median(row_norms(gyr[use]))) / rate
        if not turn <= np.pi:
            raise ValidationError(
                f"at {rate:g} Hz the gyroscope turns by a median {turn:.3g} rad between two samples (more than half a "
                "turn): no orientation filter can integrate that; check the stream's rate")
    if method == "madgwick":
        step = 2.0 * float(opts.get("beta", 0.1)) / rate
        if not step <= np.pi:
            raise ValidationError(
                f"madgwick: beta={opts.get('beta', 0.1)!r} rad/s at {rate:g} Hz corrects by up to {step:.3g} rad per "
                "sample (more than half a turn); lower beta or check the stream's rate")


def estimate_orientation(
    stream: SensorStream,
    method: str = "vqf",
    *,
    sensor: str | None = None,
    use_mag: bool = True,
    offline: bool = False,
    params: Mapping[str, Any] | None = None,
    beta: float = 0.1,
    variant: str = "original_c",
    backend: str = "numpy",
) -> SensorStream:
    """Estimate the orientation of ``sensor`` (default: the only sensor with .gyr and .acc) of a regular stream.

    ``method``: see the module table. ``use_mag``: 9D when the stream has ``<sensor>.mag`` (default), else 6D.
    ``offline`` and ``params`` (vqf's own parameter names) apply to vqf; ``beta`` (rad/s, default 0.1, Madgwick's
    own default), ``variant`` ("original_c" as BROAD's published figures, or "fixed") and ``backend``
    ("numpy" or "ahrs", the latter fixed-variant only) to madgwick; ``params`` may also carry a method's keyword
    parameters (see :data:`METHOD_PARAMS`). A keyword of another method that differs from its default is refused.
    Returns a stream with ``<sensor>.quat`` (see the module docstring for gaps, NaN and what is refused).

    Raises
    ------
    ValidationError
        Unknown method or parameter, a parameter out of range, an empty or irregular stream, a rate too low for
        the motion (more than half a turn per sample), a missing channel.
    UnitError
        A channel whose magnitude contradicts its declared unit (:func:`inertia.core.units.check_plausible`).
    """
    if method not in METHODS:
        raise ValidationError(f"unknown orientation method {method!r}; known: {', '.join(METHODS)}")
    opts = _method_params(method, params, {"offline": offline, "beta": beta, "variant": variant, "backend": backend})
    if stream.rate is None:
        raise ValidationError("estimate_orientation needs a regular stream (rate set): resample it first "
                              "(stream.resample(RATE_HZ), CLI --resample HZ)")
    if stream.n == 0:
        raise ValidationError("estimate_orientation: the stream has no samples (n = 0); nothing to estimate")
    sensor = _find_sensor(stream, sensor)
    need_gyr = method != "accel_inclination"
    gyr, acc, mag = imu_arrays(stream, sensor, need_gyr=need_gyr, use_mag=use_mag and need_gyr)
    n, rate = stream.n, float(stream.rate)
    nonfinite, implausible = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    notes: list[str] = []
    for q, x in (("gyr", gyr), ("acc", acc), ("mag", mag)):
        if x is None:
            continue
        nf = ~np.all(np.isfinite(x), axis=1)
        unit = stream.channel(f"{sensor}.{q}").to_si().unit
        ip = beyond_physical_range(x, unit)
        nonfinite |= nf
        implausible |= ip
        if nf.any():
            notes.append(f"{sensor}.{q} NaN/inf at samples {_fmt(runs(nf))}")
        if ip.any():
            lim = PHYSICAL_MAX[unit]
            notes.append(f"{sensor}.{q} beyond any sensor's range (norm > {lim:g} {unit}) at samples {_fmt(runs(ip))}")
    bad = nonfinite | implausible
    if notes:
        warnings.warn(f"{sensor}: input samples not used ({'; '.join(notes)}); the output is NaN there and the "
                      "filter restarts after each gap", InertiaWarning, stacklevel=2)
    _check_steps(method, gyr, ~bad, rate, opts)
    if gyr is not None:
        check_gyro_still(np.where(bad[:, None], np.nan, gyr), "rad/s", rate=rate, acc=acc, name=f"{sensor}.gyr")
    quat = np.full((n, 4), np.nan)
    for lo, hi in runs(~bad):
        seg = slice(lo, hi)
        quat[seg] = _run(method, None if gyr is None else gyr[seg], acc[seg], None if mag is None else mag[seg],
                         rate, opts)
    out_nan = ~np.all(np.isfinite(quat), axis=1)
    produced = out_nan & ~bad
    if produced.any():
        warnings.warn(f"{sensor}: {method} gave NaN from finite input at samples {_fmt(runs(produced))} (the filter "
                      "diverged); those samples are NaN in the output", InertiaWarning, stacklevel=2)
    nine_d = mag is not None and method != "accel_inclination"
    frame = "ENU" if nine_d else "world"
    meta: dict[str, Any] = {"source": stream.metadata.get("source"), "sensor": sensor, "method": method}
    if method == "vqf":
        meta["params"] = {"offline": False, **opts}
    elif method == "madgwick":
        meta["params"] = {**{k: p.default for k, p in MADGWICK_PARAMS.items()}, **opts}
    else:
        meta["params"] = {}
    meta.update({"reference_frame": frame, "heading_observable": nine_d, "dimensions": "9D" if nine_d else "6D",
                 "input_nan_ranges": [list(r) for r in runs(nonfinite)],
                 "input_implausible_ranges": [list(r) for r in runs(implausible)],
                 "output_nan_ranges": [list(r) for r in runs(out_nan)],
                 "convention": "[w, x, y, z] sensor-to-earth, Hamilton"})
    ch = Channel(quat, "1", frame=frame, kind="quat")
    return SensorStream(stream.time, {f"{sensor}.quat": ch}, rate=stream.rate, intervals=stream.intervals,
                        metadata=meta)
