"""Sliding windows over a regular :class:`~inertia.core.stream.SensorStream`, with the label of each window.

The activity classifier (thesis ch. 3: features over fixed windows of labelled multi-sensor streams) and any
windowed feature extraction stand on this: :func:`sliding_windows` cuts every selected channel into windows without
copying (a strided view), and gives each window its start/stop time, its majority label of a track, the fraction of
the window that label covers, and whether the window holds any NaN sample.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import SensorStream

__all__ = ["Windows", "sliding_windows"]


@dataclass(frozen=True, eq=False)
class Windows(ResultMixin):
    """Windows of a stream.

    Attributes
    ----------
    data : ``{channel: array (n_windows, window_samples, k)}`` (read-only views into the stream's arrays; scalar
        channels give ``(n_windows, window_samples)``).
    start, stop : window start time and the time of its last sample (s), shape ``(n_windows,)``.
    start_index : index of each window's first sample in the stream.
    labels : majority label of ``track`` per window (``""`` where unlabelled), shape ``(n_windows,)``.
    label_fraction : fraction of the window's samples carrying that label, in ``[0, 1]``.
    valid : True where no selected channel has a NaN sample in the window.
    rate : the stream's rate (Hz); ``window_samples``, ``step_samples``: the window length and hop in samples.
    """

    data: dict[str, NDArray[Any]]
    start: NDArray[np.float64]
    stop: NDArray[np.float64]
    start_index: NDArray[np.int64]
    labels: NDArray[np.str_]
    label_fraction: NDArray[np.float64]
    valid: NDArray[np.bool_]
    rate: float
    window_samples: int
    step_samples: int

    def __len__(self) -> int:
        return int(self.start.size)

    def to_pandas(self, *, subject: Any = None, features: Mapping[str, Any] | None = None) -> Any:
        """One row per window (``start_s``, ``stop_s``, ``start_index``, ``label``, ``label_fraction``, ``valid``,
        then ``subject`` and ``features`` columns when given: ``{name: (n_windows,) or (n_windows, k) array}``) as a
        :class:`pandas.DataFrame`; see :func:`inertia.core.pandas.windows_to_pandas`."""
        from inertia.core._pandas import windows_to_pandas

        return windows_to_pandas(self, subject=subject, features=features)

    def select(self, mask: NDArray[np.bool_]) -> Windows:
        """Only the windows where ``mask`` is True (e.g. ``w.select(w.valid & (w.label_fraction == 1))``)."""
        m = np.asarray(mask, dtype=bool)
        if m.shape != self.start.shape:
            raise ValidationError(f"mask must have shape {self.start.shape}, got {m.shape}")
        return Windows({k: v[m] for k, v in self.data.items()}, self.start[m], self.stop[m], self.start_index[m],
                       self.labels[m], self.label_fraction[m], self.valid[m], self.rate, self.window_samples,
                       self.step_samples)


def sliding_windows(
    stream: SensorStream,
    length: float,
    step: float | None = None,
    *,
    channels: Sequence[str] | None = None,
    track: str = "activity",
) -> Windows:
    """Cut a regular ``stream`` into windows of ``length`` seconds every ``step`` seconds (default: ``length``,
    i.e. no overlap; ``step = length / 2`` gives the common 50 % overlap).

    Lengths are rounded to whole samples (``round(length * rate)``); a last partial window is dropped. Label and
    mask channels (kinds ``label``/``mask``) are windowed like the others. Raises :class:`ValidationError` for an
    irregular stream (resample it first), a window longer than the stream or a non-positive length/step.
    """
    if stream.rate is None:
        raise ValidationError("sliding_windows needs a regular stream; resample() an irregular one first")
    if not (np.isfinite(length) and length > 0):
        raise ValidationError(f"length must be a positive number of seconds, got {length}")
    step = length if step is None else step
    if not (np.isfinite(step) and step > 0):
        raise ValidationError(f"step must be a positive number of seconds, got {step}")
    rate = stream.rate
    win = round(length * rate)
    hop = round(step * rate)
    if win < 1 or hop < 1:
        raise ValidationError(f"length {length} s and step {step} s must each span at least one sample at {rate} Hz")
    if win > stream.n:
        raise ValidationError(f"a {length} s window ({win} samples) is longer than the stream ({stream.n} samples)")
    names = list(channels) if channels is not None else stream.channel_names
    starts = np.arange(0, stream.n - win + 1, hop, dtype=np.int64)
    data: dict[str, NDArray[Any]] = {}
    valid = np.ones(starts.size, dtype=bool)
    for nm in names:
        arr = stream[nm]
        # sliding_window_view puts the window axis last: (n - win + 1, [k,] win) -> (n_windows, win, [k])
        view = sliding_window_view(arr, win, axis=0)[::hop]  # a strided view: no copy
        view = np.moveaxis(view, -1, 1)
        data[nm] = view
        if arr.dtype.kind == "f":
            bad = ~np.isfinite(view)
            valid &= ~(bad.reshape(starts.size, -1).any(axis=1))
    labels_per_sample = stream.labels_at(track=track)
    labels, fraction = _majority(labels_per_sample, starts, win)
    t = stream.time
    return Windows(data, t[starts], t[starts + win - 1], starts, labels, fraction, valid, rate, win, hop)


def _majority(labels: NDArray[np.str_], starts: NDArray[np.int64], win: int) -> tuple[NDArray[np.str_],
                                                                                     NDArray[np.float64]]:
    """Majority label per window and its share, via cumulative counts per distinct label (O(n · labels))."""
    uniq, codes = np.unique(labels, return_inverse=True)
    best = np.zeros(starts.size, dtype=np.int64)
    best_count = np.full(starts.size, -1, dtype=np.int64)
    for k in range(uniq.size):
        csum = np.concatenate([[0], np.cumsum(codes == k)])
        count = csum[starts + win] - csum[starts]
        # prefer a real label over "" on ties ("" sorts first, so a later k wins ties)
        better = count >= best_count if uniq[k] != "" else count > best_count
        best = np.where(better, k, best)
        best_count = np.where(better, count, best_count)
    return uniq[best].astype(str), best_count / float(win)
