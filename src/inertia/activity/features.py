"""Features of the threshold classifier (thesis ch. 3.2.2) and of its baselines (ch. 3.3.1).

Implements, per node (one tri-axial accelerometer, m/s^2, sensor frame):

- calibration: ``(acc - offset) * gain`` per axis; :func:`gain_from_static` scales a static period to 1 g;
- low-pass filtering: a causal Butterworth filter (order 2, 5 Hz by default: :data:`CUTOFF_HZ`) run as
  second-order sections, started in its steady state on the first sample of every run of valid samples (a NaN
  gap restarts it), so that the batch and the sample-by-sample paths give the same numbers;
- the **p-feature** ``acc_i^(p) = alpha_{main,i} / |alpha_i|`` (dimensionless, in [-1, 1]): the component along
  the segment's main axis, a signed axis name (``"x"``, ``"-y"``, ...) that is configuration;
  :func:`main_axis` finds it from a static standing period;
- the **dev-feature** ``sigma_i(s)`` (eqs. 3.1-3.2): the standard deviation of the acceleration norm in a window
  of ``L = 2 s + 1`` samples centred at ``i``, in m/s^2 (the thesis works in g; g appears only in names that say
  so). Eq. 3.2 as printed divides the window's sum by ``L - 1``; the text means the window's mean, so ``mu``
  divides by ``L`` (by the number of samples present), and eq. 3.1 keeps ``L - 1`` (the unbiased estimate).
  Borders: near the ends of the stream (and of a NaN gap) the window is cut to the samples that exist, and
  ``sigma`` is NaN when fewer than 2 samples remain or the centre sample is missing;
- the baselines' features: centred moving means of every acceleration axis (ch. 3.3.1) and, for the modern
  baseline, mean/std/min/max/energy of the norm and of each axis (:func:`har_features`).

Which node gets which feature follows the thesis's rule: both features on the main vertical segments (back, thigh,
shank), the dev-feature only elsewhere (:func:`thesis_kinds`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from inertia.core.errors import ValidationError
from inertia.core.units import STANDARD_GRAVITY, as_vectors

__all__ = [
    "CUTOFF_HZ",
    "DEV_WINDOW_S",
    "FeatureTable",
    "NodeFeatures",
    "calibrate",
    "dev_feature",
    "feature_table",
    "gain_from_static",
    "har_features",
    "lowpass",
    "main_axis",
    "moving_mean",
    "p_feature",
    "thesis_kinds",
]

CUTOFF_HZ = 5.0
"""Default low-pass cut-off (Hz) of :func:`lowpass` (the thesis does not state its filter)."""
DEV_WINDOW_S = 1.0
"""Default length of the dev-feature's window (s): ``L = 2 s + 1`` with ``s = round(DEV_WINDOW_S * rate / 2)``."""

VERTICAL_SEGMENTS = ("torso", "back", "trunk", "chest", "pelvis", "waist", "hip", "thigh", "leg", "shank", "tibia",
                     "phone")
"""Name parts of the thesis's 'main vertical segments' (both features); any other node gets the dev-feature only."""


def _acc(acc: ArrayLike, name: str = "acc") -> NDArray[np.float64]:
    return as_vectors(acc, name, "m/s^2")


def calibrate(acc: ArrayLike, offset: ArrayLike = 0.0, gain: ArrayLike = 1.0) -> NDArray[np.float64]:
    """Calibrated acceleration ``(acc - offset) * gain``.

    Parameters
    ----------
    acc
        ``(n, 3)`` acceleration, m/s^2, sensor frame.
    offset
        Bias per axis (m/s^2), scalar or ``(3,)``.
    gain
        Scale per axis (dimensionless), scalar or ``(3,)``.
    """
    return (_acc(acc) - np.asarray(offset, dtype=np.float64)) * np.asarray(gain, dtype=np.float64)


def gain_from_static(acc_static: ArrayLike, g: float = STANDARD_GRAVITY) -> float:
    """The scalar gain that makes the mean norm of a static period equal to ``g`` (m/s^2)."""
    a = _acc(acc_static, "acc_static")
    norm = np.nanmean(np.linalg.norm(a, axis=1))
    if not np.isfinite(norm) or norm <= 0:
        raise ValidationError("the static period has no finite, non-zero acceleration")
    return float(g / norm)


