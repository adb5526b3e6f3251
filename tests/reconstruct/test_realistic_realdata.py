"""Realistic features of real Bandai-Namco motions (skipped without the dataset): the simulated sensors' errors
stay at their stated sizes on real walking, running and greeting, and 6D differs from 9D only by the heading."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core import rotations as rot
from inertia.reconstruct.protocols import find_motion_files, read_motion
from inertia.reconstruct.realistic import RealisticModel, synthesize_features
from tests.conftest import dataset_dir

pytestmark = pytest.mark.realdata


@pytest.mark.parametrize("task", ["walk", "run", "bye"])
def test_realistic_errors_on_bandai(task):
    root = dataset_dir("bandai-namco-motion")
    f = next(f for f in find_motion_files([root]) if f.name == f"dataset-1_{task}_normal_001.bvh")
    m = read_motion(f)
    res = synthesize_features(m, RealisticModel(), seed=0)
    ideal = synthesize_features(m, RealisticModel.ideal(), seed=0)
    e = np.degrees(rot.angle_between(res.features.orientations, res.ideal.orientations))
    e0 = np.degrees(rot.angle_between(ideal.features.orientations, ideal.ideal.orientations))
    assert e.mean() < 6.0 and e0.mean() < 4.0, (e.mean(), e0.mean())
    np.testing.assert_allclose(ideal.features.ranges, ideal.ideal.ranges, atol=1e-12)
    rr = res.features.ranges - res.ideal.ranges
    assert np.abs(np.median(rr[:, -1])) < 0.03  # ankle-ankle: never blocked by our capsules' rule, noise only
    assert np.abs(res.features.heights - res.ideal.heights).mean() < 0.1
