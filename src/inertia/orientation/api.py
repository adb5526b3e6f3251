"""One orientation API over the project's :class:`~inertia.core.stream.SensorStream`.

``estimate_orientation(stream, method=..., params=...)`` reads ``<sensor>.gyr``, ``<sensor>.acc`` and (optionally)
``<sensor>.mag``, checks their units at the boundary (converted to SI; a gyroscope in deg/s or an accelerometer in g
that is declared as rad/s or m/s^2 is refused with a :class:`UnitError`, see
:func:`inertia.core.units.check_plausible`), runs the method of :data:`~inertia.orientation.registry.REGISTRY` and
returns a stream with ``<sensor>.quat`` (kind ``quat``, sensor-to-earth ``[w, x, y, z]``) and every other output the
method has (see :data:`OUTPUT_CHANNELS`; vqf: bias, rest and magnetic disturbance; Madgwick and the inclination have
none):

==========================  ===============================================  ===============================
method                      what                                             frame of ``<sensor>.quat``
==========================  ===============================================  ===============================
``"vqf"`` (default)         VQF, online (``offline=False``) or offline       ``"ENU"`` (9D) / ``"world"`` (6D)
                            (:class:`~inertia.orientation.methods.vqf.VQFParams`)
``"madgwick"``              Madgwick gradient descent (``beta``, ``variant``,  ``"ENU"`` (9D) / ``"world"`` (6D)
                            ``backend`` "numpy" or "ahrs")
``"accel_inclination"``     accelerometer-only tilt (thesis eqs. 2.5-2.7)    ``"world"`` (Z up, no heading)
==========================  ===============================================  ===============================

``"world"`` here means Z up with an unobservable heading: compare such estimates on inclination only.
The output's metadata says ``method``, ``params``, ``reference_frame`` and ``heading_observable``.

NaN input samples are never filled: the filter runs on each run of finite samples separately (restarting after a
gap), the output is NaN over the gap (a mask output such as ``<sensor>.rest`` reads False there), an
:class:`InertiaWarning` names the sample ranges and ``metadata["input_nan_ranges"]`` lists them. A finite sample
beyond any sensor's range (:data:`inertia.core.units.PHYSICAL_MAX`, e.g. ``|ω| > 1000 rad/s``) is corrupt, not a
measurement: it is a gap too (``metadata["input_implausible_ranges"]``). ``metadata["output_nan_ranges"]`` lists
every NaN range of the result, and a NaN the filter produced from finite input is warned about as well.

:func:`run_batch` is the same gap handling on plain arrays (the benchmark's entry).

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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import InertiaWarning, ValidationError
from inertia.core.masks import runs
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, SensorStream
from inertia.core.units import PHYSICAL_MAX, check_gyro_still, check_plausible
from inertia.orientation._params import MethodParams, Param, check_params, check_rate
from inertia.orientation.methods._result import BatchResult
from inertia.orientation.registry import REGISTRY, OrientationMethod, get_method

__all__ = ["METHODS", "METHOD_PARAMS", "OUTPUT_CHANNELS", "SHORTHANDS", "Gaps", "estimate_orientation",
           "imu_arrays", "method_params", "run_batch"]

METHODS = tuple(REGISTRY)
METHOD_PARAMS: dict[str, dict[str, Param]] = {k: dict(m.params_type.SPEC) for k, m in REGISTRY.items()}
"""The parameters each method accepts (our names; a wrapped library's names are accepted too), from the registry."""
SHORTHANDS: dict[str, str] = {"offline": "vqf", "beta": "madgwick", "variant": "madgwick", "backend": "madgwick"}
"""Keywords of :func:`estimate_orientation` that are shorthands for one method's parameter (name -> method)."""

OUTPUT_CHANNELS: dict[str, tuple[str, str, str, str]] = {
    "quat": ("quat", "1", "", "sensor-to-earth [w, x, y, z] (frame: see the module table)"),
    "quat_6d": ("quat", "1", "world", "vqf 9D runs: the 6D estimate beside the 9D one (Z up, heading unobservable)"),
    "gyr_bias": ("other", "rad/s", "sensor", "vqf: gyroscope bias estimate (n, 3)"),
    "gyr_bias_sigma": ("other", "rad/s", "none", "vqf: uncertainty (std) of the bias estimate (n,)"),
    "rest": ("mask", "1", "none", "vqf: rest detected (False over input gaps)"),
    "mag_disturbed": ("mask", "1", "none", "vqf 9D: magnetic disturbance detected (False over input gaps)"),
    "heading_delta": ("angle", "rad", "none", "vqf 9D: heading of the 9D minus the 6D estimate"),
}
"""Output channel ``<sensor>.<field>`` per :class:`BatchResult` field: ``(kind, unit, frame, what)``."""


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


@dataclass(frozen=True)
class _Input:
    """One input channel in SI: ``data`` (n, 3) float64 as given, ``c`` the same C-contiguous (what vqf needs; the
    checks run on ``data``, whose layout, often the reader's column-major one, suits them), its ``unit`` and its
    squared row norms ``sq`` (computed once; NaN for a row with a NaN, inf for a non-finite or overflowing row).

    The checks compare squared norms with squared limits, which needs no square root and no overflow-safe norm:
    a finite row whose square overflows is beyond every limit of :data:`PHYSICAL_MAX` (all below 1e150) either way.
    Only the gyroscope's norms themselves are needed (the rest-rate bound), as ``norms``."""

    name: str
    data: NDArray[np.float64]
    unit: str
    sq: NDArray[np.float64]
    c: NDArray[np.float64]

    @property
    def norms(self) -> NDArray[np.float64]:
        """Row norms (NaN/inf where ``sq`` is): the square root of ``sq`` (rows under 1e-154 underflow to 0)."""
        return np.sqrt(self.sq)


def _sq_norms(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Squared row norms of ``x`` (n, 3), summed in the order (x0² + x1²) + x2²: squares in one contiguous pass,
    then columns added, three times faster than squaring strided columns (and than einsum over the short rows of a
    C-contiguous channel), and the same sums whatever the layout."""
    with np.errstate(over="ignore", invalid="ignore"):  # a huge row overflows to inf: beyond every limit anyway
        y = np.square(x)
        sq = y[:, 0] + y[:, 1]
        sq += y[:, 2]
    return sq


def _inputs(stream: SensorStream, sensor: str, need_gyr: bool, use_mag: bool) -> dict[str, _Input]:
    """The channels the method reads, units converted and checked (:func:`check_plausible`)."""
    out: dict[str, _Input] = {}
    for q, unit, need in (("gyr", "rad/s", need_gyr), ("acc", "m/s^2", True), ("mag", None, use_mag)):
        name = f"{sensor}.{q}"
        if name not in stream:
            if need and q != "mag":
                raise ValidationError(f"estimate_orientation needs channel {name!r}; the stream has "
                                      f"{', '.join(stream.channel_names)}")
            continue
        if not need:
            continue
        ch = stream.channel(name).to_si()
        if ch.width != 3:
            raise ValidationError(f"{name} must have 3 components, has {ch.width}")
        if unit is not None and ch.unit != unit:
            raise ValidationError(f"{name} has unit {ch.unit!r}; expected {unit!r} (or one convertible to it)")
        x = np.asarray(ch.data, dtype=np.float64)
        sq = _sq_norms(x)
        check_plausible(x, ch.unit, name=name, sq_norms=sq)
        out[q] = _Input(name, x, ch.unit, sq, np.ascontiguousarray(x))
    return out


def imu_arrays(
    stream: SensorStream, sensor: str, *, need_gyr: bool = True, use_mag: bool = True
) -> tuple[NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64] | None]:
    """``(gyr rad/s, acc m/s^2, mag or None)`` of ``sensor`` as ``(n, 3)`` arrays, units converted and checked."""
    ins = _inputs(stream, sensor, need_gyr, use_mag)
    return (None if "gyr" not in ins else ins["gyr"].data, ins["acc"].data,
            None if "mag" not in ins else ins["mag"].data)


def method_params(method: str, params: MethodParams | Mapping[str, Any] | None = None,
                  **shorthands: Any) -> MethodParams:
    """The Params of ``method`` from ``params`` (its Params instance, or a mapping of our or the wrapped library's
    names) and the :data:`SHORTHANDS` keywords.

    A shorthand of another method is ignored at its default and refused otherwise; one of this method is refused
    when ``params`` gives the same parameter too (unless the shorthand is at its default).
    """
    m = get_method(method)
    if isinstance(params, MethodParams):
        given = m.params(params).to_dict()
    else:
        if params is not None and not isinstance(params, Mapping):
            raise ValidationError(f"params must be a mapping of parameter names to values or a "
                                  f"{m.params_type.__name__}, got {type(params).__name__}")
        given = check_params(m.params_type.SPEC, params, owner=method)
    for name, value in shorthands.items():
        owner = SHORTHANDS.get(name)
        if owner is None:
            raise ValidationError(f"estimate_orientation: unknown keyword {name!r}; shorthands: "
                                  f"{', '.join(SHORTHANDS)}; every other parameter goes in params=")
        default = REGISTRY[owner].params_type.SPEC[name].default
        is_default = isinstance(value, type(default)) and value == default
        if owner != method:
            if not is_default:
                raise ValidationError(f"{name}={value!r} applies to method {owner!r}, not {method!r}")
        elif name not in given:
            given[name] = value
        elif not is_default and value != given[name]:
            raise ValidationError(f"{method}: {name} given twice (keyword {value!r}, params {given[name]!r})")
    return m.params_type(**given)


def _fmt(ranges: list[tuple[int, int]]) -> str:
    return ", ".join(f"{a}-{b - 1}" for a, b in ranges)


@dataclass(frozen=True, eq=False)
class Gaps(ResultMixin):
    """The input samples a method did not use: ``nonfinite`` (NaN/inf) and ``implausible`` (finite but beyond any
    sensor's range, :data:`inertia.core.units.PHYSICAL_MAX`), ``(n,)`` bool masks; ``output_nan`` marks every NaN
    row of the result's ``quat``."""

    nonfinite: NDArray[np.bool_]
    implausible: NDArray[np.bool_]
    output_nan: NDArray[np.bool_]

    def ranges(self) -> dict[str, list[list[int]]]:
        """``input_nan_ranges``, ``input_implausible_ranges``, ``output_nan_ranges`` as ``[start, stop)`` lists."""
        return {"input_nan_ranges": _ranges(self.nonfinite), "input_implausible_ranges": _ranges(self.implausible),
                "output_nan_ranges": _ranges(self.output_nan)}


def _ranges(mask: NDArray[np.bool_]) -> list[list[int]]:
    return [list(r) for r in runs(mask)] if mask.any() else []


def _scan(ins: dict[str, _Input], n: int, sensor: str) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Non-finite and implausible rows over every input; warns once naming the sample ranges of each."""
    nonfinite, implausible = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    notes: list[str] = []
    for q, x in ins.items():
        lim = PHYSICAL_MAX.get(x.unit, np.inf)
        lim2 = lim * lim
        if x.sq.max() <= lim2:  # the common case: every row finite and plausible (a NaN fails the comparison)
            continue
        odd = ~np.isfinite(x.sq)  # a non-finite entry, or a finite row whose square overflows (implausible then)
        nf = np.zeros(n, dtype=bool)
        if odd.any():
            nf[odd] = ~np.all(np.isfinite(x.data[odd]), axis=1)
        ip = (x.sq > lim2) & ~nf
        nonfinite |= nf
        implausible |= ip
        if nf.any():
            notes.append(f"{sensor}.{q} NaN/inf at samples {_fmt(runs(nf))}")
        if ip.any():
            notes.append(f"{sensor}.{q} beyond any sensor's range (norm > {lim:g} {x.unit}) at samples "
                         f"{_fmt(runs(ip))}")
    if notes:
        warnings.warn(f"{sensor}: input samples not used ({'; '.join(notes)}); the output is NaN there and the "
                      "filter restarts after each gap", InertiaWarning, stacklevel=4)
    return nonfinite, implausible


def _check_steps(m: OrientationMethod, p: MethodParams, gyr: _Input | None, bad: NDArray[np.bool_],
                 rate: float) -> None:
    """Refuse a rate at which a typical sample turns by more than half a turn (pi rad): no filter integrates that."""
    if gyr is not None:
        sq = gyr.sq if not bad.any() else gyr.sq[~bad]
        half_turn = 0.5 * np.pi * rate
        if sq.size and not np.count_nonzero(sq <= half_turn * half_turn) > sq.size // 2:  # else surely fine
            turn = float(np.sqrt(np.median(sq))) / rate
            if not turn <= np.pi:
                raise ValidationError(
                    f"at {rate:g} Hz the gyroscope turns by a median {turn:.3g} rad between two samples (more than "
                    "half a turn): no orientation filter can integrate that; check the stream's rate")
    if m.step_check is not None:
        m.step_check(p, rate)


def _outputs(m: OrientationMethod, nine_d: bool) -> dict[str, tuple[tuple[int, ...], Any]]:
    """The :class:`BatchResult` fields ``m`` fills, with their row shape and dtype (for assembling runs)."""
    shapes = {"quat": ((4,), np.float64), "quat_6d": ((4,), np.float64), "gyr_bias": ((3,), np.float64),
              "gyr_bias_sigma": ((), np.float64), "rest": ((), np.bool_), "mag_disturbed": ((), np.bool_),
              "heading_delta": ((), np.float64)}
    names = ("quat",) if m.name != "vqf" else tuple(shapes) if nine_d else ("quat", "quat_6d", "gyr_bias",
                                                                             "gyr_bias_sigma", "rest")
    return {k: shapes[k] for k in names}


def _run_runs(m: OrientationMethod, p: MethodParams, ins: dict[str, _Input], bad: NDArray[np.bool_],
              rate: float, n: int) -> BatchResult:
    """The method over each run of usable samples (restarting after each gap), assembled over all ``n`` samples:
    NaN (masks: False) over the gaps."""
    gyr, acc, mag = (ins[q].c if q in ins else None for q in ("gyr", "acc", "mag"))
    if not bad.any():
        return m.run(gyr, acc, mag, rate, p)
    full = {k: np.full((n, *shape), False if dt is np.bool_ else np.nan, dtype=dt)
            for k, (shape, dt) in _outputs(m, mag is not None).items()}
    for lo, hi in runs(~bad):
        part = m.run(None if gyr is None else gyr[lo:hi], acc[lo:hi], None if mag is None else mag[lo:hi], rate, p)
        for k, arr in part.outputs().items():
            if k in full:
                full[k][lo:hi] = arr
    return BatchResult(**full)


def _run_checked(m: OrientationMethod, p: MethodParams, ins: dict[str, _Input], rate: float, n: int, sensor: str,
                 still_check: bool) -> tuple[BatchResult, Gaps]:
    nonfinite, implausible = _scan(ins, n, sensor)
    bad = nonfinite | implausible
    gyr = ins.get("gyr")
    _check_steps(m, p, gyr, bad, rate)
    if still_check and gyr is not None:
        clean = not bad.any()
        g = gyr.data if clean else np.where(bad[:, None], np.nan, gyr.data)
        check_gyro_still(g, "rad/s", rate=rate, acc=ins["acc"].data, name=gyr.name, quick=True,
                         gyr_norms=gyr.norms if clean else None)
    res = _run_runs(m, p, ins, bad, rate, n)
    out_nan = _nan_rows(res.quat)
    produced = out_nan & ~bad
    if produced.any():
        warnings.warn(f"{sensor}: {m.name} gave NaN from finite input at samples {_fmt(runs(produced))} (the filter "
                      "diverged); those samples are NaN in the output", InertiaWarning, stacklevel=3)
    return res, Gaps(nonfinite, implausible, out_nan)


_ONES4 = np.ones(4)


def _nan_rows(q: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Rows of ``q`` (n, 4) with a non-finite entry: from the row sums (one matrix-vector product, far faster than
    a reduction along the short axis), checked entry by entry only where a sum is not finite."""
    if np.isfinite(np.sum(q)):  # the common case, one pairwise sum: no NaN or inf entry (their sum is not finite)
        return np.zeros(q.shape[0], dtype=bool)
    odd = ~np.isfinite(q @ _ONES4)
    if odd.any():
        odd[odd] = ~np.all(np.isfinite(q[odd]), axis=1)
    return odd


def run_batch(
    method: str,
    gyr: ArrayLike | None,
    acc: ArrayLike,
    mag: ArrayLike | None,
    rate: float,
    params: MethodParams | Mapping[str, Any] | None = None,
    *,
    mag_unit: str = "a.u.",
    name: str = "imu",
) -> tuple[BatchResult, Gaps]:
    """Run ``method`` over plain arrays with :func:`estimate_orientation`'s gap handling (no unit conversion).

    Parameters
    ----------
    method : str
        A key of :data:`~inertia.orientation.registry.REGISTRY`.
    gyr, acc : array_like, shape (n, 3)
        Angular rate (rad/s; ``None`` for ``accel_inclination``) and specific force (m/s^2).
    mag : array_like, shape (n, 3), or None
        Magnetic field in ``mag_unit`` (``None``: 6D).
    rate : float
        Sampling rate, Hz.
    params : the method's Params or a mapping, optional
    name : str
        The sensor named in warnings.

    Returns
    -------
    (BatchResult, Gaps)
        Every output over all ``n`` samples (NaN over gaps, the filter restarted after each), and the gaps.
    """
    m = get_method(method)
    p = m.params(params)
    rate = check_rate(rate, owner=method)
    ins: dict[str, _Input] = {}
    for q, x, unit in (("gyr", gyr, "rad/s"), ("acc", acc, "m/s^2"), ("mag", mag, mag_unit)):
        if x is None or (q == "gyr" and not m.needs_gyr) or (q == "mag" and not m.uses_mag):
            continue
        a = np.asarray(x, dtype=np.float64)
        if a.ndim != 2 or a.shape[1:] != (3,):
            raise ValidationError(f"{method}: {q} must have shape (n, 3), got {a.shape}")
        ins[q] = _Input(f"{name}.{q}", a, unit, _sq_norms(a), np.ascontiguousarray(a))
    if m.needs_gyr and "gyr" not in ins:
        raise ValidationError(f"{method} needs gyr (rad/s)")
    n = ins["acc"].data.shape[0]
    if any(x.data.shape[0] != n for x in ins.values()):
        raise ValidationError(f"{method}: gyr, acc (and mag) must have the same number of samples")
    if n == 0:
        raise ValidationError(f"{method}: the input has no samples")
    return _run_checked(m, p, ins, rate, n, name, still_check=False)


def estimate_orientation(
    stream: SensorStream,
    method: str = "vqf",
    *,
    sensor: str | None = None,
    use_mag: bool = True,
    params: MethodParams | Mapping[str, Any] | None = None,
    **shorthands: Any,
) -> SensorStream:
    """Estimate the orientation of ``sensor`` (default: the only sensor with .gyr and .acc) of a regular stream.

    Parameters
    ----------
    stream : SensorStream
        A regular stream with ``<sensor>.gyr``, ``<sensor>.acc`` and optionally ``<sensor>.mag`` (any units
        convertible to rad/s, m/s^2 and uT or ``a.u.``).
    method : str
        A key of :data:`~inertia.orientation.registry.REGISTRY` (see the module table).
    sensor : str, optional
        The sensor to estimate.
    use_mag : bool
        9D when the stream has ``<sensor>.mag`` (default), else 6D.
    params : the method's Params dataclass or a mapping, optional
        E.g. ``VQFParams(tau_acc=1.5)``, ``{"tau_acc": 1.5}`` or vqf's own ``{"tauAcc": 1.5}``;
        ``{"beta": 0.12, "variant": "fixed"}`` for madgwick. Default: the method's defaults.
    **shorthands
        ``offline`` (vqf), ``beta`` (rad/s), ``variant`` and ``backend`` (madgwick): shorthands for the same
        entries of ``params``. A shorthand of another method is ignored at its default value and refused
        otherwise (so one call site can pass them all, as the CLI does).

    Returns
    -------
    SensorStream
        ``<sensor>.quat`` and the method's other outputs (:data:`OUTPUT_CHANNELS`: vqf adds ``<sensor>.gyr_bias``
        rad/s, ``<sensor>.gyr_bias_sigma`` rad/s, ``<sensor>.rest`` mask, and for 9D ``<sensor>.quat_6d``,
        ``<sensor>.mag_disturbed`` mask and ``<sensor>.heading_delta`` rad; Madgwick and ``accel_inclination``
        have none). ``metadata``: ``method``, ``params`` (every parameter, our names), ``reference_frame``,
        ``heading_observable``, ``dimensions``, the gap ranges (see the module docstring) and ``outputs``.

    Raises
    ------
    ValidationError
        Unknown method or parameter, a parameter out of range, an empty or irregular stream, a rate too low for
        the motion (more than half a turn per sample), a missing channel.
    UnitError
        A channel whose magnitude contradicts its declared unit (:func:`inertia.core.units.check_plausible`).
    """
    p = method_params(method, params, **shorthands)
    m = REGISTRY[method]
    if stream.rate is None:
        raise ValidationError("estimate_orientation needs a regular stream (rate set): resample it first "
                              "(stream.resample(RATE_HZ), CLI --resample HZ)")
    if stream.n == 0:
        raise ValidationError("estimate_orientation: the stream has no samples (n = 0); nothing to estimate")
    sensor = _find_sensor(stream, sensor)
    ins = _inputs(stream, sensor, m.needs_gyr, use_mag and m.uses_mag)
    res, gaps = _run_checked(m, p, ins, float(stream.rate), stream.n, sensor, still_check=True)
    nine_d = "mag" in ins
    frame = "ENU" if nine_d else "world"
    channels: dict[str, Channel] = {}
    for k, arr in res.outputs().items():
        if k == "quat_6d" and not nine_d:
            continue  # the same as quat
        kind, unit, ch_frame, _ = OUTPUT_CHANNELS[k]
        if arr.flags.writeable:
            arr.setflags(write=False)  # ours (the method's fresh output): the channel keeps it without a copy
        channels[f"{sensor}.{k}"] = Channel(arr, unit, frame=ch_frame or frame, kind=kind)
    meta: dict[str, Any] = {"source": stream.metadata.get("source"), "sensor": sensor, "method": method,
                            "params": p.to_dict(), "reference_frame": frame, "heading_observable": nine_d,
                            "dimensions": "9D" if nine_d else "6D", **gaps.ranges(),
                            "convention": "[w, x, y, z] sensor-to-earth, Hamilton",
                            "outputs": {name: OUTPUT_CHANNELS[name.split(".", 1)[1]][3] for name in channels}}
    # replace() keeps the input's time axis (validated when the stream was built) without checking it again
    return stream.replace(channels=channels, metadata=meta)
