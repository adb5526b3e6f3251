"""Figures of the reconstruction studies: juxtaposed stick figures of ground truth and reconstruction (thesis fig.
5.9, through :func:`inertia.body.plot.plot_poses`) and the sweeps (figs. 5.4-5.7: error per ``k``, per feature
combination, per sensor set). Each takes results and returns a :class:`matplotlib.figure.Figure` (no pyplot state);
a single-axes plot accepts ``ax=``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.body import Skeleton
from inertia.body.plot import plot_poses
from inertia.reconstruct.results import StudyResult

__all__ = ["plot_juxtaposed", "plot_sweep"]

_LABELS = {"position_error_cm": "e^P (cm/segment)", "orientation_error_deg": "e^O (deg/segment)",
           "orientation_error_nonsensor_deg": "e^O, non-sensor segments (deg)",
           "relative_accuracy_pct": "relative accuracy (%)", "joint_position_error_cm": "joint position error (cm)"}


def plot_juxtaposed(skeleton: Skeleton, truth: NDArray[np.float64], estimate: NDArray[np.float64],
                    titles: Sequence[str], *, side_by_side: float = 0.9) -> Any:
    """Fig. 5.9: one 3-D panel per pose, ground truth (red) beside the reconstruction (green, shifted by
    ``side_by_side`` m along y). ``truth``/``estimate``: ``(n_poses, S, 3)`` m, pelvis at the origin."""
    from matplotlib.figure import Figure

    n = len(titles)
    fig = Figure(figsize=(3.0 * n, 3.4))
    for i in range(n):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        plot_poses(skeleton, truth[i], estimate[i], ax=ax, side_by_side=side_by_side, title=titles[i],
                   labels=("truth", "reconstruction"))
        ax.set_xticklabels([])
        ax.set_yticklabels([])
        ax.set_zticklabels([])
        if i:
            leg = ax.get_legend()
            if leg is not None:
                leg.remove()
    fig.tight_layout()
    return fig


def plot_sweep(points: Sequence[StudyResult], metrics: Sequence[str] = ("position_error_cm",
                                                                        "orientation_error_deg"),
               *, xlabel: str = "", ax: Any = None, horizontal: bool = False) -> Any:
    """One bar group per sweep point (its ``name``), the fold-averaged ``metrics`` side by side (figs. 5.4-5.7)."""
    from matplotlib.figure import Figure

    if ax is None:
        fig = Figure(figsize=(7.5, 3.2 if not horizontal else 0.32 * len(points) + 1.2))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    x = np.arange(len(points))
    width = 0.8 / len(metrics)
    for j, key in enumerate(metrics):
        vals = [p.average[key] for p in points]
        if horizontal:
            ax.barh(x + j * width, vals, height=width, label=_LABELS.get(key, key))
        else:
            ax.bar(x + j * width, vals, width=width, label=_LABELS.get(key, key))
    names = [p.name for p in points]
    if horizontal:
        ax.set_yticks(x + width * (len(metrics) - 1) / 2, names, fontsize=7)
        ax.invert_yaxis()
        ax.set_ylabel(xlabel)
    else:
        ax.set_xticks(x + width * (len(metrics) - 1) / 2, names)
        ax.set_xlabel(xlabel)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x" if horizontal else "y")
    fig.tight_layout()
    return fig
