"""Pipelines and fixtures of the batch tests (module level, so Dask workers can unpickle them)."""

from __future__ import annotations

import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from inertia.batch import OrientationPipeline
from inertia.core.errors import FileFormatError
from inertia.core.stream import Channel, SensorStream


def imu_stream(n: int = 300, rate: float = 100.0, seed: int = 0) -> SensorStream:
    """A sensor lying flat with a little noise (gyr rad/s, acc m/s^2, mag uT)."""
    rng = np.random.default_rng(seed)
    gyr = rng.normal(0.0, 0.003, (n, 3))
    acc = np.tile([0.0, 0.0, 9.81], (n, 1)) + rng.normal(0.0, 0.03, (n, 3))
    mag = np.tile([0.0, 20.0, -40.0], (n, 1)) + rng.normal(0.0, 0.3, (n, 3))
    return SensorStream.regular(rate, {"imu.gyr": Channel(gyr, "rad/s", kind="gyr"),
                                       "imu.acc": Channel(acc, "m/s^2", kind="acc"),
                                       "imu.mag": Channel(mag, "uT", kind="mag")})


def write_inputs(root: Path, names: list[str]) -> list[Path]:
    """One small IMU stream file per relative name under ``root`` (different data in each)."""
    paths = []
    for i, name in enumerate(names):
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        imu_stream(n=200 + 10 * i, seed=i).save(p)
        paths.append(p)
    return paths


def calls_of(calls_dir: Path) -> list[str]:
    """The input names the counting pipeline was called with (one marker file per call)."""
    return sorted(p.name.rsplit(".", 1)[0] for p in calls_dir.iterdir()) if calls_dir.is_dir() else []


@dataclass(frozen=True)
class CountingPipeline:
    """OrientationPipeline that leaves one marker file per call in ``calls_dir``, optionally waits ``delay_s``, and
    fails on the inputs named in ``fail_on`` (``fail_with``: "runtime" an unexpected error, "format" an inertia
    error, "exit" kills the worker process)."""

    calls_dir: str
    delay_s: float = 0.0
    fail_on: tuple[str, ...] = ()
    fail_with: str = "runtime"
    inner: OrientationPipeline = field(default_factory=OrientationPipeline)

    def __call__(self, path: Path) -> SensorStream:
        path = Path(path)
        (Path(self.calls_dir) / f"{path.name}.{uuid.uuid4().hex}").touch()
        if self.delay_s:
            time.sleep(self.delay_s)
        if path.name in self.fail_on:
            if self.fail_with == "format":
                raise FileFormatError(path, "injected: the samples end early", line=7, field="imu.acc")
            if self.fail_with == "exit":
                os._exit(3)
            raise RuntimeError(f"injected bug on {path.name}")
        return self.inner(path)


@dataclass(frozen=True)
class NoSave:
    """A pipeline whose result cannot be saved."""

    def __call__(self, path: Path) -> dict:
        return {"path": str(path)}


def load_outputs(out_dir: Path) -> dict[str, SensorStream]:
    """Every output stream under ``out_dir`` by its relative name (the batch's own folder left out)."""
    return {p.relative_to(out_dir).as_posix(): SensorStream.load(p) for p in sorted(out_dir.rglob("*.npz"))
            if ".inertia-batch" not in p.parts}


def assert_same_streams(a: dict[str, SensorStream], b: dict[str, SensorStream]) -> None:
    """Exactly equal: the same names, times, channels (values bit for bit, NaN where NaN) and metadata."""
    assert sorted(a) == sorted(b)
    for name in a:
        sa, sb = a[name], b[name]
        assert np.array_equal(sa.time, sb.time), name
        assert sorted(sa.channels) == sorted(sb.channels), name
        for ch in sa.channels:
            assert np.array_equal(sa.channel(ch).data, sb.channel(ch).data, equal_nan=True), (name, ch)
            assert sa.channel(ch).unit == sb.channel(ch).unit
        assert sa.metadata == sb.metadata, name
