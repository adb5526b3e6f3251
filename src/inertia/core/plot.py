"""Quick-look figures of a :class:`~inertia.core.stream.SensorStream`: its channels, and an orientation over time.

- :func:`plot_stream` (``SensorStream.plot``): one axis per quantity (channel kind and unit; ``other`` channels
  by quantity name), the unit on each axis, one line per component, NaN gaps shaded grey;
- :func:`plot_orientation`: yaw, pitch, roll of a quaternion channel unwrapped over time in degrees (the thesis's
  intrinsic z-y'-x'' angles, docs/conventions.md), or its angle to a reference orientation (thesis eq. 5.23).

Figures are ``matplotlib.figure.Figure`` objects: no pyplot state, no window, headless anywhere; pass ``ax=`` to
draw into your own axes. matplotlib is imported when a function is called. Angles are radians everywhere else;
the ``*_deg`` functions here return degrees, as their names say.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.channels import Channel
from inertia.core.errors import ValidationError
from inertia.core.masks import runs
from inertia.core.parts import StreamLike

__all__ = ["PlotStream", "angle_error_deg", "plot_orientation", "plot_stream", "quantity_groups",
           "unwrapped_ypr_deg"]


class PlotStream(StreamLike, Protocol):
    """The part of :class:`~inertia.core.stream.SensorStream`'s API the figures use (this module sits below the
    stream, whose ``plot`` method calls it, so it names the methods instead of importing the class)."""

    @property
    def n(self) -> int: ...

    @property
    def channel_names(self) -> list[str]: ...

    def channel(self, name: str) -> Channel: ...

    def __getitem__(self, name: str) -> NDArray[Any]: ...

    def valid(self, name: str | None = None) -> NDArray[np.bool_]: ...

    def select(self, sensors: str | Sequence[str] | None = None,
               channels: str | Sequence[str] | None = None) -> PlotStream: ...

GAP_COLOR = "0.85"
_STEP_KINDS = ("label", "mask")


def _figure(n_axes: int, figsize: tuple[float, float] | None) -> tuple[Any, list[Any]]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize or (9.0, 1.2 + 2.0 * n_axes), layout="constrained")
    axes = fig.subplots(n_axes, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def _target_axes(ax: Any, n_axes: int, what: str, figsize: tuple[float, float] | None) -> tuple[Any, list[Any]]:
    """The figure and ``n_axes`` axes to draw into: new ones, or the caller's ``ax`` (one Axes or a sequence)."""
    if ax is None:
        return _figure(n_axes, figsize)
    axes = list(np.ravel(np.asarray(ax, dtype=object))) if isinstance(ax, Sequence | np.ndarray) else [ax]
    if len(axes) != n_axes:
        raise ValidationError(f"ax= gives {len(axes)} Axes but {what} need {n_axes}; pass one per quantity, or "
                              "channels= of one quantity")
    return axes[0].figure, axes


def quantity_groups(stream: PlotStream) -> dict[tuple[str, str], list[str]]:
    """Channels by the axis they share in :func:`plot_stream`: ``{(kind or quantity, unit): [channel, ...]}``."""
    groups: dict[tuple[str, str], list[str]] = {}
    for nm, ch in stream.channels.items():
        what = nm.split(".", 1)[1] if ch.kind == "other" else ch.kind
        groups.setdefault((what, ch.unit), []).append(nm)
    return groups


def _shade_gaps(ax: Any, time: NDArray[np.float64], bad: NDArray[np.bool_]) -> None:
    """Grey spans over the runs of ``bad`` samples (each from its first sample to the next valid one)."""
    for k, (a, b) in enumerate(runs(bad)):
        t1 = time[b] if b < time.size else time[-1]
        ax.axvspan(time[a], t1, color=GAP_COLOR, lw=0, zorder=0, label="missing (NaN)" if k == 0 else None)


def plot_stream(
    stream: PlotStream,
    channels: str | Sequence[str] | None = None,
    *,
    ax: Any = None,
    figsize: tuple[float, float] | None = None,
    title: str | None = None,
) -> Any:
    """A quick look at ``stream``: one axis per quantity, time in s on the x axis, the unit on each y axis.

    Parameters
    ----------
    stream : the stream (values drawn in their own units, not converted).
    channels : channel names or shell patterns (``"*.acc"``); default every channel.
    ax : a matplotlib Axes, or a sequence with one Axes per quantity, to draw into (default: a new Figure).
    figsize : size of a new figure (inches).
    title : a title over the figure.

    Returns
    -------
    matplotlib.figure.Figure
        One line per channel component labelled ``"<channel>[<component>]"`` (a scalar channel: its name;
        label and mask channels drawn as steps); NaN samples leave the line broken and a grey span.

    Raises
    ------
    ValidationError
        When ``channels`` matches nothing, or ``ax`` does not give one Axes per quantity.
    """
    sub = stream if channels is None else stream.select(channels=channels)
    if not sub.channel_names:
        raise ValidationError("the stream has no channels to plot")
    groups = quantity_groups(sub)
    fig, axes = _target_axes(ax, len(groups), f"the channels' {len(groups)} quantities {list(groups)}", figsize)
    t = sub.time
    for axis, ((what, unit), names) in zip(axes, groups.items(), strict=True):
        bad = np.zeros(sub.n, dtype=bool)
        for nm in names:
            ch = sub.channel(nm)
            data = ch.data.reshape(sub.n, -1)
            labels = [nm] if ch.data.ndim == 1 else [f"{nm}[{c}]" for c in ch.components]
            for k, label in enumerate(labels):
                if ch.kind in _STEP_KINDS:
                    axis.step(t, data[:, k].astype(np.float64), where="post", label=label)
                else:
                    axis.plot(t, data[:, k], lw=0.8, label=label)
            if ch.data.dtype.kind == "f":
                bad |= ~sub.valid(nm)
        if bad.any():
            _shade_gaps(axis, t, bad)
        axis.set_ylabel(f"{what} [{unit}]")
        if len(axis.get_lines()) <= 12:
            axis.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    return fig


