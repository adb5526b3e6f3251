"""Leg-agility variables per repetition and per leg (thesis ch. 4.3.1-4.3.2).

Per repetition ``r`` (θ in degrees as the thesis reports them):

- eq. 4.5 ``Θ_A(r) = θ(t_P) - θ(t_S)``; eq. 4.6 ``Θ_D(r) = θ(t_P) - θ(t_E)``; eq. 4.7 ``Θ(r) = (Θ_A + Θ_D) / 2``;
- ``D(r) = t_E - t_S``; eq. 4.8 ``Ω(r) = (Θ_A + Θ_D) / D``;
- pause ``t_S(r+1) - t_E(r)`` (fig. 4.6a) and peak interval ``t_P(r+1) - t_P(r)`` (fig. 4.6b).

Per leg: means, least-squares trends over the repetitions, the amplitude decrement onset (first repetition from
which Θ stays below :data:`DECREMENT_FRACTION` of the larger of the first two), the slowing ratio (median D of the
last three over the first three: a median, so that one hesitation's stall does not read as slowing),
hesitations, interruptions (pauses of :data:`INTERRUPTION_S` to :data:`FREEZING_S`) and freezing episodes
(pauses of at least :data:`FREEZING_S`). Right-versus-left differences (figs. 4.4b, 4.5b) are
``100 (X_R - X_L) / X_L``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.legagility.results import Repetition

__all__ = ["DECREMENT_FRACTION", "FREEZING_S", "INTERRUPTION_S", "leg_variables", "repetition_variables",
           "right_left_difference"]

DECREMENT_FRACTION = 0.8
INTERRUPTION_S = 0.5
FREEZING_S = 2.0


def repetition_variables(t_s: Sequence[float], t_p: Sequence[float], t_e: Sequence[float], time: NDArray[np.float64],
                         theta: NDArray[np.float64], hesitations: Sequence[int] | None = None) -> list[Repetition]:
    """Eqs. 4.5-4.8 for each ``(t_S, t_P, t_E)`` (s) on θ(``time``) (rad, sampled; interpolated at the events)."""
    ts, tp, te = (np.asarray(x, dtype=np.float64) for x in (t_s, t_p, t_e))
    th = np.rad2deg(np.interp(np.concatenate([ts, tp, te]), time, theta)).reshape(3, -1)
    hs = np.zeros(ts.size, dtype=int) if hesitations is None else np.asarray(hesitations, dtype=int)
    out = []
    for r in range(ts.size):
        a, d = th[1, r] - th[0, r], th[1, r] - th[2, r]
        dur = te[r] - ts[r]
        out.append(Repetition(
            t_S=float(ts[r]), t_P=float(tp[r]), t_E=float(te[r]), Theta_A_deg=float(a), Theta_D_deg=float(d),
            Theta_deg=float((a + d) / 2), D_s=float(dur), Omega_deg_s=float((a + d) / dur) if dur > 0 else np.nan,
            pause_s=float(ts[r + 1] - te[r]) if r + 1 < ts.size else np.nan,
            peak_interval_s=float(tp[r + 1] - tp[r]) if r + 1 < ts.size else np.nan, hesitations=int(hs[r])))
    return out


def _slope(y: NDArray[np.float64]) -> float:
    return float(np.polyfit(np.arange(y.size), y, 1)[0]) if y.size >= 2 else float("nan")


def decrement_onset(theta_deg: NDArray[np.float64]) -> int:
    """1-based repetition from which Θ stays below ``DECREMENT_FRACTION`` × the larger of the first two; 0 if none."""
    if theta_deg.size < 3:
        return 0
    ref = float(np.max(theta_deg[:2]))
    below = theta_deg < DECREMENT_FRACTION * ref
    onset = 0
    for k in range(theta_deg.size - 1, 0, -1):
        if not below[k]:
            break
        onset = k + 1
    return onset


def leg_variables(reps: Sequence[Repetition]) -> dict[str, float]:
    """The per-leg variables of the module docstring (keys as :class:`~inertia.legagility.results.LegResult`)."""
    n = len(reps)
    th = np.array([r.Theta_deg for r in reps])
    om = np.array([r.Omega_deg_s for r in reps])
    du = np.array([r.D_s for r in reps])
    pauses = np.array([r.pause_s for r in reps[:-1]])
    peaks = np.array([r.peak_interval_s for r in reps[:-1]])
    k = min(3, n // 2)
    slowing = float(np.median(du[-k:]) / np.median(du[:k])) if k >= 1 else float("nan")
    return {
        "n_repetitions": n,
        "Theta_mean_deg": float(np.mean(th)) if n else float("nan"),
        "Omega_mean_deg_s": float(np.mean(om)) if n else float("nan"),
        "D_mean_s": float(np.mean(du)) if n else float("nan"),
        "decrement_onset": decrement_onset(th),
        "slowing_ratio": slowing,
        "hesitations": int(sum(r.hesitations for r in reps)),
        "interruptions": int(np.count_nonzero((pauses >= INTERRUPTION_S) & (pauses < FREEZING_S))),
        "freezing": int(np.count_nonzero(pauses >= FREEZING_S)),
        "pause_mean_s": float(np.mean(pauses)) if pauses.size else float("nan"),
        "peak_interval_mean_s": float(np.mean(peaks)) if peaks.size else float("nan"),
        "Theta_trend_deg_per_rep": _slope(th),
        "Omega_trend_deg_s_per_rep": _slope(om),
    }


def right_left_difference(left: Sequence[Repetition], right: Sequence[Repetition]) -> dict[str, Any]:
    """``100 (X_R - X_L) / X_L`` of the mean Θ, Ω and D, and per repetition for the repetitions both legs have."""
    out: dict[str, Any] = {}
    for key, attr in (("Theta", "Theta_deg"), ("Omega", "Omega_deg_s"), ("D", "D_s")):
        lv = np.array([getattr(r, attr) for r in left])
        rv = np.array([getattr(r, attr) for r in right])
        out[key] = float(100 * (rv.mean() - lv.mean()) / lv.mean()) if lv.size and rv.size else float("nan")
        m = min(lv.size, rv.size)
        if key != "D":
            out[f"{key}_per_repetition"] = [float(x) for x in 100 * (rv[:m] - lv[:m]) / lv[:m]]
    return out
