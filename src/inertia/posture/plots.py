"""Figures of ``inertia.posture``: each takes a result and returns a ``matplotlib.figure.Figure`` (no pyplot state).

- :func:`plot_precision`: precision vs accuracy (thesis fig. 2.6) from :func:`inertia.posture.thesis.thesis_protocol`
  (or the ``"thesis"`` part of ``inertia posture evaluate``'s JSON).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

__all__ = ["plot_precision"]


def plot_precision(thesis: Mapping[str, Any], ax: Axes | None = None) -> Figure:
    """Precision (fraction of packets with error <= accuracy) vs accuracy (cm) of the radio-only and hybrid
    deterministic / probabilistic methods, parameters optimised on the whole sequence (fig. 2.6 (b))."""
    if ax is None:
        fig = Figure(figsize=(5.0, 3.4))
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    grid = np.asarray(thesis["accuracy_grid_m"]) * 100
    for mode, ls in (("hybrid", "-"), ("radio_only", ":")):
        for fam, color in (("deterministic", "C0"), ("probabilistic", "C1")):
            ax.plot(grid, np.asarray(thesis[mode][fam]["precision"]) * 100, ls, color=color,
                    label=f"{mode.replace('_', '-')} {fam}")
    ax.set_xlabel("accuracy [cm]")
    ax.set_ylabel("precision [%]")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig
