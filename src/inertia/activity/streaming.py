"""Classification of recordings too long for memory: the features and the online phase fed chunk by chunk.

:class:`StreamingClassifier` computes exactly what :meth:`ActivityModel.classify` computes on the whole recording
(the same labels, bit for bit), holding only a bounded context:

- calibration and the p-feature (eq. in ch. 3.2.2: ``alpha_main / |alpha|``) are per sample;
- the causal Butterworth low-pass carries its second-order-section state from one chunk to the next (and restarts
  in its steady state after a NaN gap, as :func:`~inertia.activity.features.lowpass` does);
- the dev-feature (eqs. 3.1-3.2) is a centred window of ``2 s + 1`` samples: a sample's value is final once ``s``
  samples after it have arrived; its window sums are differences of the running cumulative sums, continued across
  chunks so that they are the very numbers the whole-recording cumulative sums hold;
- the online phase (coarse classification, refinement, priorities) runs in
  :class:`~inertia.activity._threshold.OnlineThreshold`, whose bounded delay is the refinement's.

:func:`classify_file` streams a Parquet stream file (:mod:`inertia.core.chunks`) through it in chunks of rows and
returns the label track as runs and the non-wear periods (:mod:`inertia.activity.cohort`); any other file is read
whole by :func:`read_acc` and classified in memory. :class:`ClassifyPipeline` is the per-recording job of
``inertia activity classify FILE_OR_DIR... --out DIR`` on :func:`inertia.batch.run_batch`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from inertia.activity._threshold import OnlineThreshold
from inertia.activity.cohort import START_TIME_KEY, LabelTrack, NonWear, RecordingSummary, RunLengths, summarize
from inertia.activity.features import _axis, _half, _valid_runs, calibrate, lowpass_sos
from inertia.activity.model import ActivityModel
from inertia.core.errors import ValidationError
from inertia.core.units import check_plausible

__all__ = ["CHUNK_ROWS", "ClassifiedRecording", "ClassifyPipeline", "StreamingClassifier", "classify_file",
           "read_acc"]

CHUNK_ROWS = 1 << 18
"""Default rows per chunk of :func:`classify_file` (87 min at 50 Hz; a week of 3 nodes peaks at about 0.5 GB RSS,
and runs faster than with 4 times larger chunks: docs/activity.md)."""


PLAUSIBLE_EVERY = 97
"""The unit check (:func:`~inertia.core.units.check_plausible`, a median norm) looks at every 97th sample of a chunk."""


def _finite_rows(a: NDArray[np.float64]) -> NDArray[np.bool_]:
    """``np.isfinite(a).all(axis=1)``, column by column (faster for a few columns)."""
    ok = np.isfinite(a[:, 0]) if a.shape[1] else np.ones(a.shape[0], dtype=bool)
    for j in range(1, a.shape[1]):
        ok &= np.isfinite(a[:, j])
    return ok


class _Node:
    """One node's carried state: the filter's sections and the dev-feature's running sums."""

    def __init__(self, half: int) -> None:
        self.zi: NDArray[np.float64] | None = None  # filter state after the last sample (None: not in a run)
        self.half = half
        self.base = 0  # global index of cum[0] (cumulative sums over samples [0, base + j))
        self.cum = [np.zeros(1), np.zeros(1), np.zeros(1)]  # counts, sums, sums of squares
        self.norm = np.zeros(0)  # norms of samples [base, seen)