def _valid_runs(ok: NDArray[np.bool_]) -> list[tuple[int, int]]:
    d = np.diff(np.r_[0, ok.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def lowpass_sos(rate_hz: float, cutoff_hz: float = CUTOFF_HZ, order: int = 2) -> NDArray[np.float64]:
    """Second-order sections of the Butterworth low-pass (``scipy.signal.butter``)."""
    if not (0 < cutoff_hz < rate_hz / 2):
        raise ValidationError(f"cutoff_hz must be in (0, {rate_hz / 2}) Hz (half the rate), got {cutoff_hz}")
    return np.asarray(signal.butter(order, cutoff_hz, fs=rate_hz, output="sos"))


def lowpass(x: ArrayLike, rate_hz: float, cutoff_hz: float = CUTOFF_HZ, order: int = 2) -> NDArray[np.float64]:
    """Causal Butterworth low-pass along time, restarted (steady state) at every run of finite samples.

    Parameters
    ----------
    x
        ``(n,)`` or ``(n, k)`` signal (any unit; the output has the same). NaN rows stay NaN.
    rate_hz
        Sampling rate (Hz).
    cutoff_hz, order
        Cut-off (Hz) and order of the filter.
    """
    a = np.asarray(x, dtype=np.float64)
    sos = lowpass_sos(rate_hz, cutoff_hz, order)
    flat = a.reshape(a.shape[0], -1)
    out = np.full_like(flat, np.nan)
    zi0 = signal.sosfilt_zi(sos)  # (n_sections, 2): steady state for a unit step
    for b, e in _valid_runs(np.isfinite(flat).all(axis=1)):
        zi = zi0[:, :, None] * flat[b][None, None, :]
        out[b:e], _ = signal.sosfilt(sos, flat[b:e], axis=0, zi=zi)
    return out.reshape(a.shape)


def main_axis(acc_static: ArrayLike) -> str:
    """The signed sensor axis closest to the direction of gravity's reaction in a static standing period.

    Returns ``"x"``, ``"-x"``, ``"y"``, ... : the axis whose mean (specific force, pointing up when still) has the
    largest magnitude, with its sign. For a sensor on a vertical segment this is the segment's main axis.
    """
    m = np.nanmean(_acc(acc_static, "acc_static"), axis=0)
    if not np.all(np.isfinite(m)):
        raise ValidationError("the static period has no finite samples")
    k = int(np.argmax(np.abs(m)))
    return ("-" if m[k] < 0 else "") + "xyz"[k]


def _axis(axis: str) -> tuple[int, float]:
    if axis not in ("x", "y", "z", "-x", "-y", "-z"):
        raise ValidationError(f"main axis must be one of x, y, z, -x, -y, -z, got {axis!r}")
    return "xyz".index(axis[-1]), (-1.0 if axis.startswith("-") else 1.0)


def p_feature(acc: ArrayLike, axis: str) -> NDArray[np.float64]:
    """The p-feature: the normalised acceleration component along ``axis`` (dimensionless, in [-1, 1]).

    Parameters
    ----------
    acc
        ``(n, 3)`` acceleration (m/s^2, sensor frame), already low-pass filtered.
    axis
        Signed main axis of the segment (``"y"``, ``"-x"``, ...).
    """
    a = _acc(acc)
    k, sign = _axis(axis)
    norm = np.linalg.norm(a, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, sign * a[:, k] / norm, np.nan)


def _half(window_s: float, rate_hz: float) -> int:
    if not (np.isfinite(window_s) and window_s > 0):
        raise ValidationError(f"window_s must be a positive number of seconds, got {window_s}")
    return max(1, round(window_s * rate_hz / 2))


def _window_sums(v: NDArray[np.float64], s: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                            NDArray[np.float64]]:
    """Count, sum and sum of squares of the finite values in ``[i - s, i + s]`` (cut at the borders)."""
    n = v.shape[0]
    ok = np.isfinite(v)
    z = np.where(ok, v, 0.0)
    c = np.concatenate([[0], np.cumsum(ok, dtype=np.float64)])
    c1 = np.concatenate([[0.0], np.cumsum(z)])
    c2 = np.concatenate([[0.0], np.cumsum(z * z)])
    i = np.arange(n)
    lo, hi = np.maximum(i - s, 0), np.minimum(i + s + 1, n)
    return c[hi] - c[lo], c1[hi] - c1[lo], c2[hi] - c2[lo]


def dev_feature(acc: ArrayLike, rate_hz: float, window_s: float = DEV_WINDOW_S) -> NDArray[np.float64]:
    """The dev-feature (eqs. 3.1-3.2): moving standard deviation of the acceleration norm, m/s^2.

    Parameters
    ----------
    acc
        ``(n, 3)`` acceleration (m/s^2), already low-pass filtered; NaN rows are gaps.
    rate_hz
        Sampling rate (Hz).
    window_s
        Window length (s): ``s = round(window_s * rate_hz / 2)``, ``L = 2 s + 1`` samples centred on each sample.

    Returns
    -------
    ``(n,)`` standard deviation (m/s^2), ``L - 1`` in the denominator (of the samples present), the mean over the
    samples present (eq. 3.2 as the text means it, not its printed ``L - 1``); NaN where the centre is missing or
    fewer than 2 samples are present.
    """
    norm = np.linalg.norm(_acc(acc), axis=1)
    cnt, s1, s2 = _window_sums(norm, _half(window_s, rate_hz))
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (s2 - s1 * s1 / cnt) / (cnt - 1)
    out = np.sqrt(np.maximum(var, 0.0))
    out[(cnt < 2) | ~np.isfinite(norm)] = np.nan
    return out


def moving_mean(x: ArrayLike, rate_hz: float, window_s: float = DEV_WINDOW_S) -> NDArray[np.float64]:
    """Centred moving mean of every column over ``2 s + 1`` samples (cut at the borders; NaN where the centre is)."""
    a = np.asarray(x, dtype=np.float64)
    flat = a.reshape(a.shape[0], -1)
    s = _half(window_s, rate_hz)
    out = np.empty_like(flat)
    for j in range(flat.shape[1]):
        cnt, s1, _ = _window_sums(flat[:, j], s)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, j] = np.where(np.isfinite(flat[:, j]), s1 / cnt, np.nan)
    return out.reshape(a.shape)


def har_features(acc: ArrayLike, rate_hz: float, window_s: float = DEV_WINDOW_S) -> NDArray[np.float64]:
    """Standard HAR window features per sample: for x, y, z and the norm, centred mean, std, min and max.

    ``(n, 16)``, m/s^2 (std, min, max of windows of ``2 s + 1`` samples; min/max through ``scipy.ndimage``).
    """
    from scipy import ndimage

    a = _acc(acc)
    cols = np.column_stack([a, np.linalg.norm(a, axis=1)])
    s = _half(window_s, rate_hz)
    out = []
    for j in range(4):
        v = cols[:, j]
        cnt, s1, s2 = _window_sums(v, s)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = s1 / cnt
            std = np.sqrt(np.maximum((s2 - s1 * s1 / cnt) / np.maximum(cnt - 1, 1), 0.0))
        filled = np.where(np.isfinite(v), v, np.nanmean(v) if np.isfinite(v).any() else 0.0)
        out += [mean, std, ndimage.minimum_filter1d(filled, 2 * s + 1, mode="nearest"),
                ndimage.maximum_filter1d(filled, 2 * s + 1, mode="nearest")]
    res = np.column_stack(out)
    res[~np.isfinite(cols).all(axis=1)] = np.nan
    return res


def thesis_kinds(node: str) -> tuple[str, ...]:
    """The thesis's rule: ``("p", "dev")`` on a main vertical segment (back, thigh, shank), ``("dev",)`` elsewhere."""
    low = node.lower()
    return ("p", "dev") if any(k in low for k in VERTICAL_SEGMENTS) and "arm" not in low else ("dev",)


@dataclass
class NodeFeatures:
    """Which features one node contributes, and how they are computed.

    Parameters
    ----------
    node
        The node's name (a stream's sensor: ``torso``, ``left_leg``, ``phone``).
    kinds
        ``("p", "dev")``, ``("p",)`` or ``("dev",)``.
    axis
        Signed main axis for the p-feature (``"x"``, ``"-y"``, ...).
    offset, gain
        Calibration (m/s^2 per axis, dimensionless).
    """

    node: str
    kinds: tuple[str, ...] = ("p", "dev")
    axis: str = "x"
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gain: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def names(self) -> list[str]:
        """Feature names, ``<node>.p`` (dimensionless) and ``<node>.dev`` (m/s^2)."""
        return [f"{self.node}.{k}" for k in self.kinds]


@dataclass
class FeatureTable:
    """Per-sample features of one or more recordings: ``values`` is ``(n, F)`` in SI, time first.

    Attributes
    ----------
    values
        ``(n, F)``: p-features (1) and dev-features (m/s^2), in the order of ``names``.
    names, kinds
        Feature names and kinds (``"p"``/``"dev"``).
    time
        ``(n,)`` s, from each recording's start.
    labels
        ``(n,)`` class names, ``""`` where unlabelled/null.
    subject
        ``(n,)`` subject of every sample (as strings).
    rate_hz
        Sampling rate (Hz).
    """

    values: NDArray[np.float64]
    names: list[str]
    kinds: list[str]
    time: NDArray[np.float64]
    labels: NDArray[np.str_]
    subject: NDArray[np.str_]
    rate_hz: float
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.values.shape[0])

    def columns(self, names: Sequence[str]) -> FeatureTable:
        """The same samples restricted to the feature columns ``names`` (in that order)."""
        idx = [self.names.index(n) for n in names]
        return FeatureTable(self.values[:, idx], [self.names[i] for i in idx], [self.kinds[i] for i in idx],
                            self.time, self.labels, self.subject, self.rate_hz, self.extra)

    def rows(self, mask: NDArray[np.bool_]) -> FeatureTable:
        """The samples where ``mask`` is true."""
        return FeatureTable(self.values[mask], self.names, self.kinds, self.time[mask], self.labels[mask],
                            self.subject[mask], self.rate_hz, {k: v[mask] for k, v in self.extra.items()})

    @staticmethod
    def concat(tables: Sequence[FeatureTable]) -> FeatureTable:
        """Tables of the same features one after the other."""
        if not tables:
            raise ValidationError("no feature tables to join")
        t0 = tables[0]
        for t in tables[1:]:
            if t.names != t0.names or t.rate_hz != t0.rate_hz:
                raise ValidationError("feature tables with different features or rates cannot be joined")
        keys = set(t0.extra).intersection(*(t.extra for t in tables[1:])) if len(tables) > 1 else set(t0.extra)
        return FeatureTable(np.concatenate([t.values for t in tables]), list(t0.names), list(t0.kinds),
                            np.concatenate([t.time for t in tables]), np.concatenate([t.labels for t in tables]),
                            np.concatenate([t.subject for t in tables]), t0.rate_hz,
                            {k: np.concatenate([t.extra[k] for t in tables]) for k in sorted(keys)})


