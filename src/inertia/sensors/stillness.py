"""Noise statistics of still segments of real (or virtual) IMU data: bias, std, noise density, Allan deviation.

- :func:`still_runs` cuts a boolean mask (e.g. BROAD's ``~movement``) into contiguous runs;
- :func:`detect_still` finds still samples from the data (moving-window std of the gyroscope norm and of the
  accelerometer norm below thresholds) for recordings without a rest annotation;
- :func:`allan_deviation`: overlapping Allan deviation (IEEE Std 952 estimator) from cumulative sums,
  vectorised over axes (written here rather than adding ``allantools`` as a dependency for ~15 lines; the test
  checks it against the closed form for white noise, and against ``allantools`` when that is installed);
- :func:`noise_statistics`: per-axis statistics of one channel over its still runs, aggregated as the median
  over runs (each run's own mean removed, so pose changes between runs do not count as noise).

Conventions (same as :mod:`inertia.sensors.noise`): ``noise_density`` is the one-sided amplitude spectral
density (unit/√Hz), estimated as ``sqrt(median Welch PSD)`` over ``band`` Hz (default 1-20 Hz); for white noise
``std = density · √(rate/2)`` and ``ADEV(τ) = density / √(2τ)``. ``bias_instability`` is the minimum of the Allan
deviation divided by 0.664 (the flicker-floor factor of IEEE 952).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import welch

from inertia.core.errors import ValidationError
from inertia.core.masks import runs
from inertia.core.results import ResultMixin

__all__ = [
    "DEFAULT_TAUS",
    "NoiseStatistics",
    "allan_deviation",
    "detect_still",
    "noise_statistics",
    "still_runs",
]

DEFAULT_TAUS = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0])
"""Averaging times (s) at which Allan deviations are reported."""


def still_runs(mask: ArrayLike, *, min_length: int = 1) -> list[tuple[int, int]]:
    """Contiguous runs ``[start, stop)`` of True in a boolean ``mask`` (``(n,)``), at least ``min_length`` long."""
    return runs(mask, min_length=min_length)


def _moving_std(x: NDArray[np.float64], w: int) -> NDArray[np.float64]:
    c1 = np.cumsum(np.concatenate([[0.0], x]))
    c2 = np.cumsum(np.concatenate([[0.0], x * x]))
    n = x.size
    half = w // 2
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) - half + w, 0, n)
    cnt = hi - lo
    mean = (c1[hi] - c1[lo]) / cnt
    var = (c2[hi] - c2[lo]) / cnt - mean**2
    return np.sqrt(np.maximum(var, 0.0))


def detect_still(
    gyr: ArrayLike,
    acc: ArrayLike,
    rate: float,
    *,
    window_s: float = 1.0,
    gyr_threshold: float = 0.02,
    acc_threshold: float = 0.1,
    gyr_norm_threshold: float = 0.1,
) -> NDArray[np.bool_]:
    """Still samples: in a centred ``window_s`` window the std of ``|gyr|`` (rad/s) is below ``gyr_threshold``,
    the std of ``|acc|`` (m/s²) below ``acc_threshold``, and ``|gyr|`` itself below ``gyr_norm_threshold``.

    Thresholds default to a few times BROAD's rest noise (gyr std ~ 0.003 rad/s, acc ~ 0.05 m/s²)."""
    g = np.linalg.norm(np.asarray(gyr, dtype=np.float64), axis=1)
    a = np.linalg.norm(np.asarray(acc, dtype=np.float64), axis=1)
    if g.shape != a.shape:
        raise ValidationError("gyr and acc must have the same number of samples")
    w = max(2, round(window_s * rate))
    ok = np.isfinite(g) & np.isfinite(a)
    g0, a0 = np.nan_to_num(g), np.nan_to_num(a)
    return ok & (_moving_std(g0, w) < gyr_threshold) & (_moving_std(a0, w) < acc_threshold) & (g0 < gyr_norm_threshold)


