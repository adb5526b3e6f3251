"""A simulated session on disk as a clinic would record it: ``left.csv`` and ``right.csv`` (Movella DOT CSV exports,
one per thigh, read by ``open_recording``) and ``truth.json`` beside them (the
:class:`~inertia.legagility.results.SessionResult` of the ground truth: the keys ``analyze --json`` writes), plus
``heel.json`` (the heel markers, for the optical comparison)."""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path

import numpy as np

from inertia.core.atomic import write_text
from inertia.core.errors import ValidationError
from inertia.core.stream import SensorStream
from inertia.io.open import open_recording
from inertia.legagility.analyze import session_truth
from inertia.legagility.dot_csv import write_dot_csv
from inertia.legagility.pipeline import sensors_of
from inertia.legagility.simulate import SimulatedSession

__all__ = ["read_thigh", "write_session"]


def write_session(sim: SimulatedSession, out_dir: str | PathLike[str]) -> dict[str, Path]:
    """Write ``left.csv``, ``right.csv``, ``truth.json`` and ``heel.json`` into ``out_dir`` (created)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(sim.seed)
    paths = {}
    for side in ("left", "right"):
        leg = getattr(sim, side)
        paths[side] = write_dot_csv(out / f"{side}.csv", leg.acc, leg.gyr, device_tag=side,
                                    first_sample_time_us=int(rng.integers(1e8, 3e9)),
                                    first_packet=int(rng.integers(1, 60000)))
    session_truth(sim).to_json(out / "truth.json")
    paths["truth"] = out / "truth.json"
    heel = {side: {"time_s": getattr(sim, side).heel_time.tolist(),
                   "z_H_m": getattr(sim, side).heel_pos[:, 2].tolist()} for side in ("left", "right")}
    paths["heel"] = write_text(out / "heel.json", json.dumps(heel))
    return paths


def read_thigh(path: str | PathLike[str], sensor: str | None = None) -> tuple[SensorStream, str]:
    """The stream of ``path`` (any format ``open_recording`` reads) holding ``sensor`` (default: the only sensor
    with acc and gyr), and that sensor's name."""
    streams = open_recording(path)
    found = {s: st for st in streams.values() for s in sensors_of(st)}
    if sensor is None:
        if len(found) != 1:
            raise ValidationError(f"{path}: name the thigh sensor (--left-sensor/--right-sensor); sensors with acc "
                                  f"and gyr: {sorted(found)}")
        sensor = next(iter(found))
    if sensor not in found:
        raise ValidationError(f"{path}: no sensor {sensor!r} with acc and gyr; found {sorted(found)}")
    return found[sensor], sensor
