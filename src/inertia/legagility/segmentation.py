"""Automatic segmentation of leg-agility repetitions: start ``t_S``, peak ``t_P`` and end ``t_E`` (thesis ch. 4.3.1,
where they were labelled by hand from video), from θ(t) and ω(t) of one thigh.

1. θ and ω are low-passed (2nd-order Butterworth, zero phase, ``cutoff_hz`` = 5 Hz: a rest tremor and sensor noise
   go, a 0.25 s lift stays).
2. Repetitions are the peaks of θ whose prominence is at least ``max(min_prominence_deg, 0.25 × the 90th percentile
   of the candidates' prominences)``: a hesitation (a stall on the way up, θ flat, no peak) is not a new repetition,
   and the trembling of a freezing episode (tenths of a degree) is none.
3. ``t_S``: going back from the peak, the last instant where ω (low-passed at ``timing_cutoff_hz`` = 10 Hz: the
   5 Hz filter would smear a fast lift's onset by 20-30 ms) falls to ``onset_fraction`` (3 %) of the
   repetition's peak ascent speed while θ is within 20 % of the amplitude from the preceding minimum (so a stall
   higher up is not taken as the start); ``t_E`` likewise forward on the descent; both interpolated between
   samples. ``t_P``: the maximum of θ between them (parabolic refinement).
4. A repetition cut by the start or the end of the recording (θ already above 20 % of the amplitude at the first
   sample, or not back down at the last) is dropped and reported.
5. Hesitations: minima of ω inside the ascent (or of -ω inside the descent) below 35 % of that phase's peak speed
   with a prominence of 30 % of it, while θ is between 15 % and 85 % of the amplitude (fig. 4.7's
   micro-hesitations).

:func:`repetitions_from_labels` takes manual ``(t_S, t_P, t_E)`` labels instead (an override).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, find_peaks, sosfiltfilt

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["Segmentation", "detect_repetitions", "lowpass", "repetitions_from_labels"]


@dataclass
class Segmentation(ResultMixin):
    """Detected repetitions: ``t_S``, ``t_P``, ``t_E`` (s), ``hesitations`` per repetition, the filtered
    ``theta_f`` (rad) / ``omega_f`` (rad/s) used, and ``issues`` found on the way."""

    t_S: NDArray[np.float64]
    t_P: NDArray[np.float64]
    t_E: NDArray[np.float64]
    hesitations: NDArray[np.int64]
    theta_f: NDArray[np.float64]
    omega_f: NDArray[np.float64]
    issues: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.t_P.size)


def lowpass(x: NDArray[np.float64], rate: float, cutoff_hz: float = 5.0) -> NDArray[np.float64]:
    """Zero-phase 2nd-order Butterworth low-pass of ``x`` (time first) at ``cutoff_hz``; NaN-free input."""
    if cutoff_hz >= rate / 2:
        return np.asarray(x, dtype=np.float64).copy()
    sos = butter(2, cutoff_hz, fs=rate, output="sos")
    y = np.asarray(x, dtype=np.float64)
    return sosfiltfilt(sos, np.nan_to_num(y), axis=0) if y.shape[0] > 12 else y.copy()


def _cross(t: NDArray[np.float64], y: NDArray[np.float64], j: int, level: float) -> float:
    """Time where ``y`` crosses ``level`` between samples ``j`` and ``j + 1`` (linear)."""
    if j + 1 >= y.size or y[j + 1] == y[j]:
        return float(t[j])
    u = float(np.clip((level - y[j]) / (y[j + 1] - y[j]), 0.0, 1.0))
    return float(t[j] + u * (t[j + 1] - t[j]))


def _peak_time(t: NDArray[np.float64], y: NDArray[np.float64], i: int) -> float:
    if 0 < i < y.size - 1:
        den = y[i - 1] - 2 * y[i] + y[i + 1]
        if den < 0:
            return float(t[i] + 0.5 * (y[i - 1] - y[i + 1]) / den * (t[1] - t[0]))
    return float(t[i])


def _hesitations(th: NDArray[np.float64], w: NDArray[np.float64], lo_th: float, amp: float) -> int:
    if w.size < 5:
        return 0
    top = float(np.max(w))
    if top <= 0:
        return 0
    idx, _ = find_peaks(-w, prominence=0.3 * top)
    frac = (th[idx] - lo_th) / amp if amp > 0 else np.zeros(idx.size)
    return int(np.count_nonzero((w[idx] < 0.35 * top) & (frac > 0.15) & (frac < 0.85)))


def detect_repetitions(time: NDArray[np.float64], theta: NDArray[np.float64], omega: NDArray[np.float64],
                       rate: float, *, cutoff_hz: float = 5.0, min_prominence_deg: float = 2.0,
                       onset_fraction: float = 0.03, timing_cutoff_hz: float = 10.0) -> Segmentation:
    """Repetitions of θ (rad) / ω (rad/s) on ``time`` (s) at ``rate`` Hz (see the module docstring)."""
    t = np.asarray(time, dtype=np.float64)
    th = lowpass(np.asarray(theta, dtype=np.float64), rate, cutoff_hz)
    w = lowpass(np.asarray(omega, dtype=np.float64), rate, cutoff_hz)
    wt = lowpass(np.asarray(omega, dtype=np.float64), rate, timing_cutoff_hz)
    if t.shape != th.shape or th.shape != w.shape:
        raise ValidationError("time, theta and omega must have the same shape (n,)")
    issues: list[str] = []
    cand, props = find_peaks(th, prominence=np.deg2rad(min_prominence_deg))
    if cand.size:
        keep = props["prominences"] >= 0.25 * np.percentile(props["prominences"], 90)
        cand = cand[keep]
    t_s, t_p, t_e, hes = [], [], [], []
    dropped = []
    for k, ip in enumerate(cand):
        a0 = int(cand[k - 1]) if k > 0 else 0
        b0 = int(cand[k + 1]) if k + 1 < cand.size else th.size - 1
        il = a0 + int(np.argmin(th[a0: ip + 1]))
        ir = ip + int(np.argmin(th[ip: b0 + 1]))
        amp_l, amp_r = th[ip] - th[il], th[ip] - th[ir]
        if (k == 0 and il == 0 and amp_l < 0.8 * amp_r) or (k + 1 == cand.size and ir == th.size - 1
                                                            and amp_r < 0.8 * amp_l):
            dropped.append(float(t[ip]))
            continue
        up_max = float(np.max(w[il: ip + 1]))
        lvl = th[il] + 0.2 * amp_l
        seg = np.arange(il, ip)
        ok = seg[(wt[seg] <= onset_fraction * up_max) & (th[seg] <= lvl)]
        ts = _cross(t, wt, int(ok[-1]), onset_fraction * up_max) if ok.size else float(t[il])
        dn_max = float(np.max(-w[ip: ir + 1]))
        lvr = th[ir] + 0.2 * amp_r
        seg = np.arange(ip + 1, ir + 1)
        ok = seg[(-wt[seg] <= onset_fraction * dn_max) & (th[seg] <= lvr)]
        te = _cross(t, -wt, int(ok[0]) - 1, onset_fraction * dn_max) if ok.size else float(t[ir])
        t_s.append(ts)
        t_p.append(_peak_time(t, th, int(ip)))
        t_e.append(te)
        amp = float(th[ip] - min(th[il], th[ir]))
        hes.append(_hesitations(th[il: ip + 1], w[il: ip + 1], th[il], amp)
                   + _hesitations(th[ip: ir + 1], -w[ip: ir + 1], th[ir], amp))
    if dropped:
        issues.append(f"{len(dropped)} repetition(s) cut by the start or end of the recording left out (peaks at "
                      + ", ".join(f"{x:.2f}" for x in dropped) + " s)")
        if dropped[0] < (t_p[0] if t_p else np.inf):
            issues.append("the recording starts mid-movement")
    return Segmentation(np.array(t_s), np.array(t_p), np.array(t_e), np.array(hes, dtype=np.int64), th, w, issues)


def repetitions_from_labels(time: NDArray[np.float64], theta: NDArray[np.float64], omega: NDArray[np.float64],
                            rate: float, labels: Sequence[Sequence[float]], *, cutoff_hz: float = 5.0
                            ) -> Segmentation:
    """Manual labels ``[(t_S, t_P, t_E), ...]`` (s, as the thesis's video labelling) in place of the detection;
    hesitations are still counted inside each labelled repetition."""
    lab = np.asarray(labels, dtype=np.float64).reshape(-1, 3)
    if lab.size and (np.any(np.diff(lab, axis=1) < 0) or not np.all(np.isfinite(lab))):
        raise ValidationError("each label must be (t_S, t_P, t_E) in s with t_S <= t_P <= t_E")
    t = np.asarray(time, dtype=np.float64)
    th = lowpass(np.asarray(theta, dtype=np.float64), rate, cutoff_hz)
    w = lowpass(np.asarray(omega, dtype=np.float64), rate, cutoff_hz)
    hes = []
    for ts, tp, te in lab:
        i0, ip, i1 = (int(np.clip(np.searchsorted(t, x), 0, t.size - 1)) for x in (ts, tp, te))
        amp = float(th[ip] - min(th[i0], th[i1]))
        hes.append(_hesitations(th[i0: ip + 1], w[i0: ip + 1], th[i0], amp)
                   + _hesitations(th[ip: i1 + 1], -w[ip: i1 + 1], th[i1], amp))
    return Segmentation(lab[:, 0].copy(), lab[:, 1].copy(), lab[:, 2].copy(), np.array(hes, dtype=np.int64), th, w,
                        ["repetitions from manual labels"])
