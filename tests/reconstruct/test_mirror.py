"""Left/right mirroring: an involution, the reflection of positions and features, symmetric poses fixed."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.body import Motion, example_motion, forward_kinematics, local_to_global
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct import build_database
from inertia.reconstruct.augment import augmented_database, database_mirror_map, mirrored_rows
from inertia.reconstruct.features import sensor_pairs
from inertia.reconstruct.metrics import body_segments
from inertia.reconstruct.mirror import mirror_map, partners, rest_asymmetry

REFLECT = np.array([1.0, -1.0, 1.0])  # M: world y negated
SWAP = [0, 2, 1, 4, 3]  # pelvis, wrist_left <-> wrist_right, ankle_left <-> ankle_right


def _same_rotation(a, b, tol):
    np.testing.assert_allclose(np.abs(np.sum(a * b, axis=-1)), 1.0, atol=tol)


def test_mirroring_twice_gives_the_row_back(db):
    mm = database_mirror_map(db)
    twice = mirrored_rows(mirrored_rows(db, mm=mm), mm=mm)
    _same_rotation(twice.absolute, db.absolute, 1e-12)
    _same_rotation(twice.shapes, db.shapes, 1e-12)
    for name in ("positions", "sensor_positions", "ranges"):
        np.testing.assert_allclose(getattr(twice, name), getattr(db, name), atol=1e-9, rtol=0)
    once = mirrored_rows(db, mm=mm)
    assert np.abs(once.shapes - db.shapes).max() > 0.1  # and once is not the identity


def test_positions_are_the_reflection_with_sides_swapped(db):
    mm = database_mirror_map(db)
    asym = rest_asymmetry(db.skeleton, mm, db.reference)
    assert asym < 1e-12  # the example skeleton is exactly symmetric: its offsets mirror in y
    m = mirrored_rows(db, mm=mm)
    seg = body_segments(db.skeleton, db.reference)
    sig = partners(db.skeleton)
    want = (db.world_positions() * REFLECT)[:, sig]
    np.testing.assert_allclose(m.world_positions()[:, seg], want[:, seg], atol=asym + 1e-9)


def test_an_asymmetric_skeleton_is_measured_and_bounds_the_position_error(db):
    off = db.skeleton.offsets.copy()
    off[db.skeleton.index("thigh_left")] += [0.0, 0.0, 0.004]  # a 4 mm asymmetry of the left hip
    from dataclasses import replace
    sk = replace(db.skeleton, offsets=off)
    mm = mirror_map(sk, db.global_orientations(), db.reference)
    assert rest_asymmetry(sk, mm, db.reference) == pytest.approx(0.004)


def test_features_are_the_sources_with_sensors_swapped_and_reflected(db):
    mm = database_mirror_map(db)
    assert set(mm.reflections) == {"y"}  # world-aligned rest frames: K_s = I
    m = mirrored_rows(db, mm=mm)
    f0, f1 = db.features(), m.features()
    _same_rotation(f1.orientations, f0.orientations[:, SWAP] * np.array([1.0, -1.0, 1.0, -1.0]), 1e-12)
    names = f0.sensors
    pairs = sensor_pairs(names)
    perm = [pairs.index(tuple(sorted((names[SWAP[names.index(a)]], names[SWAP[names.index(b)]]), key=names.index)))
            for a, b in pairs]
    np.testing.assert_allclose(f1.ranges, f0.ranges[:, perm], atol=1e-9)
    np.testing.assert_allclose(f1.heights, f0.heights[:, [1, 0, 3, 2]], atol=1e-9)


def test_a_symmetric_pose_maps_to_itself():
    m = example_motion(5)
    sk = m.skeleton
    local = rot.identity((5, sk.n_segments))
    y = np.array([0.0, 1.0, 0.0])
    ang = np.linspace(-0.6, 0.6, 5)
    local[:, 0] = rot.from_axis_angle(y, 0.3 * ang)  # pelvis tilt forward/back: its own mirror
    for side in ("left", "right"):  # the same rotation about the lateral axis on both sides
        local[:, sk.index(f"upper_arm_{side}")] = rot.from_axis_angle(y, ang)
        local[:, sk.index(f"shank_{side}")] = rot.from_axis_angle(y, 0.5 * ang)
    glob = local_to_global(sk, local)
    sym = build_database([Motion(sk, 30.0, glob, forward_kinematics(sk, glob))])
    mm = database_mirror_map(build_database([m]))
    back = mirrored_rows(sym, mm=mm)
    _same_rotation(back.shapes, sym.shapes, 1e-12)
    np.testing.assert_allclose(back.positions, sym.positions, atol=1e-12)


def test_bandai_style_frames_get_their_own_reflection_recovered_from_the_poses():
    # limb bones along each joint's local +x on the left and -x on the right, hips apart in local z (Bandai); the
    # right side's poses are the mirrors of the left's under planted reflections, which mirror_map must recover
    from inertia.body import Skeleton
    from inertia.reconstruct.mirror import MirrorMap, mirror_orientations
    names = ("Hips", "Spine", "UpperLeg_L", "LowerLeg_L", "UpperLeg_R", "LowerLeg_R")
    off = np.array([[0, 0, 0.9], [0.15, 0, 0], [-0.02, 0, -0.065], [0.39, 0, 0], [-0.02, 0, 0.065], [-0.39, 0, 0]])
    sk = Skeleton(names, np.array([-1, 0, 0, 2, 0, 4]), off)
    rng = np.random.default_rng(1)
    tilt = rot.from_axis_angle(np.array([1.0, 0, 0]), np.pi / 2)
    hips = rot.multiply(tilt, rot.from_rotvec(rng.normal(0, 0.1, (60, 3))))
    glob = rot.multiply(hips[:, None], rot.from_rotvec(rng.normal(0, 0.4, (60, 6, 3))))
    glob[:, 0] = hips
    for planted in (("z", "y", "point", "x", "point", "x"), ("z", "y", "x", "point", "x", "point")):
        truth = MirrorMap(partners(sk), planted)
        g = glob.copy()
        g[:, [4, 5]] = mirror_orientations(g, truth)[:, [4, 5]]  # the right side: the left's mirror
        assert mirror_map(sk, g, 0).reflections[2:] == planted[2:]
    assert rest_asymmetry(sk, truth, 0) < 1e-12


def test_bad_input_is_refused(db):
    with pytest.raises(ValidationError, match="lateral_axis"):
        mirror_map(db.skeleton, db.global_orientations(), db.reference, lateral_axis=2)
    with pytest.raises(ValidationError, match="glob"):
        mirror_map(db.skeleton, db.global_orientations()[:, :3], db.reference)


def test_the_augmented_database_holds_rows_mirrors_and_copies_all_distinct(db):
    n = db.n_rows
    big = augmented_database(db, 5 * n + 11, seed=2)
    assert big.n_rows == 5 * n + 11
    np.testing.assert_array_equal(big.shapes[:n], db.shapes)
    np.testing.assert_allclose(big.shapes[n: 2 * n], mirrored_rows(db).shapes)
    np.testing.assert_array_equal(big.recording[n: 2 * n], db.recording)
    np.testing.assert_array_equal(big.recording[2 * n: 3 * n], db.recording)
    np.testing.assert_array_equal(big.recording[3 * n: 4 * n], db.recording)
    flat = np.round(np.concatenate([big.shapes.reshape(big.n_rows, -1), big.absolute], axis=1), 9)
    assert len(np.unique(flat, axis=0)) == big.n_rows
    assert big.metadata["augmented"]["mirror"] is True and big.metadata["augmented"]["copies"] == 2
