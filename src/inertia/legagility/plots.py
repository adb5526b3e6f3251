"""Figures of ch. 4 from a leg-agility result: θ and ω with the detected repetitions, Θ and Ω per repetition per
leg (figs. 4.4a, 4.5a), pauses and peak intervals (fig. 4.6), and the normalised ω overlays (fig. 4.7).

Each function takes results, returns a :class:`matplotlib.figure.Figure` and accepts ``ax=`` (no pyplot state).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from inertia.legagility.pipeline import LegKinematics
from inertia.legagility.results import LegResult, SessionResult
from inertia.legagility.segmentation import lowpass

__all__ = ["plot_amplitude_speed", "plot_kinematics", "plot_omega_overlay", "plot_rhythm"]

_COLORS = {"left": "tab:blue", "right": "tab:red"}


def _axes(ax: Any, n: int = 1, figsize: tuple[float, float] = (8, 3)) -> tuple[Figure, Any]:
    if ax is not None:
        return ax.figure if n == 1 else ax[0].figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    axs = fig.subplots(n, 1, sharex=True) if n > 1 else fig.add_subplot()
    return fig, axs


def plot_kinematics(leg: LegResult, kin: LegKinematics, *, ax: Any = None) -> Figure:
    """θ (deg) and ω (deg/s) of one leg over time (s), the detected repetitions shaded, peaks marked."""
    fig, (a1, a2) = _axes(ax, 2, (9, 4.5))
    a1.plot(kin.time, np.rad2deg(kin.theta), lw=0.8, color="k")
    a2.plot(kin.time, np.rad2deg(kin.omega), lw=0.8, color="k")
    for r in leg.repetitions:
        for a in (a1, a2):
            a.axvspan(r.t_S, r.t_E, color="tab:green", alpha=0.15, lw=0)
        a1.plot([r.t_P], [np.rad2deg(np.interp(r.t_P, kin.time, kin.theta))], "v", color="tab:green", ms=5)
    a1.set_ylabel("θ (deg)")
    a2.set_ylabel("ω (deg/s)")
    a2.set_xlabel("time (s)")
    a1.set_title(f"{leg.sensor}: {len(leg.repetitions)} repetitions")
    return fig


def plot_amplitude_speed(session: SessionResult, *, ax: Any = None) -> Figure:
    """Θ (deg, fig. 4.4a) and Ω (deg/s, fig. 4.5a) per repetition, left and right legs."""
    fig, (a1, a2) = _axes(ax, 2, (7, 4.5))
    for side in ("left", "right"):
        leg = getattr(session, side)
        if leg is None or not leg.repetitions:
            continue
        r = np.arange(1, len(leg.repetitions) + 1)
        a1.plot(r, [x.Theta_deg for x in leg.repetitions], "o-", color=_COLORS[side], label=side)
        a2.plot(r, [x.Omega_deg_s for x in leg.repetitions], "o-", color=_COLORS[side], label=side)
    a1.set_ylabel("Θ (deg)")
    a2.set_ylabel("Ω (deg/s)")
    a2.set_xlabel("repetition")
    a1.legend(loc="best")
    return fig


def plot_rhythm(session: SessionResult, *, ax: Any = None) -> Figure:
    """Pauses ``t_S(r+1) - t_E(r)`` (s, fig. 4.6a) and peak intervals ``t_P(r+1) - t_P(r)`` (s, fig. 4.6b)."""
    fig, (a1, a2) = _axes(ax, 2, (7, 4.5))
    for side in ("left", "right"):
        leg = getattr(session, side)
        if leg is None or len(leg.repetitions) < 2:
            continue
        r = np.arange(1, len(leg.repetitions))
        a1.plot(r, [x.pause_s for x in leg.repetitions[:-1]], "o-", color=_COLORS[side], label=side)
        a2.plot(r, [x.peak_interval_s for x in leg.repetitions[:-1]], "o-", color=_COLORS[side], label=side)
    a1.set_ylabel("pause (s)")
    a2.set_ylabel("peak interval (s)")
    a2.set_xlabel("repetition r (to r + 1)")
    a1.legend(loc="best")
    return fig


def plot_omega_overlay(leg: LegResult, kin: LegKinematics, *, ax: Any = None) -> Figure:
    """Fig. 4.7: ω of each repetition normalised in time (1-100) and value (±1), overlaid."""
    fig, a = _axes(ax, 1, (5, 3.5))
    w = lowpass(kin.omega, kin.rate, 10.0)
    u = np.linspace(1, 100, 100)
    for r in leg.repetitions:
        m = (kin.time >= r.t_S) & (kin.time <= r.t_E)
        if m.sum() < 4:
            continue
        seg = w[m]
        tt = np.interp(u, 1 + 99 * (kin.time[m] - kin.time[m][0]) / max(kin.time[m][-1] - kin.time[m][0], 1e-9),
                       seg)
        a.plot(u, tt / max(np.max(np.abs(tt)), 1e-9), lw=0.9)
    a.set_xlabel("normalised time (1-100)")
    a.set_ylabel("normalised ω")
    a.set_ylim(-1.1, 1.1)
    a.set_title(f"{leg.sensor}: ω per repetition")
    return fig