def feature_table(acc: Mapping[str, ArrayLike], rate_hz: float, nodes: Sequence[NodeFeatures], *,
                  labels: ArrayLike | None = None, subject: str = "", cutoff_hz: float = CUTOFF_HZ,
                  dev_window_s: float = DEV_WINDOW_S, baseline_window_s: float | None = None) -> FeatureTable:
    """Calibrate, low-pass filter and extract the p/dev features of ``nodes`` from one continuous recording.

    Parameters
    ----------
    acc
        Node name -> ``(n, 3)`` acceleration (m/s^2, sensor frame); every node the same length.
    rate_hz
        Sampling rate (Hz).
    nodes
        The nodes and their features (:class:`NodeFeatures`).
    labels
        ``(n,)`` class names (``""`` for null); default all null.
    subject
        The subject of the recording.
    cutoff_hz, dev_window_s
        Low-pass cut-off (Hz) and dev-feature window (s).
    baseline_window_s
        When given, ``extra`` also holds ``"<node>.mean"`` ``(n, 3)`` moving means of the filtered acceleration
        and ``"<node>.har"`` ``(n, 16)`` HAR features, over windows of that length (s), for the baselines.
    """
    missing = [nf.node for nf in nodes if nf.node not in acc]
    if missing:
        raise ValidationError(f"no acceleration for node(s) {', '.join(missing)}; present: {', '.join(sorted(acc))}")
    if not nodes:
        raise ValidationError("no nodes: give at least one NodeFeatures")
    n = _acc(acc[nodes[0].node], nodes[0].node).shape[0]
    cols, names, kinds = [], [], []
    extra: dict[str, NDArray[np.float64]] = {}
    for nf in nodes:
        a = _acc(acc[nf.node], nf.node)
        if a.shape[0] != n:
            raise ValidationError(f"node {nf.node} has {a.shape[0]} samples, {nodes[0].node} has {n}")
        f = lowpass(calibrate(a, nf.offset, nf.gain), rate_hz, cutoff_hz)
        for k in nf.kinds:
            if k == "p":
                cols.append(p_feature(f, nf.axis))
            elif k == "dev":
                cols.append(dev_feature(f, rate_hz, dev_window_s))
            else:
                raise ValidationError(f"feature kind must be 'p' or 'dev', got {k!r} for node {nf.node}")
            names.append(f"{nf.node}.{k}")
            kinds.append(k)
        if baseline_window_s is not None:
            extra[f"{nf.node}.mean"] = moving_mean(f, rate_hz, baseline_window_s)
            extra[f"{nf.node}.har"] = har_features(f, rate_hz, baseline_window_s)
    lab = np.full(n, "", dtype="<U32") if labels is None else np.asarray(labels).astype(str)
    if lab.shape != (n,):
        raise ValidationError(f"labels must be ({n},), got {lab.shape}")
    return FeatureTable(np.column_stack(cols), names, kinds, np.arange(n) / rate_hz, lab,
                        np.full(n, str(subject)), float(rate_hz), extra)