class StreamingClassifier:
    """The labels of :meth:`ActivityModel.classify`, computed chunk by chunk in bounded memory.

    Parameters
    ----------
    model
        A trained model.
    rate_hz
        The recording's rate (Hz); it must be the model's (resample first, or classify in memory).

    Examples
    --------
    >>> import numpy as np
    >>> from inertia.activity.streaming import StreamingClassifier
    >>> def stream(model, acc, k):  # acc: node -> (n, 3) m/s^2
    ...     sc = StreamingClassifier(model, model.rate_hz)
    ...     n = len(next(iter(acc.values())))
    ...     parts = [sc.update({m: a[i:i + k] for m, a in acc.items()}) for i in range(0, n, k)]
    ...     return np.concatenate(parts + [sc.finish()])  # codes into sc.classes, -1 null
    """

    def __init__(self, model: ActivityModel, rate_hz: float) -> None:
        if abs(float(rate_hz) - model.rate_hz) > 1e-9:
            raise ValidationError(f"streamed classification runs at the model's rate ({model.rate_hz:g} Hz); the "
                                  f"recording is at {rate_hz:g} Hz: resample it first, or classify it in memory")
        self.model = model
        self.rate_hz = model.rate_hz
        self.classes = [str(c) for c in model.classifier.classes_]
        self._sos = lowpass_sos(self.rate_hz, model.cutoff_hz)
        self._zi0 = signal.sosfilt_zi(self._sos)
        half = _half(model.dev_window_s, self.rate_hz)
        self._half = half
        self._nodes = {nf.node: _Node(half) for nf in model.nodes}
        self._online = OnlineThreshold(model.classifier)
        self._n_features = sum(len(nf.kinds) for nf in model.nodes)
        self._p: dict[str, NDArray[np.float64]] = {nf.node: np.zeros(0) for nf in model.nodes}  # from row `done`
        self._seen = 0  # samples received
        self._done = 0  # feature rows handed to the online phase
        self._bad = np.zeros(0, dtype=bool)  # rows handed over whose label is yet to come: missing features
        self.n_bad = 0
        self._finished = False

    # ---- features --------------------------------------------------------------------------------------------
    def _lowpass(self, st: _Node, a: NDArray[np.float64]) -> NDArray[np.float64]:
        k = a.shape[0]
        runs = _valid_runs(_finite_rows(a))
        carried, st.zi = st.zi, None
        if len(runs) == 1 and runs[0] == (0, k):  # no gap: one call, no NaN canvas
            zi = carried if carried is not None else self._zi0[:, :, None] * a[0][None, None, :]
            out, st.zi = signal.sosfilt(self._sos, a, axis=0, zi=zi)
            return np.asarray(out)
        out = np.full_like(a, np.nan)
        for b, e in runs:
            zi = carried if (b == 0 and carried is not None) else self._zi0[:, :, None] * a[b][None, None, :]
            out[b:e], zf = signal.sosfilt(self._sos, a[b:e], axis=0, zi=zi)
            if e == k:
                st.zi = zf
        return out

    def _extend(self, st: _Node, norm: NDArray[np.float64]) -> None:
        ok = np.isfinite(norm)
        z = np.where(ok, norm, 0.0)
        c0, c1, c2 = st.cum
        st.cum = [np.concatenate([c0, np.cumsum(np.concatenate([[c0[-1]], ok.astype(np.float64)]))[1:]]),
                  np.concatenate([c1, np.cumsum(np.concatenate([[c1[-1]], z]))[1:]]),
                  np.concatenate([c2, np.cumsum(np.concatenate([[c2[-1]], z * z]))[1:]])]
        st.norm = np.concatenate([st.norm, norm])

    def _dev(self, st: _Node, lo_i: int, hi_i: int, n: int) -> NDArray[np.float64]:
        """Dev-feature of samples ``[lo_i, hi_i)`` given ``n`` samples (the recording's total once finished)."""
        h, b = st.half, st.base
        c0, c1, c2 = st.cum
        if lo_i - h >= 0 and hi_i + h <= n:  # no window cut at a border: contiguous slices, no gathers
            lo, hi = slice(lo_i - h - b, hi_i - h - b), slice(lo_i + h + 1 - b, hi_i + h + 1 - b)
        else:
            i = np.arange(lo_i, hi_i)
            lo, hi = np.maximum(i - h, 0) - b, np.minimum(i + h + 1, n) - b  # type: ignore[assignment]
        cnt, s1, s2 = c0[hi] - c0[lo], c1[hi] - c1[lo], c2[hi] - c2[lo]
        with np.errstate(invalid="ignore", divide="ignore"):
            var = (s2 - s1 * s1 / cnt) / (cnt - 1)
        out = np.sqrt(np.maximum(var, 0.0))
        out[(cnt < 2) | ~np.isfinite(st.norm[lo_i - b: hi_i - b])] = np.nan
        return out

    def _trim(self, st: _Node) -> None:
        keep = max(0, self._done - st.half)
        cut = keep - st.base
        if cut > 0:
            st.cum = [c[cut:] for c in st.cum]
            st.norm = st.norm[cut:]
            st.base = keep

    def _rows(self, upto: int, n: int) -> NDArray[np.float64]:
        rows = np.empty((upto - self._done, self._n_features), order="F")  # filled column by column
        j = 0
        for nf in self.model.nodes:
            st = self._nodes[nf.node]
            for kind in nf.kinds:
                rows[:, j] = self._p[nf.node][: upto - self._done] if kind == "p" else self._dev(st, self._done, upto,
                                                                                                   n)
                j += 1
        for nf in self.model.nodes:
            self._p[nf.node] = self._p[nf.node][upto - self._done:]
        self._done = upto
        for st in self._nodes.values():
            self._trim(st)
        return rows

    def _label(self, rows: NDArray[np.float64], final: bool) -> NDArray[np.int64]:
        bad = ~_finite_rows(rows)
        self.n_bad += int(bad.sum())
        self._bad = np.concatenate([self._bad, bad])
        codes = self._online.update(rows) if rows.shape[0] else np.zeros(0, np.int64)
        if final:
            codes = np.concatenate([codes, self._online.finish()])
        codes = codes.copy()
        codes[self._bad[: codes.size]] = -1
        self._bad = self._bad[codes.size:]
        return codes

    # ---- public ----------------------------------------------------------------------------------------------
    def update(self, acc: Mapping[str, ArrayLike]) -> NDArray[np.int64]:
        """Add the next ``(k, 3)`` samples (m/s^2) of every model node; return the codes that became final.

        Codes index :attr:`classes`; ``-1`` is null (nothing detected, or a sample with missing data). Codes come
        out in order, a bounded number of samples behind the input (the dev window's half and the refinement).
        """
        if self._finished:
            raise ValidationError("the stream has finished: start a new StreamingClassifier")
        missing = [nf.node for nf in self.model.nodes if nf.node not in acc]
        if missing:
            raise ValidationError(f"the recording has no node(s) {', '.join(missing)} the model needs (model "
                                  f"nodes: {', '.join(nf.node for nf in self.model.nodes)}); map names with "
                                  "--nodes REC=MODEL")
        k = None
        for nf in self.model.nodes:
            a = np.asarray(acc[nf.node], dtype=np.float64)
            if k is None:
                k = a.shape[0]
            if a.ndim != 2 or a.shape != (k, 3):
                raise ValidationError(f"node {nf.node}: chunk of shape {a.shape}, expected ({k}, 3) (every node the "
                                      "same samples)")
            check_plausible(a[::PLAUSIBLE_EVERY], "m/s^2", name=f"{nf.node}.acc")
            st = self._nodes[nf.node]
            identity = not any(nf.offset) and all(g == 1 for g in nf.gain)  # (a - 0) * 1 is a, bit for bit
            f = self._lowpass(st, a if identity else calibrate(a, nf.offset, nf.gain))
            x, y, z = f[:, 0], f[:, 1], f[:, 2]
            norm = np.sqrt(x * x + y * y + z * z)  # np.linalg.norm(f, axis=1)'s sum, in its order
            if "p" in nf.kinds:  # p_feature's arithmetic, on the norm computed once
                ax, sign = _axis(nf.axis)
                with np.errstate(invalid="ignore", divide="ignore"):
                    p = np.where(norm > 0, sign * f[:, ax] / norm, np.nan)
                self._p[nf.node] = np.concatenate([self._p[nf.node], p])
            self._extend(st, norm)
        self._seen += k or 0
        upto = max(self._done, self._seen - self._half)
        return self._label(self._rows(upto, self._seen), final=False)

    def finish(self) -> NDArray[np.int64]:
        """The codes of every sample still pending (the recording has ended)."""
        if self._finished:
            return np.zeros(0, np.int64)
        self._finished = True
        return self._label(self._rows(self._seen, self._seen), final=True)


