"""Small synthetic fixtures: example humanoids with perturbed joint angles (no dataset needed)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inertia.body import Motion, example_motion, forward_kinematics, local_to_global
from inertia.core import rotations as rot
from inertia.reconstruct import build_database


def varied_motion(seed: int, n_frames: int = 60, cadence_hz: float = 1.0, task: str = "walk") -> Motion:
    """An example walk with seeded random joint offsets and a turning pelvis (so relative heights matter)."""
    rng = np.random.default_rng(seed)
    m = example_motion(n_frames, cadence_hz=cadence_hz)
    local = m.local_rotations()
    s = m.n_segments
    noise = rot.from_rotvec(rng.normal(0, 0.15, (1, s, 3)) + rng.normal(0, 0.03, (n_frames, s, 3)))
    local = rot.multiply(local, noise)
    yaw = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), rng.uniform(-np.pi, np.pi) + 0.02 * np.arange(n_frames))
    tilt = rot.from_axis_angle(np.array([0.0, 1.0, 0.0]), rng.uniform(-0.6, 0.6))
    local[:, 0] = rot.multiply(rot.multiply(yaw, tilt), local[:, 0])
    glob = local_to_global(m.skeleton, local)
    pos = forward_kinematics(m.skeleton, glob, m.positions[:, 0])
    return replace(m, orientations=glob, positions=pos,
                   labels={"task": task, "style": f"s{seed}", "take": seed, "dataset": "synthetic"})


@pytest.fixture(scope="session")
def motions() -> list[Motion]:
    tasks = ["walk", "run", "wave", "bye", "punch", "kick"]
    return [varied_motion(i, 30, 0.6 + 0.15 * i, tasks[i % len(tasks)]) for i in range(6)]


@pytest.fixture(scope="session")
def db(motions):
    return build_database(motions)
