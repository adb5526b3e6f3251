"""Mirroring real Bandai-Namco rows: the reflections found, the skeletons' own asymmetry, an involution whose
positions and features are the reflected, side-swapped source's."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core import rotations as rot
from inertia.reconstruct.augment import database_mirror_map, mirrored_rows
from inertia.reconstruct.database import build_database
from inertia.reconstruct.metrics import body_segments
from inertia.reconstruct.mirror import partners, rest_asymmetry
from inertia.reconstruct.protocols import find_motion_files, read_motions
from tests.conftest import dataset_dir

pytestmark = pytest.mark.realdata


@pytest.fixture(scope="module")
def bandai():
    files = [f for f in find_motion_files([dataset_dir("bandai-namco-motion")]) if "_normal_" in f.name]
    one = [f for f in files if f.name.startswith("dataset-1_")][:3]
    two = [f for f in files if f.name.startswith("dataset-2_")][:3]
    assert one and two
    return build_database(read_motions(one + two))


def test_bandai_rows_mirror_consistently(bandai):
    db = bandai
    mm = database_mirror_map(db)
    got = dict(zip(db.skeleton.names, mm.reflections, strict=True))
    assert got["Hips"] == "z" and {got[s] for s in ("Spine", "Chest", "Neck", "Head")} == {"y"}
    assert {v for k, v in got.items() if k[-2:] in ("_L", "_R")} == {"point"}
    asym = [rest_asymmetry(sk, mm, db.reference) for sk in db.skeletons]
    assert max(asym) < 5e-4  # 0.40 mm (LowerLeg_R's rest offset has 0.4 mm in y that LowerLeg_L lacks)
    once = mirrored_rows(db, mm=mm)
    twice = mirrored_rows(once, mm=mm)
    np.testing.assert_allclose(np.abs(np.sum(twice.shapes * db.shapes, axis=-1)), 1.0, atol=1e-12)
    seg = body_segments(db.skeleton, db.reference)
    np.testing.assert_allclose(twice.positions[:, seg], db.positions[:, seg], atol=1e-9)
    # a recording's sensor sites are placed on its own skeleton; rebuilt rows use the database's skeleton of the same
    # offsets below the pelvis, whose sites differ by ~1e-7 m: the only difference mirroring twice leaves
    np.testing.assert_allclose(twice.ranges, db.ranges, atol=5e-7)
    np.testing.assert_allclose(twice.sensor_positions, db.sensor_positions, atol=5e-7)
    sig = partners(db.skeleton)
    want = (db.world_positions() * np.array([1.0, -1.0, 1.0]))[:, sig]
    assert np.abs(once.world_positions()[:, seg] - want[:, seg]).max() <= max(asym) + 1e-9
    f0, f1 = db.features(), once.features()
    k = mm.corrections()[[sig[db.sensor_segment(s)] for s in f0.sensors]]
    pred = rot.multiply(f0.orientations[:, [0, 2, 1, 4, 3]] * np.array([1.0, -1.0, 1.0, -1.0]), k)
    np.testing.assert_allclose(np.abs(np.sum(pred * f1.orientations, axis=-1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(f1.heights, f0.heights[:, [1, 0, 3, 2]], atol=2 * max(asym) + 1e-9)
