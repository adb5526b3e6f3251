"""What free-living studies report from a label track: run lengths, time in activity, bouts, wear time, days.

A recording's per-sample labels (thesis ch. 3.2.2's online phase, :meth:`ActivityModel.classify`) become a
:class:`LabelTrack` of runs (``start_s, end_s, label``: one row per run, not per sample), from which
:func:`summarize` builds a :class:`RecordingSummary`:

- ``time_in_activity_s``: seconds of each label (``sit``, ``stand``, ``walk``, ``lie``, ``null`` and any other class
  of the model) **during wear time**; they add up to ``wear_time_s``;
- ``bouts``: per activity (not null), the number of runs and their durations (s); a run cut by non-wear is two bouts;
- ``wear_time_s``: the recording's duration minus its non-wear time. **Non-wear** (:class:`NonWear`) is decided as
  van Hees et al. (2011, 2013) do for wrist accelerometers, on every node: the recording is cut into 60 s blocks
  from its first sample; a block is *still* when on every node at least 2 of the 3 axes have a standard deviation
  below 13 mg (0.1275 m/s^2), or it holds no finite sample; non-wear is every run of at least 60 consecutive still
  blocks (60 min). The thesis does not treat wear time (its recordings are supervised);
- ``per_day``: the same quantities per day. When the recording's start time is known (an ISO 8601 time stamp in
  the stream's ``metadata["start_time"]``), days are calendar days in that time stamp's own UTC offset
  (``day_basis = "calendar"``: the first and last days are partial); otherwise consecutive 24 h periods from the
  first sample (``day_basis = "24h_from_start"``).

:func:`cohort_rows` and :func:`write_cohort_csv` put many summaries in one table (``cohort_summary.csv``).
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.atomic import write_text
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.results import ResultMixin

__all__ = ["ACTIVITIES", "NONWEAR", "START_TIME_KEY", "LabelTrack", "NonWear", "RecordingSummary", "RunLengths",
           "cohort_rows", "summarize", "write_cohort_csv"]

ACTIVITIES = ("sit", "stand", "walk", "lie", "null")
"""The labels every summary reports (0 s when absent), in this order; a model's other classes follow them."""
NONWEAR = "nonwear"
"""The label of non-wear periods in a labels CSV (they are left out of ``time_in_activity_s``)."""
START_TIME_KEY = "start_time"
"""Stream metadata key of the recording's start (ISO 8601, with its UTC offset, e.g. ``2026-03-02T08:00:00+01:00``)."""
NONWEAR_BLOCK_S = 60.0
NONWEAR_MIN_S = 3600.0
NONWEAR_STD_M_S2 = 0.013 * 9.80665  # 13 mg


