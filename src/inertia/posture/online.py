"""Training a posture model and running it packet by packet (the thesis's online phase, ch. 2.3).

:func:`train_model` chooses the deterministic hybrid configuration of each target globally on the given users'
sessions (Table 2.3's rule, on training users only) and stores every user's radio map (their own five
fingerprints per target) with their arm lengths. :class:`OnlineEstimator` turns one packet - the RSS each anchor
measured from each target (dBm, NaN = lost, then the last received value is kept) and each target's accelerometer
(m/s²) - into the hybrid position estimates: kNN with Shepard weights (eqs. 2.1-2.2), accelerometer pitch
(eq. 2.7), the recursive chain (eqs. 2.8-2.10).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, SensorStream
from inertia.posture._chain import direction
from inertia.posture.thesis import _Family, session_arrays

__all__ = ["OnlineEstimator", "PostureModel", "UserMap", "run_recording", "train_model"]


@dataclass(frozen=True)
class UserMap(ResultMixin):
    """One user's radio map: ``fingerprints[j]`` ``(5, n_anchors)`` dBm and ``positions[j]`` ``(5, 3)`` m of target
    j+1; arm ``segment_lengths_m`` and ``sensor_distances_m``."""

    fingerprints: list[NDArray[np.float64]]
    positions: list[NDArray[np.float64]]
    segment_lengths_m: list[float]
    sensor_distances_m: list[float]


@dataclass(frozen=True)
class PostureModel(ResultMixin):
    """Chosen configuration per target (1-based anchors of ``anchor_names``) and the users' radio maps."""

    anchor_names: list[str]
    configs: list[dict[str, Any]]
    users: dict[str, UserMap]
    simulator_version: str = ""
    chosen_on: list[str] = field(default_factory=list)
    train_pe_cm: float = float("nan")


def train_model(pairs: list[tuple[SensorStream, SensorStream]]) -> PostureModel:
    """Radio maps of every user and the deterministic hybrid configuration chosen on their sessions."""
    if not pairs:
        raise ValidationError("train_model needs at least one (training, online) session pair")
    S1, S2 = session_arrays(pairs)
    f = _Family(S1, S2, "deterministic", "hybrid")
    users = list(range(len(pairs)))
    c1, c2, cfg2, pe2 = f.choose_global(users)
    dyn = [i for i, k in enumerate(S1[0].kinds) if k == "dynamic"]
    train_pe = float((f.pe1[c1][:, dyn].mean() + pe2[c2][:, dyn].mean()) / 2 * 100)
    maps = {s1.user: UserMap([s1.fingerprints, s2.fingerprints], [s1.positions, s2.positions],
                             s1.segment_lengths.tolist(), s1.sensor_distances.tolist()) for s1, s2 in zip(S1, S2,
                                                                                                       strict=True)}
    cfgs = [{"anchors": list(c.anchors), "k": c.k, "distance": c.distance, "p_s": c.p_s} for c in (f.cfg1[c1],
                                                                                                 cfg2[c2])]
    meta = pairs[0][1].metadata
    return PostureModel(anchor_names=list(meta["anchors"]), configs=cfgs, users=maps,
                        simulator_version=str(meta.get("simulator_version", "")), chosen_on=list(maps),
                        train_pe_cm=train_pe)


class OnlineEstimator:
    """Packet-by-packet hybrid estimator for one user of a :class:`PostureModel`."""

    def __init__(self, model: PostureModel, user: str) -> None:
        if user not in model.users:
            raise ValidationError(f"user {user!r} has no radio map in the model (it has {sorted(model.users)}); "
                                  "train with that user's training session")
        self.model = model
        um = model.users[user]
        self.lengths = np.asarray(um.segment_lengths_m)
        self.dist = np.asarray(um.sensor_distances_m)
        self._cols = [np.asarray(c["anchors"]) - 1 for c in model.configs]
        self._fp = [np.asarray(um.fingerprints[j])[:, self._cols[j]] for j in range(2)]
        self._pos = [np.asarray(um.positions[j]) for j in range(2)]
        self._last = [np.full(len(model.anchor_names), np.nan) for _ in range(2)]

    def step(self, rss: NDArray[np.float64], acc: NDArray[np.float64]) -> NDArray[np.float64]:
        """``rss`` ``(2, n_anchors)`` dBm (NaN lost), ``acc`` ``(2, 3)`` m/s² -> ``(2, 3)`` device positions (m)."""
        out = np.empty((2, 3))
        a = np.zeros(3)
        for j in range(2):
            self._last[j] = np.where(np.isfinite(rss[j]), rss[j], self._last[j])
            v = self._last[j][self._cols[j]]
            v = np.where(np.isfinite(v), v, self._fp[j].mean(axis=0))
            c = self.model.configs[j]
            diff = self._fp[j] - v
            d = np.sqrt((diff ** 2).sum(axis=1)) if c["distance"] == "euclidean" else np.abs(diff).sum(axis=1)
            idx = np.argsort(d, kind="stable")[: c["k"]]
            w = 1.0 / (d[idx] ** c["p_s"] + 1e-4)
            radio = (w[:, None] * self._pos[j][idx]).sum(axis=0) / w.sum()
            psi = np.arctan2(radio[1] - a[1], radio[0] - a[0])
            n = np.linalg.norm(acc[j])
            theta = np.arcsin(np.clip(acc[j, 0] / n, -1.0, 1.0)) if n > 0 else 0.0
            u = direction(psi, theta)
            out[j] = a + self.dist[j] * u
            a = a + self.lengths[j] * u
        return out


def run_recording(model: PostureModel, stream: SensorStream) -> SensorStream:
    """Estimate ``T1.est_pos``/``T2.est_pos`` (m, world) of an online recording, packet by packet."""
    meta = stream.metadata
    user = str(meta.get("user", {}).get("name", "")) if isinstance(meta.get("user"), dict) else ""
    est = OnlineEstimator(model, user)
    names = model.anchor_names
    try:
        rss = np.stack([np.column_stack([stream[f"T{j}_{a}.rss"] for a in names]) for j in (1, 2)], axis=1)
        acc = np.stack([stream[f"T{j}.acc"] for j in (1, 2)], axis=1)
    except ValidationError as e:
        raise ValidationError(f"the recording lacks a channel the model needs ({e})") from e
    out = np.stack([est.step(rss[i], acc[i]) for i in range(len(stream.time))])
    chans = {f"T{j + 1}.est_pos": Channel(out[:, j], "m", "world", kind="pos") for j in range(2)}
    return SensorStream(stream.time, chans, rate=stream.rate, intervals=stream.intervals,
                        metadata={"format": "inertia.posture.run", "user": user, "configs": model.configs,
                                  "simulator_version": model.simulator_version})