def allan_deviation(x: ArrayLike, rate: float, taus: ArrayLike | None = None
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Overlapping Allan deviation of ``x`` (``(n,)`` or ``(n, k)`` at ``rate`` Hz; a rate signal such as a
    gyroscope's) at averaging times ``taus`` (s; default :data:`DEFAULT_TAUS`).

    Returns ``(taus (m,), adev (m,) or (m, k))``; taus are rounded to whole samples, and those that need more than
    ``n/3`` samples (or fewer than one) give NaN.
    """
    y = np.asarray(x, dtype=np.float64)
    scalar = y.ndim == 1
    if scalar:
        y = y[:, None]
    n = y.shape[0]
    t = DEFAULT_TAUS if taus is None else np.asarray(taus, dtype=np.float64)
    ms = np.round(t * rate).astype(int)
    theta = np.concatenate([np.zeros((1, y.shape[1])), np.cumsum(y, axis=0)]) / rate  # integrated signal
    out = np.full((t.size, y.shape[1]), np.nan)
    for i, m in enumerate(ms):
        if m < 1 or 2 * m >= n or m > n // 3:
            continue
        tau = m / rate
        d = theta[2 * m:] - 2.0 * theta[m:-m] + theta[: -2 * m]
        out[i] = np.sqrt(np.mean(d * d, axis=0) / (2.0 * tau * tau))
    taus_out = ms / rate
    return taus_out, (out[:, 0] if scalar else out)


@dataclass
class NoiseStatistics(ResultMixin):
    """Still-segment statistics of one channel, per axis (lists of length k), in the channel's unit.

    ``mean``: median over runs of the run mean (the bias, plus gravity/Earth field for acc/mag);
    ``std``: median over runs of the run std; ``noise_density`` (unit/√Hz); ``adev`` at ``taus`` (s);
    ``bias_instability`` (min ADEV / 0.664); ``runs``/``samples``/``duration_s``: what was used.
    """

    unit: str
    rate: float
    runs: int
    samples: int
    duration_s: float
    mean: list[float]
    std: list[float]
    noise_density: list[float]
    taus: list[float]
    adev: list[list[float]]
    bias_instability: list[float]
    extra: dict[str, Any] = field(default_factory=dict)


def _clean(o: Any) -> Any:
    if isinstance(o, float) and not np.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, np.generic):
        return _clean(o.item())
    return o


def noise_statistics(
    signal: ArrayLike,
    rate: float,
    mask: ArrayLike | None = None,
    *,
    unit: str = "",
    min_duration_s: float = 5.0,
    band: tuple[float, float] = (1.0, 20.0),
    taus: ArrayLike | None = None,
) -> NoiseStatistics:
    """Noise statistics of ``signal`` (``(n, k)`` at ``rate`` Hz) over the still runs of ``mask`` (``(n,)`` bool;
    default: all samples) lasting at least ``min_duration_s`` (see the module docstring).

    Runs containing NaN are cut at the NaN. Raises :class:`ValidationError` when no run is long enough.
    """
    y = np.asarray(signal, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    m = np.ones(y.shape[0], dtype=bool) if mask is None else np.asarray(mask, dtype=bool).ravel()
    if m.shape[0] != y.shape[0]:
        raise ValidationError(f"mask has {m.shape[0]} samples, signal {y.shape[0]}")
    m = m & np.all(np.isfinite(y), axis=1)
    runs = still_runs(m, min_length=max(4, int(np.ceil(min_duration_s * rate))))
    if not runs:
        raise ValidationError(f"no still run of at least {min_duration_s} s in the mask")
    t = DEFAULT_TAUS if taus is None else np.asarray(taus, dtype=np.float64)
    means, stds, dens, adevs = [], [], [], []
    hi = min(band[1], 0.45 * rate)
    for a, b in runs:
        seg = y[a:b]
        means.append(seg.mean(axis=0))
        stds.append(seg.std(axis=0, ddof=1))
        nper = min(seg.shape[0], int(2 ** np.floor(np.log2(max(8.0, 4.0 * rate)))))
        f, p = welch(seg, fs=rate, nperseg=nper, axis=0, detrend="constant")
        sel = (f >= band[0]) & (f <= hi)
        dens.append(np.sqrt(np.median(p[sel], axis=0)) if sel.any() else np.full(seg.shape[1], np.nan))
        taus_out, ad = allan_deviation(seg, rate, t)
        adevs.append(ad)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # taus longer than every run: NaN, documented
        adev = np.nanmedian(np.stack(adevs), axis=0) if len(adevs) > 1 else adevs[0]
        bi = np.nanmin(np.where(np.isfinite(adev), adev, np.inf), axis=0) / 0.664
    n_samp = int(sum(b - a for a, b in runs))
    return NoiseStatistics(
        unit=unit, rate=float(rate), runs=len(runs), samples=n_samp, duration_s=n_samp / rate,
        mean=np.median(np.stack(means), axis=0).tolist(), std=np.median(np.stack(stds), axis=0).tolist(),
        noise_density=np.median(np.stack(dens), axis=0).tolist(), taus=taus_out.tolist(),
        adev=adev.tolist(), bias_instability=bi.tolist(),
    )
