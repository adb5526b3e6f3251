"""Evaluation on simulated sessions (thesis ch. 2.4.2-2.5): PE (eq. 2.11), precision vs accuracy (fig. 2.6), and
the exhaustive parameter search over anchor subsets, k, p_s and distance, per movement (Table 2.2) and global
(Table 2.3), plus the honest leave-one-user-out protocol.

Every user has their own radio map (trained on their own training session). An online vector is built at every
packet; an anchor whose packet was lost keeps its last received RSS (the base station's latest fingerprint
vector). PE of one movement is the mean Euclidean error over its packets (eq. 2.11); a table's average PE is the
mean over users, movements and the two targets. Target 2's chain starts at the elbow estimated from target 1's
chosen configuration (the recursive process), so target 1 is chosen first.

Search (vectorised): for each user and target the per-anchor distance terms between every online vector and the
five fingerprints are computed once, ``(n, 5, 7)``; all 127 anchor subsets are one matrix product with the subset
masks; k and p_s are broadcast. Families: ``radio_only`` (eq. 2.1/2.3 position), ``hybrid`` (eqs. 2.8-2.10 with
the accelerometer pitch), ``accelerometer_only`` (the pitch with a constant heading: the trained postures' mean
horizontal direction; no radio).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import SensorStream
from inertia.posture._chain import direction
from inertia.posture.features import pitch_from_acc

__all__ = ["Config", "SessionArrays", "arrays_from_sessions", "evaluate_config", "hold_last", "search",
           "subset_masks"]

K_GRID = (1, 2, 3, 4, 5)
PS_GRID = (1, 2, 3, 4, 5, 6)  # integers, as the thesis's
DISTANCES = ("euclidean", "manhattan")
BIN_DB = 1.0
PMF_FLOOR = 1e-3


def hold_last(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(n, k)``: each NaN replaced by the last finite value of its column above it (leading NaNs stay NaN)."""
    x = np.asarray(x, dtype=np.float64)
    idx = np.where(np.isfinite(x), np.arange(len(x))[:, None], 0)
    np.maximum.accumulate(idx, axis=0, out=idx)
    out = x[idx, np.arange(x.shape[1])]
    return out


def subset_masks(n_anchors: int) -> NDArray[np.float64]:
    """``(2^n - 1, n)`` 0/1 masks of every non-empty anchor subset (ordered by size, then lexicographically)."""
    subs = [c for r in range(1, n_anchors + 1) for c in itertools.combinations(range(n_anchors), r)]
    m = np.zeros((len(subs), n_anchors))
    for i, c in enumerate(subs):
        m[i, list(c)] = 1.0
    return m


@dataclass
class SessionArrays(ResultMixin):
    """One user's arrays for one target: online vectors, pitch, truth, phases; the radio map and its PMFs."""

    user: str
    target: int
    rss: NDArray[np.float64]          # (n, A) online vectors, dBm (lost packets held)
    pitch: NDArray[np.float64]        # (n,) rad
    truth: NDArray[np.float64]        # (n, 3) m
    group: NDArray[np.int64]          # (n,) phase index into labels, -1 = not evaluated
    labels: list[str]
    kinds: list[str]
    fingerprints: NDArray[np.float64]  # (L, A)
    positions: NDArray[np.float64]    # (L, 3)
    log_pmf: NDArray[np.float64]      # (A, n_bins, L)
    bin_lo: float
    segment_lengths: NDArray[np.float64]
    sensor_distances: NDArray[np.float64]
    acc_heading: float
    acc: NDArray[np.float64] | None = None   # (n, 3) m/s^2, sensor frame
    gyr: NDArray[np.float64] | None = None   # (n, 3) rad/s
    time: NDArray[np.float64] | None = None  # (n,) s