@dataclass
class ClassifiedRecording:
    """A classified recording: its label track (runs), non-wear periods and what was handled.

    Attributes
    ----------
    track
        The classifier's labels as runs, at the model's rate.
    nonwear_s
        ``(starts, ends)`` of the non-wear periods (s from the first sample).
    start_time
        The recording's start (ISO 8601) when its metadata says.
    classes
        The model's classes.
    notes
        What was handled (resampling, missing samples, streaming).
    """

    track: LabelTrack
    nonwear_s: tuple[NDArray[np.float64], NDArray[np.float64]]
    start_time: str | None
    classes: list[str]
    notes: list[str] = field(default_factory=list)
    nonwear: NonWear | None = None

    def summary(self, name: str = "") -> tuple[RecordingSummary, LabelTrack]:
        """:func:`~inertia.activity.cohort.summarize` of this recording (and the track with non-wear marked)."""
        return summarize(self.track, self.nonwear_s, name=name, start_time=self.start_time, classes=self.classes,
                         nonwear=self.nonwear, notes=self.notes)


def _sensor_map(nodes: Mapping[str, str] | Iterable[tuple[str, str]] | None) -> dict[str, str]:
    return dict(nodes.items() if isinstance(nodes, Mapping) else (nodes or ()))


def read_acc(path: str | PathLike[str], nodes: Mapping[str, str] | None = None
             ) -> tuple[dict[str, NDArray[np.float64]], float, dict[str, Any]]:
    """Every accelerometer of a recording any inertia reader opens, in m/s^2: ``({node: (n, 3)}, rate_hz, metadata)``.

    ``nodes`` maps a recording sensor to a model node (``{"thigh_r": "right_leg"}``); other sensors keep their name.
    """
    from inertia.io.open import open_recording

    mapping = dict(nodes or {})
    acc: dict[str, NDArray[np.float64]] = {}
    rate = None
    meta: dict[str, Any] = {}
    for stream in open_recording(Path(path)).values():
        for name in stream.channel_names:
            if stream.channel(name).kind != "acc":
                continue
            if stream.rate is None:
                raise ValidationError(f"{path}: {name} is irregular; resample the recording first")
            acc[mapping.get(name.rsplit(".", 1)[0], name.rsplit(".", 1)[0])] = stream.channel(name).to_si().data
            rate = stream.rate
            meta = stream.metadata
    if rate is None:
        raise ValidationError(f"{path}: no accelerometer channel found")
    return acc, float(rate), dict(meta)


