"""Seeded free-living accelerometry for tests and benchmarks: days of repeating activity bouts on body nodes.

Not a model of human movement, a workload with known labels: every node's specific force (m/s^2, sensor frame) is
gravity's reaction along the posture's direction for that segment (as in DSADS-like layouts: x along the segment
when upright), plus a 1.8 Hz oscillation while walking and white noise (0.2 m/s^2 worn, 2 mg on the table).
A day is a night lying down (8 h), then
bouts of sitting, standing and walking of random lengths (30 s to 20 min), and one period of non-wear (the sensors
still on a table, 90 min, noise 2 mg). Bouts are drawn from ``numpy.random.SeedSequence(seed)``; the samples of
each hour from their own child seed, so a recording is the same whatever chunk size reads or writes it.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from os import PathLike
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from inertia.core.units import STANDARD_GRAVITY

__all__ = ["NODES", "START_TIME", "SimulatedRecording", "free_living", "iter_free_living", "schedule",
           "write_free_living"]

NODES = ("torso", "right_leg", "left_leg")
START_TIME = "2026-03-02T08:00:00+01:00"
"""The simulated recordings' start (a Monday morning, central European time)."""
# gravity direction per node (torso, legs) and movement amplitude (m/s^2)
POSTURES = {"sit": ((1, 0, 0), (0, 0, 1), 0.0), "stand": ((1, 0, 0), (1, 0, 0), 0.0),
            "lie": ((0, 0, 1), (0, 0, 1), 0.0), "walk": ((1, 0, 0), (1, 0, 0), 3.0),
            "nonwear": ((0, 1, 0), (0, 1, 0), 0.0)}
_BLOCK_S = 3600.0
SWAY_M_S2 = 0.2  # white noise of a worn sensor (m/s^2, about 20 mg: above the 13 mg non-wear threshold)


class SimulatedRecording(NamedTuple):
    """A labelled recording as :func:`~inertia.activity.model.train_model` takes it."""

    subject: str
    rate_hz: float
    acc: dict[str, NDArray[np.float64]]
    labels: NDArray[np.str_]


def schedule(duration_s: float, seed: int = 0, *, start_hour: float = 8.0) -> list[tuple[float, float, str]]:
    """``(start_s, end_s, activity)`` bouts covering ``[0, duration_s)``; ``nonwear`` marks the table periods.

    The first sample is at ``start_hour`` o'clock: nights (23:00-07:00) are lying, the non-wear period is at
    19:00-20:30, the rest random bouts of sit/stand/walk.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    out: list[tuple[float, float, str]] = []
    t = 0.0
    while t < duration_s:
        hour = (start_hour + t / 3600.0) % 24.0
        if hour >= 23.0 or hour < 7.0:
            end = t + ((7.0 - hour) % 24.0) * 3600.0
            act = "lie"
        elif 19.0 <= hour < 20.5:
            end = t + (20.5 - hour) * 3600.0
            act = "nonwear"
        else:
            act = ("sit", "stand", "walk")[int(rng.integers(3))]
            end = t + float(rng.uniform(30.0, 1200.0))
            nxt = min(((19.0 - hour) % 24.0) or 24.0, ((23.0 - hour) % 24.0) or 24.0) * 3600.0
            end = min(end, t + nxt)
        end = min(end, duration_s)
        out.append((t, end, act))
        t = end
    return out


def _samples(i0: int, i1: int, rate_hz: float, bouts: Sequence[tuple[float, float, str]], rng: np.random.Generator,
             nodes: Sequence[str]) -> tuple[dict[str, NDArray[np.float64]], NDArray[np.str_]]:
    t = np.arange(i0, i1) / rate_hz
    starts = np.array([b[0] for b in bouts])
    k = np.searchsorted(starts, t, side="right") - 1
    acts = np.array([b[2] for b in bouts])[k]
    acc = {}
    for j, node in enumerate(nodes):
        up = np.zeros((t.size, 3))
        amp = np.zeros(t.size)
        for name, (torso, leg, a) in POSTURES.items():
            m = acts == name
            if m.any():
                d = np.asarray(torso if j == 0 else leg, dtype=np.float64)
                up[m] = d / np.linalg.norm(d)
                amp[m] = a
        wave = np.sin(2 * np.pi * 1.8 * t + j)[:, None] * np.array([1.0, 0.3, 0.2])
        noise = np.where(acts == "nonwear", 0.002 * STANDARD_GRAVITY, SWAY_M_S2)[:, None]
        acc[node] = STANDARD_GRAVITY * up + amp[:, None] * wave + noise * rng.standard_normal((t.size, 3))
    labels = np.where(acts == "nonwear", "", acts)
    return acc, labels


Chunk = tuple[NDArray[np.float64], dict[str, NDArray[np.float64]], NDArray[np.str_]]


def iter_free_living(duration_s: float, rate_hz: float = 50.0, seed: int = 0, nodes: Sequence[str] = NODES,
                     start_hour: float = 8.0) -> Iterator[Chunk]:
    """Yield ``(time_s, {node: (k, 3) m/s^2}, labels)`` hour by hour (labels ``""`` during non-wear)."""
    n = round(duration_s * rate_hz)
    bouts = schedule(n / rate_hz, seed, start_hour=start_hour)
    block = round(_BLOCK_S * rate_hz)
    seeds = np.random.SeedSequence(seed).spawn(2)[1]
    for b, i0 in enumerate(range(0, n, block)):
        i1 = min(n, i0 + block)
        rng = np.random.default_rng(np.random.SeedSequence(seeds.entropy, spawn_key=(1, b)))
        acc, lab = _samples(i0, i1, rate_hz, bouts, rng, nodes)
        yield np.arange(i0, i1) / rate_hz, acc, lab


def free_living(duration_s: float, rate_hz: float = 50.0, seed: int = 0, nodes: Sequence[str] = NODES,
                subject: str = "", start_hour: float = 8.0) -> SimulatedRecording:
    """The whole recording in memory (for short ones); the first sample at ``start_hour`` o'clock."""
    parts = list(iter_free_living(duration_s, rate_hz, seed, nodes, start_hour))
    acc = {nd: np.concatenate([p[1][nd] for p in parts]) for nd in nodes}
    return SimulatedRecording(subject or str(seed), float(rate_hz), acc, np.concatenate([p[2] for p in parts]))


def write_free_living(path: str | PathLike[str], duration_s: float, rate_hz: float = 50.0, seed: int = 0,
                      nodes: Sequence[str] = NODES, start_time: str | None = START_TIME,
                      start_hour: float = 8.0) -> Path:
    """Write the recording as a Parquet stream file hour by hour (bounded memory; ``<node>.acc`` in m/s^2).

    The stream's ``metadata["start_time"]`` is ``start_time`` (ISO 8601), omitted when None; ``start_hour`` is the
    hour of day of the first sample for the schedule (say the same as ``start_time``).
    """
    from inertia.core.chunks import ChunkWriter

    n = round(duration_s * rate_hz)
    meta = {"start_time": start_time, "simulated": {"seed": seed, "generator": "inertia.activity.simulate"}}
    if start_time is None:
        del meta["start_time"]
    chans = {f"{nd}.acc": {"unit": "m/s^2", "kind": "acc"} for nd in nodes}
    with ChunkWriter(path, n, rate_hz, chans, meta) as w:
        for t, acc, _ in iter_free_living(duration_s, rate_hz, seed, nodes, start_hour):
            w.write(t, {f"{nd}.acc": a for nd, a in acc.items()})
    return Path(path)
