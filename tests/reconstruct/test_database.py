"""The shape database: layout (eqs. 5.10-5.11, 5.21), persistence, extension, self-identification."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core import rotations as rot
from inertia.core.errors import FileFormatError, ValidationError
from inertia.reconstruct import ShapeDatabase, build_database, ideal_features, task_family
from tests.reconstruct.conftest import varied_motion


def test_rows_hold_the_shapes_and_the_pelvis_frame_positions(db, motions):
    m = motions[0]
    rows = db.rows_of([0])
    ps = m.pose_shape("pelvis")
    np.testing.assert_allclose(db.shapes[rows], ps.shape)
    np.testing.assert_allclose(db.global_orientations(rows), m.orientations, atol=1e-12)
    np.testing.assert_allclose(db.world_positions(rows), m.pose_positions("pelvis"), atol=1e-12)
    # eq. 5.21: relative orientations of the sensors are shape columns; ranges invariant to the pelvis rotation
    f = ideal_features(m)
    np.testing.assert_allclose(np.abs(np.sum(db.feature_ro(f.sensors)[rows] * f.relative_orientations(), axis=2)), 1.0,
                               atol=1e-12)
    np.testing.assert_allclose(db.feature_rr(f.sensors)[rows], f.ranges, atol=1e-12)
    g = db.features(rows)
    np.testing.assert_allclose(g.heights, f.heights, atol=1e-12)


def test_save_load_round_trip_and_extension_without_rebuilding(db, motions, tmp_path):
    p = db.save(tmp_path / "db.npz")
    back = ShapeDatabase.load(p)
    for name in ("absolute", "shapes", "positions", "sensor_positions", "ranges", "recording", "frame"):
        np.testing.assert_array_equal(getattr(back, name), getattr(db, name))
    assert back.recordings == db.recordings and back.placements == db.placements
    part = build_database(motions[:3])
    grown = part.extend(motions[3:])
    np.testing.assert_array_equal(grown.shapes, db.shapes)
    assert [r["name"] for r in grown.recordings] == [r["name"] for r in db.recordings]
    assert grown.summary()["rows"] == db.n_rows


def test_a_damaged_or_foreign_file_names_the_problem(db, tmp_path):
    p = db.save(tmp_path / "db.npz")
    raw = bytearray(p.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(FileFormatError):
        ShapeDatabase.load(bad)
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(FileFormatError, match="header"):
        ShapeDatabase.load(tmp_path / "other.npz")
    with pytest.raises(FileFormatError):
        ShapeDatabase.load(tmp_path / "missing.npz")


def test_the_database_finds_a_motion_it_holds(db, motions):
    assert db.find(motions[2]) == [2]
    assert db.find(varied_motion(50, 10)) == []
    smaller = db.without([2])
    assert smaller.n_rows == db.n_rows - motions[2].n_frames and 2 not in set(smaller.recording.tolist())


def test_skeletons_are_kept_per_recording(motions):
    from dataclasses import replace

    m = motions[0]
    longer = replace(m.skeleton, offsets=m.skeleton.offsets * 1.1)
    other = replace(m, skeleton=longer, positions=m.positions * 1.1)
    db = build_database([m, other])
    assert len(db.skeletons) == 2 and db.recordings[1]["skeleton"] == 1
    names = tuple(f"x{i}" for i in range(15))
    odd = replace(m, skeleton=replace(m.skeleton, names=names, aliases={"pelvis": "x0"}))
    with pytest.raises(ValidationError, match="segments"):
        db.extend([odd])
    assert rot.normalize(db.absolute).shape == db.absolute.shape


@pytest.mark.parametrize(("task", "family"), [("walk-turn-left", "walking"), ("dash", "running"),
                                              ("wave-both-hands", "greeting"), ("bye", "greeting"),
                                              ("raise-up-left-hand", "raising"), ("slash", "fighting"),
                                              ("dance-short", "dancing"), ("jump", "jump")])
def test_task_families_of_the_issue(task, family):
    assert task_family(task) == family