def _start(meta: Mapping[str, Any]) -> str | None:
    v = meta.get(START_TIME_KEY)
    return None if v is None else str(v)


def classify_memory(model: ActivityModel, acc: Mapping[str, ArrayLike], rate_hz: float,
                    metadata: Mapping[str, Any] | None = None) -> ClassifiedRecording:
    """:meth:`ActivityModel.classify` on whole arrays, as a :class:`ClassifiedRecording` (with its non-wear)."""
    labels, notes = model.classify(acc, rate_hz)
    nw = NonWear(rate_hz)
    nw.update({nf.node: np.asarray(acc[nf.node], dtype=np.float64) for nf in model.nodes})
    classes = [str(c) for c in model.classifier.classes_]
    return ClassifiedRecording(LabelTrack.from_labels(labels, model.rate_hz), nw.finish(), _start(metadata or {}),
                               classes, notes, nw)


def classify_file(model: ActivityModel, path: str | PathLike[str], *, nodes: Mapping[str, str] | None = None,
                  chunk_rows: int = CHUNK_ROWS, progress: Any = None) -> ClassifiedRecording:
    """Classify a recording file: a Parquet stream file at the model's rate in chunks of ``chunk_rows`` rows
    (bounded memory), any other file (or another rate) whole, in memory. The labels are the same either way.

    Parameters
    ----------
    model
        A trained model.
    path
        A recording file.
    nodes
        Recording sensor -> model node names.
    chunk_rows
        Rows per chunk of a streamed file.
    progress
        Called with ``(samples_done, samples_total)`` after each chunk of a streamed file.
    """
    from inertia.core import chunks

    p = Path(path)
    mapping = _sensor_map(nodes)
    if p.suffix.lower() != ".parquet":
        acc, rate, meta = read_acc(p, mapping)
        return classify_memory(model, acc, rate, meta)
    header = chunks.read_header(p)
    acc_channels = {nm: spec for nm, spec in header.channels.items() if spec.kind == "acc"}
    if not acc_channels:
        raise ValidationError(f"{p}: no accelerometer channel found")
    if header.rate is None:
        raise ValidationError(f"{p}: the accelerometers are irregular; resample the recording first")
    by_node = {mapping.get(nm.rsplit(".", 1)[0], nm.rsplit(".", 1)[0]): nm for nm in acc_channels}
    if abs(header.rate - model.rate_hz) > 1e-9:
        acc, rate, meta = read_acc(p, mapping)
        return classify_memory(model, acc, rate, meta)
    need = {nf.node: by_node.get(nf.node) for nf in model.nodes}
    missing = [k for k, v in need.items() if v is None]
    if missing:
        raise ValidationError(f"the recording has no node(s) {', '.join(missing)} the model needs (model nodes: "
                              f"{', '.join(need)}; recording: {', '.join(by_node)}); map names with --nodes REC=MODEL")
    sc = StreamingClassifier(model, header.rate)
    nw = NonWear(header.rate)
    runs = RunLengths()
    done = 0
    for _, data in _prefetched(chunks.iter_chunks(p, chunk_rows, list(need.values()))):
        acc = {node: _si(data[ch], acc_channels[ch].unit) for node, ch in need.items()}
        runs.update(sc.update(acc))
        nw.update(acc)
        done += next(iter(acc.values())).shape[0]
        if progress is not None:
            progress(done, header.n)
    runs.update(sc.finish())
    notes = [f"streamed in chunks of {chunk_rows} rows"]
    if sc.n_bad:
        notes.append(f"{sc.n_bad} samples with missing data (NaN) labelled null")
    return ClassifiedRecording(LabelTrack.from_codes(runs, sc.classes, model.rate_hz), nw.finish(),
                               _start(header.metadata), sc.classes, notes, nw)


