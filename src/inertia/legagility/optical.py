"""The optical side of ch. 4.2-4.3: heel-marker amplitudes and speed (eqs. 4.1-4.4) and the correlations of the
heel's height ``z_H`` with θ and of its vertical velocity ``v_H = dz_H/dt`` with ω, after time alignment
(:func:`inertia.orientation.optical.align_time`, the thesis's synchronisation by the maximum correlation). The
thesis reports 0.98-0.99 (z_H vs θ) and 0.93-0.98 (v_H vs ω).

- eq. 4.1 ``A_A(r) = z_H(t_P) - z_H(t_S)``; eq. 4.2 ``A_D(r) = z_H(t_P) - z_H(t_E)``; eq. 4.3 ``A = (A_A + A_D)/2``
  (m); eq. 4.4 ``S(r) = (A_A + A_D) / (t_E - t_S)`` (m/s).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.results import ResultMixin
from inertia.orientation.optical import align_time

__all__ = ["HeelAmplitudes", "OpticalComparison", "compare_optical", "heel_amplitudes"]


@dataclass
class HeelAmplitudes(ResultMixin):
    """Eqs. 4.1-4.4 per repetition: ``A_A``, ``A_D``, ``A`` (m) and ``S`` (m/s)."""

    A_A: list[float] = field(default_factory=list)
    A_D: list[float] = field(default_factory=list)
    A: list[float] = field(default_factory=list)
    S: list[float] = field(default_factory=list)


@dataclass
class OpticalComparison(ResultMixin):
    """Correlations after alignment: ``corr_z_theta`` (z_H vs θ), ``corr_v_omega`` (v_H vs ω); ``lag_s``: the
    inertial stream lags the optical one by this (s)."""

    corr_z_theta: float
    corr_v_omega: float
    lag_s: float


def heel_amplitudes(time: ArrayLike, z_h: ArrayLike, t_s: Sequence[float], t_p: Sequence[float],
                    t_e: Sequence[float]) -> HeelAmplitudes:
    """Eqs. 4.1-4.4 from the heel height ``z_h`` (m, world Z up) on ``time`` (s) at the events (s)."""
    t, z = np.asarray(time, dtype=np.float64), np.asarray(z_h, dtype=np.float64)
    zs, zp, ze = (np.interp(np.asarray(x, dtype=np.float64), t, z) for x in (t_s, t_p, t_e))
    a_a, a_d = zp - zs, zp - ze
    dur = np.asarray(t_e, dtype=np.float64) - np.asarray(t_s, dtype=np.float64)
    return HeelAmplitudes(a_a.tolist(), a_d.tolist(), ((a_a + a_d) / 2).tolist(), ((a_a + a_d) / dur).tolist())


def _corr(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.corrcoef(a[ok], b[ok])[0, 1]) if ok.sum() > 3 else float("nan")


def compare_optical(time_imu: ArrayLike, theta: ArrayLike, omega: ArrayLike, time_opt: ArrayLike, z_h: ArrayLike, *,
                    max_lag_s: float = 1.0) -> OpticalComparison:
    """Align the inertial θ/ω (s, rad, rad/s) with the heel's ``z_h`` (m) by the cross-correlation of |ω| and
    |v_H|, then correlate z_H with θ and v_H with ω on the inertial time base."""
    ti, th, w = (np.asarray(x, dtype=np.float64) for x in (time_imu, theta, omega))
    to, z = np.asarray(time_opt, dtype=np.float64), np.asarray(z_h, dtype=np.float64)
    v = np.gradient(z, to)
    lag = align_time(to, v, ti, w, max_lag_s=max_lag_s).lag_s
    t_common = ti - lag
    zi = np.interp(t_common, to, z, left=np.nan, right=np.nan)
    vi = np.interp(t_common, to, v, left=np.nan, right=np.nan)
    return OpticalComparison(_corr(zi, th), _corr(vi, w), float(lag))
