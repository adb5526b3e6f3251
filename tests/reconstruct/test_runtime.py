"""The production runtime against the straightforward reference of eqs. 5.22-5.32 (tests/reconstruct/reference.py)."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import ExhaustiveSearch, Reconstructor, ideal_features, sensor_configurations
from inertia.reconstruct._search import combine, feature_weights, top_k, weights_over_k
from tests.reconstruct.conftest import varied_motion
from tests.reconstruct.reference import reconstruct_one


@pytest.mark.parametrize(("sensors", "k", "gamma"), [
    (("pelvis", "wrist_left", "wrist_right", "ankle_left", "ankle_right"), 5, {"ro": 1, "rr": 1, "rh": 1}),
    (("pelvis", "wrist_right", "ankle_left"), 9, {"ro": 1, "rr": 0, "rh": 1}),
    (("pelvis", "ankle_right"), 3, {"ro": 1, "rr": 1, "rh": 0}),
    (("pelvis", "wrist_left", "ankle_left", "ankle_right"), 1, {"ro": 1, "rr": 0, "rh": 0}),
    (("pelvis", "wrist_left", "wrist_right", "ankle_left", "ankle_right"), 17, {"ro": 0.7, "rr": 0.3, "rh": 0.5}),
])
def test_production_matches_the_reference(db, sensors, k, gamma):
    query = varied_motion(99, 6, 0.9)
    f = ideal_features(query, sensors)
    rec = Reconstructor(db, sensors=sensors, k=k, gamma=gamma, batch_size=5).reconstruct(f)
    for t in range(f.n_frames):
        q_ref, order, wk = reconstruct_one(db, sensors, f.orientations[t], f.ranges[t], f.heights[t], k, gamma)
        assert rec.neighbours[t].tolist() == order
        np.testing.assert_allclose(rec.weights[t], wk, atol=1e-9)
        same_sign = np.sign(np.sum(q_ref * rec.orientations[t], axis=1))[:, None]
        np.testing.assert_allclose(rec.orientations[t] * same_sign, q_ref, atol=1e-6)


def test_sensor_segments_carry_the_measured_orientations(db):
    query = varied_motion(7, 10)
    f = ideal_features(query)
    rec = Reconstructor(db, k=3).reconstruct(f)
    for b, s in enumerate(f.sensors):
        np.testing.assert_allclose(rec.orientations[:, db.sensor_segment(s)], f.orientations[:, b])
    norms = np.linalg.norm(rec.orientations, axis=2)
    np.testing.assert_allclose(norms, 1.0, atol=1e-12)


def test_a_database_row_finds_itself_first(db):
    rows = np.array([3, 50, 101])
    f = db.features(rows)
    rec = Reconstructor(db, k=1).reconstruct(f)
    assert rec.neighbours[:, 0].tolist() == rows.tolist()
    np.testing.assert_allclose(np.abs(np.sum(rec.orientations * db.global_orientations(rows), axis=2)), 1.0,
                               atol=1e-9)


def test_every_configuration_of_ch_5_6_1_runs(db):
    configs = sensor_configurations()
    assert len(configs) == 15 and len({len(c) for c in configs}) == 4
    f = db.features(np.array([0, 1]))
    for c in configs:
        rec = Reconstructor(db, sensors=c, k=3).reconstruct(f)
        assert np.isfinite(rec.orientations).all()


def test_the_helpers_follow_the_equations():
    d = np.array([[0.0, 1.0, 3.0, 3.0]])
    np.testing.assert_allclose(feature_weights(d), [[3 / 5, 2 / 5, 0, 0]])
    np.testing.assert_allclose(feature_weights(np.ones((1, 4))), [[0.25] * 4])
    c = combine({"ro": d.copy()}, {"ro": 1.0})
    assert np.isinf(c[0, 2]) and c[0, 0] == pytest.approx(-np.log(0.6))
    both = combine({"ro": d.copy(), "rr": d[:, ::-1].copy()}, {"ro": 0.5, "rr": 1.0})
    w1, w2 = feature_weights(d), feature_weights(d[:, ::-1])
    with np.errstate(divide="ignore"):
        np.testing.assert_allclose(both, -0.5 * np.log(w1) - np.log(w2))
    ties = np.array([[2.0, 1.0, 1.0, 0.5, 1.0]])
    assert top_k(ties, 3).tolist() == [[3, 1, 2]]
    np.testing.assert_allclose(weights_over_k(np.array([[1.0, 2.0, 4.0]])), [[3 / 5, 2 / 5, 0]])
    np.testing.assert_allclose(weights_over_k(np.array([[1.0]])), [[1.0]])


def test_bad_settings_are_refused_by_name(db):
    with pytest.raises(ValidationError, match="pelvis"):
        Reconstructor(db, sensors="wrist_left,ankle_left")
    with pytest.raises(ValidationError, match="k must"):
        Reconstructor(db, k=0)
    with pytest.raises(ValidationError, match="gamma"):
        Reconstructor(db, gamma={"ro": 2.0})
    f = ideal_features(varied_motion(3, 4))
    no_ranges = type(f)(f.sensors, f.orientations, None, f.heights)
    with pytest.raises(ValidationError, match="ranges"):
        Reconstructor(db).reconstruct(no_ranges)
    q = f.orientations.copy()
    q[2, 1] = np.nan
    with pytest.raises(ValidationError, match="frame 2"):
        Reconstructor(db).reconstruct(type(f)(f.sensors, q, f.ranges, f.heights))


def test_the_search_is_replaceable(db):
    class Nearest(ExhaustiveSearch):
        calls = 0

        def query(self, prepared, features, k, gamma):
            Nearest.calls += 1
            return super().query(prepared, features, 1, gamma)

    rec = Reconstructor(db, k=5, search=Nearest()).reconstruct(db.features(np.arange(3)))
    assert Nearest.calls == 1 and rec.neighbours.shape == (3, 1)
