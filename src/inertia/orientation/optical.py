"""Optical reference tools (thesis ch. 4.2.3): best-fit marker orientation, time alignment, comparison report.

- :func:`best_fit_orientation`: per frame, the rigid rotation and translation (Kabsch/Horn, SVD) that best maps a
  marker template (``(k, 3)``, the rigid body's own frame) onto the measured markers (``(n, k, 3)``, world, m),
  with the RMS residual (m) per frame; frames with fewer than 3 tracked markers are NaN. The thesis's three
  orthogonal rods are such a template; with imperfect rods the fit is the "best-fit" orientation of its ref. [72].
- :func:`align_time`: the lag between two streams by cross-correlating their angular-velocity norms, sub-sample
  accurate (parabolic peak interpolation), with the peak correlation.
- :func:`compare_orientations`: error over time (BROAD's total/heading/inclination angles), RMSEs and correlations.

Markers come from a C3D file through ``inertia.io.c3d.read_c3d`` (ezc3d; another module): pass its ``positions``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.orientation.metrics import error_angles

__all__ = ["BestFit", "ComparisonReport", "TimeAlignment", "align_time", "best_fit_orientation",
           "compare_orientations", "template_from_frame"]


@dataclass
class BestFit(ResultMixin):
    """Per-frame best fit: ``quat`` (n, 4) body-to-world, ``translation`` (n, 3) m (world position of the template
    origin), ``residual`` (n,) RMS marker residual (m), ``markers_used`` (n,)."""

    quat: NDArray[np.float64]
    translation: NDArray[np.float64]
    residual: NDArray[np.float64]
    markers_used: NDArray[np.int64]


def template_from_frame(markers: ArrayLike) -> NDArray[np.float64]:
    """A template from one frame ``(k, 3)`` (its centroid removed; its axes are the world axes of that frame)."""
    m = np.asarray(markers, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] != 3 or not np.all(np.isfinite(m)):
        raise ValidationError("template frame must be a finite (k, 3) array")
    return m - m.mean(axis=0)


def best_fit_orientation(markers: ArrayLike, template: ArrayLike | None = None) -> BestFit:
    """Kabsch/Horn fit per frame of ``template`` (``(k, 3)``, default: the first complete frame, centred) onto
    ``markers`` (``(n, k, 3)``, NaN = missing). Needs >= 3 non-collinear markers per frame."""
    m = np.asarray(markers, dtype=np.float64)
    if m.ndim != 3 or m.shape[2] != 3 or m.shape[1] < 3:
        raise ValidationError(f"markers must have shape (n, k>=3, 3), got {m.shape}")
    n, k, _ = m.shape
    if template is None:
        full = np.flatnonzero(np.all(np.isfinite(m), axis=(1, 2)))
        if full.size == 0:
            raise ValidationError("no frame with every marker tracked; pass a template")
        template = template_from_frame(m[full[0]])
    tpl = np.asarray(template, dtype=np.float64)
    if tpl.shape != (k, 3):
        raise ValidationError(f"template must have shape ({k}, 3), got {tpl.shape}")
    quat = np.full((n, 4), np.nan)
    trans = np.full((n, 3), np.nan)
    resid = np.full(n, np.nan)
    ok = np.all(np.isfinite(m), axis=2)  # (n, k)
    used = ok.sum(axis=1).astype(np.int64)
    # vectorised over frames with all markers; frames with some missing are fitted one by one
    for idx in np.flatnonzero(used >= 3):
        sel = ok[idx]
        p = tpl[sel]
        q = m[idx, sel]
        pc, qc = p.mean(axis=0), q.mean(axis=0)
        h = (p - pc).T @ (q - qc)
        u, s, vt = np.linalg.svd(h)
        if s[1] < 1e-9 * max(s[0], 1e-300):
            continue  # collinear markers: orientation undefined
        d = np.sign(np.linalg.det(vt.T @ u.T))
        r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
        t = qc - r @ pc
        resid[idx] = float(np.sqrt(np.mean(np.sum((p @ r.T + t - q) ** 2, axis=1))))
        quat[idx] = rotations.from_matrix(r)
        trans[idx] = t
    # keep the quaternion hemisphere continuous
    good = np.flatnonzero(np.isfinite(quat[:, 0]))
    for a, b in itertools.pairwise(good):
        if np.dot(quat[a], quat[b]) < 0:
            quat[b] = -quat[b]
    return BestFit(quat, trans, resid, used)


@dataclass
class TimeAlignment(ResultMixin):
    """``lag_s``: stream B lags stream A by this many seconds (``b(t) ≈ a(t - lag_s)``; shift B's times by
    ``-lag_s`` to align); ``lag_samples`` at ``rate`` Hz; ``correlation``: normalised peak correlation."""

    lag_s: float
    lag_samples: float
    rate: float
    correlation: float


def _norm_signal(t: NDArray[np.float64], w: NDArray[np.float64], grid: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.linalg.norm(w, axis=1) if w.ndim == 2 else np.abs(w)
    ok = np.isfinite(x)
    y = np.interp(grid, t[ok], x[ok], left=np.nan, right=np.nan)
    return y


def align_time(
    time_a: ArrayLike, omega_a: ArrayLike, time_b: ArrayLike, omega_b: ArrayLike, *,
    max_lag_s: float = 2.0, rate: float | None = None,
) -> TimeAlignment:
    """Lag of stream B relative to A from the cross-correlation of angular-velocity norms (``(n, 3)`` rad/s, or
    norms ``(n,)``), both resampled onto a common grid at ``rate`` (default: A's median rate), searched within
    ``±max_lag_s``; the peak is refined by a parabola through the three samples around it (sub-sample)."""
    ta = np.asarray(time_a, dtype=np.float64)
    tb = np.asarray(time_b, dtype=np.float64)
    wa = np.asarray(omega_a, dtype=np.float64)
    wb = np.asarray(omega_b, dtype=np.float64)
    if ta.size < 4 or tb.size < 4:
        raise ValidationError("align_time needs at least 4 samples per stream")
    fs = float(rate) if rate is not None else float(1.0 / np.median(np.diff(ta)))
    grid = np.arange(min(ta[0], tb[0]), max(ta[-1], tb[-1]), 1.0 / fs)
    xa = _norm_signal(ta, wa, grid)
    xb = _norm_signal(tb, wb, grid)
    max_lag = int(np.ceil(max_lag_s * fs))
    lags = np.arange(-max_lag, max_lag + 1)
    corr = np.full(lags.size, np.nan)
    for i, lag in enumerate(lags):
        # b(t) ≈ a(t - lag): compare xb[j] with xa[j - lag]
        if lag >= 0:
            a_seg, b_seg = xa[: xa.size - lag], xb[lag:]
        else:
            a_seg, b_seg = xa[-lag:], xb[: xb.size + lag]
        ok = np.isfinite(a_seg) & np.isfinite(b_seg)
        if ok.sum() < 4:
            continue
        u = a_seg[ok] - a_seg[ok].mean()
        v = b_seg[ok] - b_seg[ok].mean()
        den = np.sqrt(np.sum(u * u) * np.sum(v * v))
        corr[i] = float(np.sum(u * v) / den) if den > 0 else np.nan
    if not np.any(np.isfinite(corr)):
        raise ValidationError("the two streams do not overlap within max_lag_s")
    i = int(np.nanargmax(corr))
    frac = 0.0
    if 0 < i < lags.size - 1 and np.isfinite(corr[i - 1]) and np.isfinite(corr[i + 1]):
        y0, y1, y2 = corr[i - 1], corr[i], corr[i + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            frac = float(0.5 * (y0 - y2) / den)
    lag_samples = float(lags[i] + frac)
    return TimeAlignment(lag_s=lag_samples / fs, lag_samples=lag_samples, rate=fs, correlation=float(corr[i]))


@dataclass
class ComparisonReport(ResultMixin):
    """Estimate vs reference: error angles over time (rad, ``(n,)``), RMSEs (deg), correlations of the yaw, pitch,
    roll and of the z-axis inclination of the two, and the number of samples compared."""

    time: NDArray[np.float64]
    total_error: NDArray[np.float64]
    heading_error: NDArray[np.float64]
    inclination_error: NDArray[np.float64]
    total_rmse_deg: float
    heading_rmse_deg: float
    inclination_rmse_deg: float
    correlation: dict[str, float]
    samples: int

    def summary(self) -> dict[str, Any]:
        return {"total_rmse_deg": self.total_rmse_deg, "heading_rmse_deg": self.heading_rmse_deg,
                "inclination_rmse_deg": self.inclination_rmse_deg, "correlation": self.correlation,
                "samples": self.samples}


def _corr(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return float("nan")
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def compare_orientations(time: ArrayLike, q_est: ArrayLike, q_ref: ArrayLike) -> ComparisonReport:
    """Compare ``q_est`` with ``q_ref`` (``(n, 4)`` sensor-to-world, same frame and time base)."""
    t = np.asarray(time, dtype=np.float64)
    qe = np.asarray(q_est, dtype=np.float64)
    qr = np.asarray(q_ref, dtype=np.float64)
    ang = error_angles(qe, qr)
    ok = np.isfinite(ang.total)

    def rms(x: NDArray[np.float64]) -> float:
        return float(np.rad2deg(np.sqrt(np.mean(x[ok] ** 2)))) if ok.any() else float("nan")

    ye, yr = rotations.to_ypr(qe), rotations.to_ypr(qr)
    dyaw = np.angle(np.exp(1j * (ye[:, 0] - yr[:, 0])))
    corr = {
        "yaw": _corr(yr[:, 0] + dyaw, yr[:, 0]),
        "pitch": _corr(ye[:, 1], yr[:, 1]),
        "roll": _corr(ye[:, 2], yr[:, 2]),
        "inclination": _corr(rotations.inclination(qe), rotations.inclination(qr)),
    }
    return ComparisonReport(t, ang.total, ang.heading, ang.inclination, rms(ang.total), rms(ang.heading),
                            rms(ang.inclination), corr, int(ok.sum()))