def _quat_channel(stream: PlotStream, channel: str | None) -> str:
    if channel is not None:
        if stream.channel(channel).kind != "quat":
            raise ValidationError(f"channel {channel!r} is of kind {stream.channel(channel).kind!r}, not a quaternion "
                                  "(kind 'quat')")
        return channel
    quats = [nm for nm, ch in stream.channels.items() if ch.kind == "quat"]
    if len(quats) != 1:
        raise ValidationError(f"pick the quaternion channel (channel=NAME): this stream has "
                              f"{len(quats)} ({', '.join(quats) or 'none'})")
    return quats[0]


def _unwrap_valid(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.unwrap`` over the finite samples only (a NaN would make every later sample NaN)."""
    out = angle.copy()
    ok = np.isfinite(angle)
    out[ok] = np.unwrap(angle[ok])
    return out


def unwrapped_ypr_deg(q: ArrayLike) -> NDArray[np.float64]:
    """Yaw, pitch, roll in degrees, shape ``(n, 3)``, of ``[w, x, y, z]`` quaternions ``(n, 4)``, with yaw and roll
    unwrapped over time (no jumps of 360°); NaN rows stay NaN. Angles as :func:`inertia.core.rotations.to_ypr`."""
    ypr = rotations.to_ypr(np.asarray(q, dtype=np.float64).reshape(-1, 4))
    for k in (0, 2):
        ypr[:, k] = _unwrap_valid(ypr[:, k])
    return np.degrees(ypr)


def angle_error_deg(q: ArrayLike, q_ref: ArrayLike) -> NDArray[np.float64]:
    """Smallest angle between ``q`` and ``q_ref`` in degrees, shape ``(n,)``, in ``[0, 180]`` (thesis eq. 5.23,
    :func:`inertia.core.rotations.angle_between`); NaN where either is NaN."""
    return np.degrees(rotations.angle_between(q, q_ref))


def plot_orientation(
    stream: PlotStream,
    channel: str | None = None,
    *,
    reference: str | ArrayLike | None = None,
    ax: Any = None,
    figsize: tuple[float, float] | None = None,
) -> Any:
    """Orientation of a quaternion channel over time: yaw/pitch/roll unwrapped, or the error to a reference.

    Parameters
    ----------
    stream : the stream holding the orientation.
    channel : its quaternion channel (``[w, x, y, z]``, sensor-to-world; default: the only one of kind ``quat``).
    reference : None: draw ``yaw_deg``, ``pitch_deg``, ``roll_deg`` (:func:`unwrapped_ypr_deg`). A quaternion
        channel name of ``stream`` or an ``(n, 4)`` array: draw the angle between them (:func:`angle_error_deg`).
    ax : an Axes to draw into (default: a new Figure).
    figsize : size of a new figure (inches).

    Returns
    -------
    matplotlib.figure.Figure
        One axis, time in s, angles in degrees; NaN samples shaded grey.
    """
    name = _quat_channel(stream, channel)
    q = stream[name]
    fig, (axis,) = _target_axes(ax, 1, "an orientation plot", figsize)
    t = stream.time
    if reference is None:
        ypr = unwrapped_ypr_deg(q)
        for k, label in enumerate(("yaw_deg", "pitch_deg", "roll_deg")):
            axis.plot(t, ypr[:, k], lw=0.8, label=label)
        axis.set_ylabel("angle [deg]")
        axis.set_title(f"{name}: yaw, pitch, roll (z-y'-x'', unwrapped)")
        bad = ~np.isfinite(ypr).all(axis=1)
    else:
        if isinstance(reference, str):
            ref_name, q_ref = reference, stream[_quat_channel(stream, reference)]
        else:
            ref_name, q_ref = "reference", np.asarray(reference, dtype=np.float64)
            if q_ref.shape != q.shape:
                raise ValidationError(f"reference must have the shape of {name!r}, {q.shape}; got {q_ref.shape}")
        err = angle_error_deg(q, q_ref)
        axis.plot(t, err, lw=0.8, label=f"angle_error_deg ({name} to {ref_name})")
        axis.set_ylabel("error [deg]")
        axis.set_title(f"{name} against {ref_name}")
        bad = ~np.isfinite(err)
    if bad.any():
        _shade_gaps(axis, t, bad)
    axis.set_xlabel("time [s]")
    axis.legend(loc="upper right", fontsize="small")
    return fig