class RunLengths:
    """Accumulates per-sample integer codes into runs, block by block (constant memory per run).

    ``update(codes)`` takes the next ``(k,)`` codes; :meth:`runs` gives ``(starts, ends, codes)`` (samples, end
    exclusive) of everything so far.
    """

    def __init__(self) -> None:
        self._starts: list[NDArray[np.int64]] = []
        self._codes: list[NDArray[np.int64]] = []
        self._n = 0
        self._last: int | None = None

    @property
    def n(self) -> int:
        """Samples seen."""
        return self._n

    def update(self, codes: ArrayLike) -> None:
        """Append the next codes."""
        c = np.asarray(codes, dtype=np.int64).ravel()
        if c.size == 0:
            return
        change = np.flatnonzero(c[1:] != c[:-1]) + 1
        starts = np.concatenate([[0], change])
        if self._last is not None and c[0] == self._last:
            starts = starts[1:]
        self._starts.append(starts + self._n)
        self._codes.append(c[starts])
        self._n += c.size
        self._last = int(c[-1])

    def runs(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """``(starts, ends, codes)`` of the runs so far (samples)."""
        s = np.concatenate(self._starts) if self._starts else np.zeros(0, np.int64)
        c = np.concatenate(self._codes) if self._codes else np.zeros(0, np.int64)
        return s, np.append(s[1:], self._n).astype(np.int64), c


@dataclass
class LabelTrack(ResultMixin):
    """A label per sample stored as runs: ``[starts[i], ends[i])`` samples (end exclusive) carry ``labels[i]``.

    Attributes
    ----------
    rate_hz
        The labels' rate (Hz): run ``i`` spans ``starts[i] / rate_hz`` to ``ends[i] / rate_hz`` s from the
        recording's first sample.
    starts, ends
        ``(n_runs,)`` sample indices; consecutive runs touch and have different labels.
    labels
        ``(n_runs,)`` label of each run.
    """

    rate_hz: float
    starts: NDArray[np.int64]
    ends: NDArray[np.int64]
    labels: list[str]

    @classmethod
    def from_labels(cls, labels: ArrayLike, rate_hz: float) -> LabelTrack:
        """The runs of ``(n,)`` per-sample labels."""
        lab = np.asarray(labels).astype(str)
        names, codes = np.unique(lab, return_inverse=True)
        rl = RunLengths()
        rl.update(codes)
        return cls.from_codes(rl, [str(v) for v in names], rate_hz)

    @classmethod
    def from_codes(cls, runs: RunLengths, names: Sequence[str], rate_hz: float) -> LabelTrack:
        """The track of accumulated codes; code ``k`` is ``names[k]``, a negative code ``"null"``."""
        s, e, c = runs.runs()
        table = [*names, "null"]
        return cls(float(rate_hz), s, e, [table[k] for k in c.tolist()])._merged()

    @property
    def n(self) -> int:
        """Samples covered."""
        return int(self.ends[-1]) if self.ends.size else 0

    def _merged(self) -> LabelTrack:
        if not self.labels:
            return self
        lab = np.asarray(self.labels, dtype=object)
        keep = np.concatenate([[True], lab[1:] != lab[:-1]])
        idx = np.flatnonzero(keep)
        ends = np.append(self.starts[idx][1:], self.ends[-1])
        return LabelTrack(self.rate_hz, self.starts[idx].astype(np.int64), ends.astype(np.int64),
                          [str(v) for v in lab[idx]])

    def to_labels(self) -> NDArray[np.str_]:
        """``(n,)`` label per sample (for short tracks: a week at 50 Hz is 30 M strings)."""
        return np.repeat(np.asarray(self.labels, dtype=str), self.ends - self.starts)

    def overlay(self, starts: ArrayLike, ends: ArrayLike, label: str) -> LabelTrack:
        """This track with the sample ranges ``[starts[i], ends[i])`` relabelled ``label``."""
        s0, e0 = np.asarray(starts, dtype=np.int64), np.asarray(ends, dtype=np.int64)
        n = self.n
        if s0.size == 0 or n == 0:
            return self
        s0, e0 = np.clip(s0, 0, n), np.clip(e0, 0, n)
        cuts = np.unique(np.concatenate([self.starts, [n], s0, e0]))
        seg_s, seg_e = cuts[:-1], cuts[1:]
        run = np.searchsorted(self.starts, seg_s, side="right") - 1
        order = np.argsort(s0)
        k = np.searchsorted(s0[order], seg_s, side="right") - 1
        inside = (k >= 0) & (seg_s < e0[order][np.maximum(k, 0)])
        lab = np.where(inside, label, np.asarray(self.labels, dtype=object)[run])
        return LabelTrack(self.rate_hz, seg_s.astype(np.int64), seg_e.astype(np.int64),
                          [str(v) for v in lab])._merged()

    def clip(self, start: int, stop: int) -> LabelTrack:
        """The runs inside samples ``[start, stop)``, cut at both ends (indices stay those of the recording)."""
        s = np.maximum(self.starts, start)
        e = np.minimum(self.ends, stop)
        keep = e > s
        return LabelTrack(self.rate_hz, s[keep], e[keep], [lab for lab, k in zip(self.labels, keep, strict=True)
                                                            if k])

    def to_csv(self, path: str | PathLike[str] | None = None) -> str:
        """``start_s,end_s,label`` (s from the first sample; one row per run); written atomically when ``path``."""
        buf = io.StringIO()
        buf.write("start_s,end_s,label\n")
        r = self.rate_hz
        for s, e, lab in zip(self.starts.tolist(), self.ends.tolist(), self.labels, strict=True):
            buf.write(f"{s / r:.6f},{e / r:.6f},{lab}\n")
        text = buf.getvalue()
        if path is not None:
            write_text(path, text)
        return text

    @classmethod
    def from_csv(cls, path: str | PathLike[str], rate_hz: float) -> LabelTrack:
        """Read :meth:`to_csv`'s file back (times rounded to samples at ``rate_hz``)."""
        p = Path(path)
        try:
            rows = list(csv.reader(p.read_text(encoding="utf-8").splitlines()))
        except OSError as e:
            raise FileFormatError(p, f"cannot read: {e.strerror}") from None
        if not rows or rows[0] != ["start_s", "end_s", "label"]:
            raise FileFormatError(p, "not a labels CSV (header start_s,end_s,label)", line=1)
        s, e, lab = [], [], []
        for i, row in enumerate(rows[1:], start=2):
            try:
                a, b, c = row
                s.append(round(float(a) * rate_hz))
                e.append(round(float(b) * rate_hz))
            except ValueError:
                raise FileFormatError(p, "expected start_s,end_s,label (numbers in s, a label)", line=i) from None
            lab.append(c)
        return cls(float(rate_hz), np.asarray(s, np.int64), np.asarray(e, np.int64), lab)


class NonWear:
    """Non-wear blocks of a recording fed chunk by chunk (the rule is in the module docstring).

    Parameters
    ----------
    rate_hz
        The accelerometers' rate (Hz).
    block_s, min_s, std_m_s2
        Block length (s), shortest non-wear period (s), still threshold of an axis's standard deviation (m/s^2).
    """

    def __init__(self, rate_hz: float, block_s: float = NONWEAR_BLOCK_S, min_s: float = NONWEAR_MIN_S,
                 std_m_s2: float = NONWEAR_STD_M_S2) -> None:
        for nm, v in (("rate_hz", rate_hz), ("block_s", block_s), ("min_s", min_s), ("std_m_s2", std_m_s2)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValidationError(f"{nm} must be a positive number, got {v!r}")
        self.rate_hz = float(rate_hz)
        self.block = max(1, round(block_s * rate_hz))
        self.min_blocks = max(1, math.ceil(min_s / block_s - 1e-9))
        self.std = float(std_m_s2)
        self._rest: dict[str, NDArray[np.float64]] = {}
        self._still: list[NDArray[np.bool_]] = []
        self._n = 0

    def _blocks(self, acc: Mapping[str, NDArray[np.float64]], n_blocks: int, partial: bool) -> NDArray[np.bool_]:
        still = np.ones(n_blocks, dtype=bool)
        length = next(iter(acc.values())).shape[0] if partial else self.block
        for a in acc.values():
            quiet = np.zeros(n_blocks, dtype=np.int64)
            for j in range(3):  # per axis, a (blocks, samples) view: the same sums whatever the array's layout
                c = a[: n_blocks * length, j].reshape(n_blocks, length)
                s1 = c.sum(axis=1)
                var = ((c * c).sum(axis=1) - s1 * s1 / length) / length  # |mean| ~ g >> sd: no cancellation
                with np.errstate(invalid="ignore"):
                    sd = np.sqrt(np.maximum(var, 0.0))
                gaps = ~np.isfinite(s1)
                if gaps.any():
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN block: no data, still
                        sd[gaps] = np.nanstd(c[gaps], axis=1)
                quiet += np.where(np.isnan(sd), True, sd < self.std)
            still &= quiet >= 2
        return still

    def update(self, acc: Mapping[str, ArrayLike]) -> None:
        """Add the next ``(k, 3)`` m/s^2 of every node (the same nodes and ``k`` every time)."""
        data = {nm: np.asarray(a, dtype=np.float64) for nm, a in acc.items()}
        if self._rest:
            data = {nm: np.concatenate([self._rest[nm], a]) for nm, a in data.items()}
        k = next(iter(data.values())).shape[0] if data else 0
        full = k // self.block
        if full:
            self._still.append(self._blocks(data, full, False))
        self._rest = {nm: a[full * self.block:] for nm, a in data.items()}
        self._n += full * self.block  # samples in complete blocks

    def finish(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Non-wear periods ``(start_s, end_s)`` arrays (s from the first sample; the last block may be partial)."""
        n_total = self._n
        if self._rest and next(iter(self._rest.values())).shape[0]:
            self._still.append(self._blocks(self._rest, 1, True))
            n_total += next(iter(self._rest.values())).shape[0]
            self._rest = {}
        still = np.concatenate(self._still) if self._still else np.zeros(0, bool)
        d = np.diff(np.r_[0, still.astype(np.int8), 0])
        b, e = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        long = (e - b) >= self.min_blocks
        starts = b[long] * self.block
        ends = np.minimum(e[long] * self.block, n_total)
        return starts / self.rate_hz, ends / self.rate_hz


def _start_time(value: Any) -> dt.datetime | None:
    if value is None:
        return None
    try:
        t = dt.datetime.fromisoformat(str(value))
    except ValueError:
        raise ValidationError(f"metadata[{START_TIME_KEY!r}] must be an ISO 8601 time stamp, got {value!r}") from None
    return t if t.tzinfo is not None else t.replace(tzinfo=dt.UTC)


def _seconds(track: LabelTrack, names: Sequence[str]) -> dict[str, float]:
    out = dict.fromkeys(names, 0.0)
    lens = (track.ends - track.starts).astype(np.float64)
    for lab, ln in zip(track.labels, lens.tolist(), strict=True):
        if lab != NONWEAR:
            out[lab] = out.get(lab, 0.0) + ln
    return {k: v / track.rate_hz for k, v in out.items()}


def _wear_s(track: LabelTrack) -> float:
    return float(sum(int(e - s) for s, e, lab in zip(track.starts, track.ends, track.labels, strict=True)
                     if lab != NONWEAR)) / track.rate_hz


@dataclass
class RecordingSummary(ResultMixin):
    """The quantities of one recording (see the module docstring); times in s.

    Attributes
    ----------
    name
        The recording (its file name).
    duration_s, wear_time_s, nonwear_s
        Duration of the recording, worn and not worn (s).
    time_in_activity_s
        Label -> seconds during wear time (``sit``, ``stand``, ``walk``, ``lie``, ``null``, then the model's other
        classes).
    bouts
        Activity -> ``{"count": int, "durations_s": [...]}`` (runs of that activity during wear time).
    per_day
        One entry per day: ``day`` (ISO date, or day number from 1), ``start_s``, ``end_s``, ``wear_time_s``,
        ``time_in_activity_s``, ``bouts`` (counts).
    day_basis
        ``"calendar"`` (start time known) or ``"24h_from_start"``.
    start_time
        The recording's start (ISO 8601) when known.
    rate_hz
        Rate of the labels (Hz).
    nonwear_rule
        How non-wear was decided (in words).
    notes
        What was handled (resampling, missing samples).
    """

    name: str
    duration_s: float
    wear_time_s: float
    nonwear_s: float
    time_in_activity_s: dict[str, float]
    bouts: dict[str, dict[str, Any]]
    per_day: list[dict[str, Any]]
    day_basis: str
    start_time: str | None
    rate_hz: float
    nonwear_rule: str = ""
    notes: list[str] = field(default_factory=list)


def _rule(nw: NonWear | None) -> str:
    if nw is None:
        return "none (every sample counted as worn)"
    return (f"runs of >= {nw.min_blocks} consecutive {nw.block / nw.rate_hz:g} s blocks in which every node has "
            f"at least 2 of 3 axes with a standard deviation < {nw.std:.4g} m/s^2 (or no finite sample)")


def summarize(track: LabelTrack, nonwear_s: tuple[ArrayLike, ArrayLike] | None = None, *, name: str = "",
              start_time: str | None = None, classes: Sequence[str] = (), nonwear: NonWear | None = None,
              notes: Sequence[str] = ()) -> tuple[RecordingSummary, LabelTrack]:
    """The summary of a label track, and the track with its non-wear periods labelled :data:`NONWEAR`.

    Parameters
    ----------
    track
        The classifier's labels as runs.
    nonwear_s
        ``(starts, ends)`` of the non-wear periods (s from the first sample; :meth:`NonWear.finish`), or None.
    name
        The recording's name.
    start_time
        ISO 8601 time stamp of the first sample, or None (days are then 24 h periods from the start).
    classes
        The model's classes (reported even when absent, after :data:`ACTIVITIES`).
    nonwear
        The detector used (its rule goes into the summary).
    notes
        Notes of the classification (resampling, missing samples).
    """
    r = track.rate_hz
    full = track
    if nonwear_s is not None:
        s, e = (np.asarray(v, dtype=np.float64) for v in nonwear_s)
        full = track.overlay(np.round(s * r).astype(np.int64), np.round(e * r).astype(np.int64), NONWEAR)
    names = list(ACTIVITIES) + [c for c in classes if c not in ACTIVITIES]
    acts = [a for a in names if a != "null"]
    t0 = _start_time(start_time)
    n = full.n
    if t0 is not None:
        midnight = dt.datetime.combine(t0.date(), dt.time(0), tzinfo=t0.tzinfo)
        first = (midnight - t0).total_seconds()  # <= 0
        day_basis = "calendar"
    else:
        first = 0.0
        day_basis = "24h_from_start"

    def bouts_of(tr: LabelTrack, counts_only: bool) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for a in acts:
            d = [(int(e) - int(s)) / r for s, e, lab in zip(tr.starts, tr.ends, tr.labels, strict=True) if lab == a]
            out[a] = len(d) if counts_only else {"count": len(d), "durations_s": d}
        return out

    days = []
    k = 0
    while n and first + 86400.0 * k < n / r:
        lo, hi = first + 86400.0 * k, first + 86400.0 * (k + 1)
        part = full.clip(max(0, round(lo * r)), min(n, round(hi * r)))
        day = (t0.date() + dt.timedelta(days=k)).isoformat() if t0 is not None else k + 1
        days.append({"day": day, "start_s": max(lo, 0.0), "end_s": min(hi, n / r), "wear_time_s": _wear_s(part),
                     "time_in_activity_s": _seconds(part, names), "bouts": bouts_of(part, True)})
        k += 1
    wear = _wear_s(full)
    summary = RecordingSummary(name=name, duration_s=n / r, wear_time_s=wear, nonwear_s=n / r - wear,
                               time_in_activity_s=_seconds(full, names), bouts=bouts_of(full, False), per_day=days,
                               day_basis=day_basis, start_time=None if t0 is None else t0.isoformat(), rate_hz=r,
                               nonwear_rule=_rule(nonwear), notes=list(notes))
    return summary, full


COHORT_COLUMNS = ("recording", "status", "duration_s", "wear_time_s", "nonwear_s", "n_days", "start_time")


def cohort_rows(summaries: Sequence[RecordingSummary], failed: Mapping[str, str] | None = None
                ) -> list[dict[str, Any]]:
    """One row per recording: the columns of :data:`COHORT_COLUMNS`, ``<label>_s`` (time in activity),
    ``<activity>_bouts`` (counts) and ``error``; ``failed`` maps a recording that failed to its error message."""
    labels: list[str] = list(ACTIVITIES)
    for s in summaries:
        labels += [k for k in s.time_in_activity_s if k not in labels]
    rows = []
    for s in summaries:
        row: dict[str, Any] = {"recording": s.name, "status": "done", "duration_s": s.duration_s,
                               "wear_time_s": s.wear_time_s, "nonwear_s": s.nonwear_s, "n_days": len(s.per_day),
                               "start_time": s.start_time or ""}
        row.update({f"{k}_s": s.time_in_activity_s.get(k, 0.0) for k in labels})
        row.update({f"{k}_bouts": s.bouts.get(k, {}).get("count", 0) for k in labels if k != "null"})
        row["error"] = ""
        rows.append(row)
    for name, msg in (failed or {}).items():
        row = dict.fromkeys(rows[0] if rows else [*COHORT_COLUMNS, "error"], "")
        row.update({"recording": name, "status": "failed", "error": msg})
        rows.append(row)
    return rows


def write_cohort_csv(path: str | PathLike[str], summaries: Sequence[RecordingSummary],
                     failed: Mapping[str, str] | None = None) -> Path:
    """Write :func:`cohort_rows` as CSV (atomically); times in s."""
    rows = cohort_rows(summaries, failed)
    buf = io.StringIO()
    cols = list(rows[0]) if rows else [*COHORT_COLUMNS, "error"]
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in row.items()})
    write_text(path, buf.getvalue())
    return Path(path)