def _si(data: NDArray[np.float64], unit: str) -> NDArray[np.float64]:
    """An accelerometer chunk in m/s^2 (converted once, at the boundary; no copy when it is in m/s^2 already)."""
    from inertia.core.units import convert, normalize_unit

    return data if normalize_unit(unit) == "m/s^2" else np.asarray(convert(data, unit, "m/s^2"))


def _prefetched(items: Iterator[Any]) -> Iterator[Any]:
    """``items``, the next one read in a thread while the current one is processed (Parquet decoding releases the
    GIL): one chunk more in memory, the reading hidden behind the classification on a second core."""
    from concurrent.futures import ThreadPoolExecutor

    end = object()
    with ThreadPoolExecutor(1, thread_name_prefix="inertia-read") as ex:
        fut = ex.submit(next, items, end)
        while True:
            item = fut.result()
            if item is end:
                return
            fut = ex.submit(next, items, end)
            yield item


def labels_path(summary_path: str | PathLike[str]) -> Path:
    """``<name>.labels.csv`` beside the summary ``<name>.summary.json``."""
    p = Path(summary_path)
    stem = p.name[: -len(".summary.json")] if p.name.endswith(".summary.json") else p.stem
    return p.with_name(stem + ".labels.csv")


@dataclass
class CohortOutput:
    """One recording's outputs: ``save(path)`` writes the labels CSV beside the summary JSON ``path``."""

    summary: RecordingSummary
    track: LabelTrack

    @property
    def n(self) -> int:
        """Labelled samples."""
        return self.track.n

    def save(self, path: str | PathLike[str]) -> Path:
        """Write ``<name>.labels.csv`` (the track with non-wear marked), then the summary at ``path``
        (``<name>.summary.json``)."""
        p = Path(path)
        self.track.to_csv(labels_path(p))
        self.summary.to_json(p)
        return p


@dataclass(frozen=True)
class ClassifyPipeline:
    """``path -> CohortOutput``: classify a recording (:func:`classify_file`) and summarise it, for
    :func:`inertia.batch.run_batch` (picklable; the model's SHA-256 is part of its parameters, so another model
    redoes the outputs).

    Parameters
    ----------
    model_path
        A model written by ``inertia activity train``.
    nodes
        ``(recording sensor, model node)`` pairs.
    chunk_rows
        Rows per chunk of a streamed (Parquet) file.
    """

    model_path: str
    nodes: tuple[tuple[str, str], ...] = ()
    chunk_rows: int = CHUNK_ROWS
    model_sha256: str = ""

    def __post_init__(self) -> None:
        p = Path(self.model_path)
        try:
            digest = hashlib.sha256(p.read_bytes()).hexdigest()
        except OSError as e:
            raise ValidationError(f"model {str(p)!r}: cannot read ({e.strerror})") from None
        ActivityModel.load(p)
        if self.model_sha256 and self.model_sha256 != digest:
            raise ValidationError(f"model {str(p)!r} changed (SHA-256 {digest}, expected {self.model_sha256})")
        object.__setattr__(self, "model_sha256", digest)
        if isinstance(self.chunk_rows, bool) or not isinstance(self.chunk_rows, int) or self.chunk_rows < 1:
            raise ValidationError(f"chunk_rows must be a whole number >= 1, got {self.chunk_rows!r}")

    def get_params(self) -> dict[str, Any]:
        """What a batch's completion record compares: the model (path and SHA-256) and the node names; not
        ``chunk_rows``, which changes memory, not results."""
        return {"model_path": self.model_path, "model_sha256": self.model_sha256, "nodes": [list(p) for p in
                                                                                            self.nodes]}

    def companions(self, output: str | PathLike[str]) -> list[Path]:
        """The files written beside ``output`` (the summary): its labels CSV, which a failed re-run removes too."""
        return [labels_path(output)]

    def __call__(self, path: str | PathLike[str]) -> CohortOutput:
        """Classify and summarise the recording at ``path``."""
        model = ActivityModel.load(self.model_path)
        rec = classify_file(model, path, nodes=dict(self.nodes), chunk_rows=self.chunk_rows)
        summary, track = rec.summary(Path(path).name)
        return CohortOutput(summary, track)


def cohort_summaries(out_dir: str | PathLike[str], outputs: Sequence[str]) -> list[RecordingSummary]:
    """The summaries written at ``outputs`` (paths of ``.summary.json`` files under ``out_dir``)."""
    base = Path(out_dir)
    return [RecordingSummary.from_json(base / o if not Path(o).is_absolute() else Path(o)) for o in outputs]
