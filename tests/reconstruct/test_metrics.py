"""Metrics: e^P, e^O, the bounds m/M by brute force, relative accuracy as the text defines it."""

from __future__ import annotations

import numpy as np

from inertia.body import Skeleton
from inertia.core import rotations as rot
from inertia.reconstruct import build_database
from inertia.reconstruct import metrics as mt
from inertia.reconstruct.evaluate import evaluate_rows
from tests.reconstruct.conftest import varied_motion


def test_angle_uses_the_absolute_value():
    q = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.3)
    assert mt.angle(q, -q) == 0.0
    assert abs(mt.angle(q, rot.identity()) - 0.3) < 1e-12


def test_helper_roots_are_not_body_segments():
    sk = Skeleton(("root", "hips", "spine"), np.array([-1, 0, 1]), np.zeros((3, 3)))
    assert mt.body_segments(sk, 1).tolist() == [1, 2]


def test_bounds_equal_a_brute_force_over_the_database(db):
    rows = np.array([5, 40, 77])
    segs = mt.body_segments(db.skeleton, db.reference)
    cols = np.array([int(np.flatnonzero(db.others == s)[0]) for s in segs if s != db.reference])
    m_p, big_p, m_o, big_o = mt.bounds(db.positions[rows], db.shapes[rows], db.positions, db.shapes, segs, cols,
                                       len(segs))
    q_true = db.global_orientations(rows)
    p_true = db.world_positions(rows)
    for t in range(len(rows)):
        ep, eo = [], []
        for n in range(db.n_rows):
            q_n = db.global_orientations(np.array([n]))[0]
            # g^R(q~, p_n): the training shape rotated by the *true* pelvis orientation
            q_rot = np.empty_like(q_n)
            q_rot[db.reference] = q_true[t, db.reference]
            q_rot[db.others] = rot.multiply(q_true[t, db.reference], db.shapes[n])
            p_rot = rot.rotate(q_true[t, db.reference], db.positions[n])
            ep.append(np.linalg.norm(p_rot[segs] - p_true[t, segs], axis=1).mean())
            eo.append(mt.angle(q_rot[segs], q_true[t, segs]).mean())
        assert m_p[t] == 0.0 or abs(m_p[t] - min(ep)) < 1e-9
        np.testing.assert_allclose([m_p[t], big_p[t], m_o[t], big_o[t]], [min(ep), max(ep), min(eo), max(eo)],
                                   atol=1e-7)  # the bounds' angles are 2 arccos|w|: ~3e-8 rad near 0
        assert min(ep) < 1e-9  # the row itself is in the database


def test_relative_accuracy_is_m_minus_e_over_m_minus_m():
    np.testing.assert_allclose(mt.relative_accuracy(np.array([1.0, 3.0, 0.5]), np.array([1.0, 1.0, 1.0]),
                                                    np.array([3.0, 3.0, 3.0])), [100.0, 0.0, 125.0])
    assert np.isnan(mt.relative_accuracy(np.array([1.0]), np.array([2.0]), np.array([2.0])))[0]


def test_jitter_of_a_constant_velocity_is_zero():
    p = np.zeros((10, 2, 3))
    p[:, 1, 0] = np.arange(10) * 0.1
    assert mt.jitter(p, 30.0, [0, 1]) < 1e-9
    assert np.isnan(mt.jitter(p[:3], 30.0, [0, 1]))


def test_evaluation_of_held_out_rows(db):
    train = db.without([0])
    res, rec = evaluate_rows(train, db, db.rows_of([0]), k=3, bounds_every=2)
    assert rec.neighbours.shape == (30, 3) and not np.isin(rec.neighbours, train.rows_of([0])).any()
    m = res.metrics
    assert res.frames == 30 and res.bounds_frames == 15
    assert 0 < m["position_error_cm"] < 30 and 0 < m["orientation_error_deg"] < 60
    assert m["orientation_error_nonsensor_deg"] > m["orientation_error_deg"]  # sensor segments contribute 0
    assert m["joint_position_error_cm"] > m["position_error_cm"]  # the pelvis' 0 is not averaged in
    assert np.isfinite(m["relative_accuracy_pct"]) and np.isfinite(m["jitter"])
    assert set(res.per_task) == {db.recordings[0]["task"]}


def test_a_better_reconstruction_scores_better():
    motions = [varied_motion(i, 30, 0.7 + 0.1 * i) for i in range(4)]
    db = build_database(motions)
    good, _ = evaluate_rows(db.without([0]), db, db.rows_of([0]), k=3, bounds_every=1)
    only_ro, _ = evaluate_rows(db.without([0]), db, db.rows_of([0]), k=3, gamma="ro",
                               sensors="pelvis,ankle_left", bounds_every=1)
    assert good.metrics["position_error_cm"] < only_ro.metrics["position_error_cm"]
    assert good.metrics["relative_accuracy_pct"] > only_ro.metrics["relative_accuracy_pct"]
