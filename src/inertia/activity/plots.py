"""Figures of the activity results: confusion matrix, F1w per configuration (fig. 3.7) and per node count (fig. 3.8).

Each takes a result, returns a matplotlib ``Figure``, accepts ``ax=`` and keeps no pyplot state.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from inertia.activity.experiment import ExperimentResult
from inertia.activity.metrics import ClassificationReport
from inertia.activity.robustness import RobustnessResult

__all__ = ["plot_by_node_count", "plot_configurations", "plot_confusion", "plot_robustness"]


def _axes(ax: Axes | None, size: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax  # type: ignore[return-value]
    fig = Figure(figsize=size)
    return fig, fig.add_subplot()


def plot_confusion(report: ClassificationReport, *, ax: Axes | None = None, normalize: bool = True) -> Figure:
    """The confusion matrix (rows: truth; columns: prediction), by row share when ``normalize``."""
    fig, ax = _axes(ax, (4.2, 3.6))
    m = np.asarray(report.confusion, dtype=float)
    shown = m / np.maximum(m.sum(axis=1, keepdims=True), 1) if normalize else m
    ax.imshow(shown, cmap="Blues", vmin=0, vmax=1 if normalize else None)
    ax.set_xticks(range(len(report.labels)), report.labels, rotation=45)
    ax.set_yticks(range(len(report.labels)), report.labels)
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            ax.text(j, i, f"{shown[i, j]:.2f}" if normalize else f"{int(m[i, j])}", ha="center", va="center",
                    fontsize=7, color="white" if shown[i, j] > 0.6 * shown.max() else "black")
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    ax.set_title(f"F1w {report.f1_weighted:.3f} (with null {report.f1_weighted_with_null:.3f})", fontsize=9)
    fig.tight_layout()
    return fig


def plot_configurations(res: ExperimentResult, *, ax: Axes | None = None) -> Figure:
    """Mean F1w over test subjects per configuration and algorithm (fig. 3.7)."""
    fig, ax = _axes(ax, (10, 4))
    names = list(res.configurations)
    x = np.arange(len(names))
    for algo in res.scores:
        y = [res.mean(algo, c) for c in names]
        ax.plot(x, y, marker="o" if algo == "threshold" else ".", lw=2 if algo == "threshold" else 1, label=algo)
    short = ["+".join("".join(w[0] for w in n.split("_")).upper() for n in res.configurations[c]) for c in names]
    ax.set_xticks(x, short, rotation=90, fontsize=7)
    ax.set_ylabel("F1w (mean over test subjects)")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    return fig


def plot_by_node_count(res: ExperimentResult, *, ax: Axes | None = None) -> Figure:
    """Mean F1w averaged over the configurations with the same number of nodes (fig. 3.8 a)."""
    fig, ax = _axes(ax, (5, 3.5))
    counts = sorted({len(v) for v in res.configurations.values()})
    for algo in res.scores:
        y = []
        for k in counts:
            v = [m for c, n in res.configurations.items() if len(n) == k and np.isfinite(m := res.mean(algo, c))]
            y.append(float(np.mean(v)) if v else np.nan)
        ax.plot(counts, y, marker="o", label=algo)
    ax.set_xlabel("number of nodes")
    ax.set_ylabel("F1w (mean)")
    ax.set_xticks(counts)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_robustness(res: RobustnessResult, minimum: float = 0.7, *, ax: Axes | None = None) -> Figure:
    """Mean F1w against the rotation angle about each axis, with the admissible minimum dashed (fig. 3.9 a)."""
    fig, ax = _axes(ax, (5, 3.5))
    for axis, f in res.f1_weighted.items():
        ax.plot(res.angles_deg, f, marker="o", label=f"about sensor {axis}")
    ax.axhline(minimum, ls="--", color="gray")
    ax.set_xlabel("rotation (deg)")
    ax.set_ylabel("F1w (mean over test subjects)")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