def arrays_from_sessions(training: SensorStream, online: SensorStream, target: int) -> SessionArrays:
    """Build the radio map (mean fingerprint and 1 dB histogram PMFs per trained posture) from ``training`` and the
    online arrays from ``online`` for target ``target`` (1 or 2)."""
    if target not in (1, 2):
        raise ValidationError(f"target must be 1 or 2, got {target!r}")
    meta = online.metadata
    anchors = list(meta["anchors"])
    tg = f"T{target}"

    def rss_of(s: SensorStream) -> NDArray[np.float64]:
        r = hold_last(np.column_stack([s[f"{tg}_{a}.rss"] for a in anchors]))
        return np.where(np.isnan(r), np.nanmean(r, axis=0), r)

    tr = rss_of(training)
    fps, pos, rows = [], [], []
    for iv in training.intervals:
        if iv.attrs.get("kind") != "training":
            continue
        sel = (training.time >= iv.start) & (training.time <= iv.stop)
        fps.append(tr[sel].mean(axis=0))
        pos.append(training[f"{tg}.pos"][sel].mean(axis=0))
        rows.append(tr[sel])
    fingerprints, positions = np.array(fps), np.array(pos)
    lo = float(min(r.min() for r in rows)) - 0.5 * BIN_DB
    hi = float(max(r.max() for r in rows))
    n_bins = int((hi - lo) // BIN_DB) + 1
    cnt = np.zeros((tr.shape[1], n_bins, len(rows)))
    for li, r in enumerate(rows):
        b = np.floor((r - lo) / BIN_DB).astype(int)
        for a in range(r.shape[1]):
            cnt[a, :, li] = np.bincount(b[:, a], minlength=n_bins)
    pmf = np.maximum(cnt / cnt.sum(axis=1, keepdims=True), PMF_FLOOR)
    pmf /= pmf.sum(axis=1, keepdims=True)
    labels, kinds = [], []
    group = np.full(len(online.time), -1, dtype=np.int64)
    for iv in online.intervals:
        if iv.attrs.get("kind") in ("static", "dynamic"):
            sel = (online.time >= iv.start) & (online.time <= iv.stop)
            group[sel] = len(labels)
            labels.append(iv.label)
            kinds.append(iv.attrs["kind"])
    horiz = positions[:, :2]
    hn = np.linalg.norm(horiz, axis=1)
    mean_dir = (horiz[hn > 0.5 * hn.max()] / hn[hn > 0.5 * hn.max(), None]).mean(axis=0)
    return SessionArrays(user=str(meta["user"]["name"]), target=target, rss=rss_of(online),
                         pitch=pitch_from_acc(online[f"{tg}.acc"]), truth=online[f"{tg}.pos"], group=group,
                         labels=labels, kinds=kinds, fingerprints=fingerprints, positions=positions,
                         log_pmf=np.log(pmf), bin_lo=lo, segment_lengths=np.array(meta["segment_lengths_m"]),
                         sensor_distances=np.array(meta["sensor_distances_m"]),
                         acc_heading=float(np.arctan2(mean_dir[1], mean_dir[0])), acc=online[f"{tg}.acc"],
                         gyr=online[f"{tg}.gyr"], time=online.time)


@dataclass(frozen=True)
class Config(ResultMixin):
    """One parameter choice: ``family`` deterministic/probabilistic, anchor subset (1-based), distance, k, p_s."""

    family: str
    anchors: tuple[int, ...]
    k: int
    distance: str = "euclidean"
    p_s: float = 1.0

    def as_row(self) -> dict[str, Any]:
        """The thesis's table columns: N, anchors subset, k (and distance, p_s for the deterministic)."""
        out: dict[str, Any] = {"N": len(self.anchors), "anchors": list(self.anchors), "k": self.k}
        if self.family == "deterministic":
            out.update(distance=self.distance, p_s=self.p_s if self.k > 1 else None)
        return out


def _terms(s: SessionArrays, kind: str) -> NDArray[np.float64]:
    """Per-anchor terms ``(n, L, A)``: squared / absolute RSS differences, or log-likelihoods."""
    if kind == "euclidean":
        return (s.rss[:, None, :] - s.fingerprints[None]) ** 2
    if kind == "manhattan":
        return np.abs(s.rss[:, None, :] - s.fingerprints[None])
    b = np.floor((s.rss - s.bin_lo) / BIN_DB).astype(int)
    inside = (b >= 0) & (b < s.log_pmf.shape[1])
    bc = np.clip(b, 0, s.log_pmf.shape[1] - 1)
    ll = s.log_pmf[np.arange(s.rss.shape[1])[None, :], bc, :]      # (n, A, L)
    ll = np.where(inside[..., None], ll, np.log(PMF_FLOOR))
    return np.transpose(ll, (0, 2, 1))


def _radio_positions(s: SessionArrays, family: str, masks: NDArray[np.float64], distance: str
                     ) -> dict[tuple[int, float], NDArray[np.float64]]:
    """``{(k, p_s): (n, n_subsets, 3)}`` radio positions for every subset (eqs. 2.1-2.4)."""
    t = _terms(s, "pmf" if family == "probabilistic" else distance)
    agg = t @ masks.T                                                  # (n, L, S)
    out = {}
    if family == "probabilistic":
        post = np.exp(agg - agg.max(axis=1, keepdims=True))
        post /= post.sum(axis=1, keepdims=True)
        rank = np.argsort(np.argsort(-post, axis=1, kind="stable"), axis=1, kind="stable")
        for k in K_GRID:
            w = np.where(rank < k, post, 0.0)
            w /= w.sum(axis=1, keepdims=True)
            out[(k, 0.0)] = np.einsum("nls,ld->nsd", w, s.positions, optimize=True)
        return out
    d = np.sqrt(agg) if distance == "euclidean" else agg
    rank = np.argsort(np.argsort(d, axis=1, kind="stable"), axis=1, kind="stable")
    masks_k = {k: rank < k for k in K_GRID}
    dp = np.ones_like(d)
    for p_s in PS_GRID:
        dp = dp * d  # integer Shepard exponents: d^p_s by repeated products
        inv = 1.0 / (dp + 1e-4)
        for k in K_GRID:
            if k == 1 and p_s != PS_GRID[0]:
                continue
            w = np.where(masks_k[k], inv, 0.0)
            w /= w.sum(axis=1, keepdims=True)
            out[(k, float(p_s))] = np.einsum("nls,ld->nsd", w, s.positions, optimize=True)
    return dict(sorted(out.items()))


def _hybrid(s: SessionArrays, radio: NDArray[np.float64], proximal: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eqs. 2.8-2.9 for every candidate: ``radio`` ``(n, S, 3)``, ``proximal`` joint ``(n, 3)`` -> D̄ ``(n, S, 3)``."""
    j = s.target - 1
    psi = np.arctan2(radio[..., 1] - proximal[:, None, 1], radio[..., 0] - proximal[:, None, 0])
    return proximal[:, None, :] + s.sensor_distances[j] * direction(psi, s.pitch[:, None])


def _group_pe(s: SessionArrays, est: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(n_groups, S)`` eq. 2.11 PE per evaluated phase from estimates ``(n, S, 3)``."""
    err = np.linalg.norm(est - s.truth[:, None, :], axis=-1)
    g = s.group
    if not (np.all(g >= 0) and np.all(np.diff(g) >= 0)):
        keep = np.flatnonzero(g >= 0)
        keep = keep[np.argsort(g[keep], kind="stable")]
        g, err = g[keep], err[keep]
    starts = np.flatnonzero(np.r_[True, np.diff(g) != 0])
    return np.add.reduceat(err, starts, axis=0) / np.diff(np.r_[starts, len(g)])[:, None]


def evaluated(s: SessionArrays) -> SessionArrays:
    """The session restricted to its evaluated packets (static and dynamic phases)."""
    keep = s.group >= 0
    return replace(s, rss=s.rss[keep], pitch=s.pitch[keep], truth=s.truth[keep], group=s.group[keep])


def _proximal(s: SessionArrays, elbow: NDArray[np.float64] | None) -> NDArray[np.float64]:
    return np.zeros((len(s.rss), 3)) if s.target == 1 or elbow is None else elbow


def search(sessions: list[SessionArrays], family: str, mode: str, elbows: list[NDArray[np.float64]] | None = None
           ) -> tuple[list[Config], NDArray[np.float64], NDArray[np.float64]]:
    """Every configuration's PE on every evaluated phase of every session.

    Returns the configurations, ``pe`` ``(n_configs, n_sessions, n_groups)`` (m) and the anchor masks used;
    ``mode`` is ``"radio_only"`` or ``"hybrid"``; ``elbows`` (target 2) the estimated elbow per session, one row
    per online packet (as :func:`evaluate_config` returns it).
    """
    masks = subset_masks(sessions[0].rss.shape[1])
    if elbows is not None:  # full-length elbow estimates -> the evaluated packets
        elbows = [e[s.group >= 0] for e, s in zip(elbows, sessions, strict=True)]
    sessions = [evaluated(s) for s in sessions]
    configs: list[Config] = []
    blocks: list[NDArray[np.float64]] = []
    dists = ("pmf",) if family == "probabilistic" else DISTANCES
    for dist in dists:
        per_session = []
        for i, s in enumerate(sessions):
            rp = _radio_positions(s, family, masks, dist)
            cols = []
            for (_k, _p), pos in rp.items():
                est = pos if mode == "radio_only" else _hybrid(s, pos, _proximal(s, None if elbows is None
                                                                                   else elbows[i]))
                cols.append(_group_pe(s, est))                        # (G, S)
            per_session.append(np.stack(cols))                        # (KP, G, S)
        keys = list(rp)
        for k, p in keys:
            for si in range(len(masks)):
                anchors = tuple(int(a) + 1 for a in np.flatnonzero(masks[si]))
                configs.append(Config(family, anchors, k, dist if dist != "pmf" else "", p))
        arr = np.stack(per_session, axis=1)                           # (KP, U, G, S)
        blocks.append(np.transpose(arr, (0, 3, 1, 2)).reshape(-1, arr.shape[1], arr.shape[2]))
    return configs, np.concatenate(blocks), masks


def evaluate_config(s: SessionArrays, cfg: Config, mode: str, elbow: NDArray[np.float64] | None = None
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """One configuration on one session: estimates ``(n, 3)``, the distal joint ``(n, 3)``, errors ``(n,)`` (m).

    ``mode``: ``radio_only``, ``hybrid`` or ``accelerometer_only`` (cfg ignored there).
    """
    j = s.target - 1
    prox = _proximal(s, elbow)
    if mode == "accelerometer_only":
        u = direction(np.full(len(s.pitch), s.acc_heading), s.pitch)
        est = prox + s.sensor_distances[j] * u
    else:
        mask = np.zeros((1, s.rss.shape[1]))
        mask[0, [a - 1 for a in cfg.anchors]] = 1.0
        rp = _radio_positions(s, cfg.family, mask, cfg.distance or "euclidean")[(cfg.k, cfg.p_s if cfg.family ==
                                                                                  "deterministic" else 0.0)]
        if mode == "radio_only":
            est = rp[:, 0]
            dvec = est - prox
            u = dvec / np.maximum(np.linalg.norm(dvec, axis=1, keepdims=True), 1e-9)
        else:
            est = _hybrid(s, rp, prox)[:, 0]
            u = (est - prox) / s.sensor_distances[j]
    joint = prox + s.segment_lengths[j] * u
    return est, joint, np.linalg.norm(est - s.truth, axis=1)
