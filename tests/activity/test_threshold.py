"""The threshold classifier: training pieces against plain references, online paths against batch, JSON model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inertia.activity._refine import refine, refine_grid_counts
from inertia.activity._threshold import OnlineThreshold, ThresholdClassifier, _shortest
from inertia.activity.features import NodeFeatures
from inertia.activity.model import ActivityModel
from inertia.core.errors import ValidationError


def _stream(seed=0, n_episodes=30):
    rng = np.random.default_rng(seed)
    cent = {"sit": (0.3, 0.1), "stand": (0.99, 0.1), "walk": (0.95, 2.5), "lie": (0.0, 0.05)}
    X, y = [], []
    for _ in range(n_episodes):
        a = list(cent)[int(rng.integers(4))]
        n = int(rng.integers(40, 120))
        p, d = cent[a]
        X.append(np.column_stack([np.clip(p + 0.03 * rng.standard_normal(n), -1, 1),
                                  np.abs(d + 0.1 * d * rng.standard_normal(n))]))
        y += [a] * n
        gap = int(rng.integers(0, 10))  # a transition: null samples
        X.append(np.column_stack([rng.uniform(-1, 1, gap), rng.uniform(0, 3, gap)]))
        y += [""] * gap
    return np.vstack(X), np.array(y)


SMALL = {"l1_grid_s": (0, 0.2, 0.4), "l2_grid_s": (0, 0.4, 0.8), "l3_grid_s": (0, 0.4)}


@given(st.lists(st.booleans(), min_size=1, max_size=60), st.integers(0, 6), st.integers(0, 6), st.integers(0, 6))
@settings(max_examples=60, deadline=None)
def test_refine_grid_counts_match_the_plain_refinement(w, l1, l2, l3):
    w = np.repeat(np.asarray(w), 2)
    rng = np.random.default_rng(len(w))
    y = rng.integers(-1, 2, w.size)
    pos, neg = y == 1, y == 0
    tp, fp = refine_grid_counts(w, pos, neg, np.array([0, l1]), np.array([l2]), np.array([0, l3]))
    for i, a in enumerate((0, l1)):
        for k, c in enumerate((0, l3)):
            r = refine(w, a, l2, c)
            assert tp[i, 0, k] == np.sum(r & pos) and fp[i, 0, k] == np.sum(r & neg)


def test_refine_fills_short_interior_gaps_only():
    w = np.array([0, 0, 1, 1, 0, 1, 1, 0, 0, 0, 1, 0], bool)
    np.testing.assert_array_equal(refine(w, 2, 0, 0), [0, 0, 1, 1, 1, 1, 1, 0, 0, 0, 1, 0])
    np.testing.assert_array_equal(refine(w, 2, 2, 0), [0, 0, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0])


def test_shortest_interval_against_brute_force():
    rng = np.random.default_rng(3)
    v = np.sort(rng.standard_normal(200))
    t1, t2 = _shortest(v, np.array([90.0, 100.0]), 0.0)
    best = min(v[i + 179] - v[i] for i in range(21))
    assert t2[0] - t1[0] == pytest.approx(best) and (t1[1], t2[1]) == (v[0], v[-1])
    b1, b2 = _shortest(v, np.array([90.0]), 0.5)
    inside = np.mean((v >= b1[0]) & (v < b2[0]))
    assert inside >= 0.9 and (b1[0] / 0.5).is_integer() and (b2[0] / 0.5).is_integer()


def test_fit_learns_the_synthetic_activities_and_follows_the_grids():
    X, y = _stream()
    m = ThresholdClassifier(rate_hz=25.0, feature_kinds=["p", "dev"], null_label="", **SMALL).fit(X, y)
    assert list(m.classes_) == ["lie", "sit", "stand", "walk"]
    assert m.priority_metric_ in m.training_scores_
    allowed = {round(v * 25) for v in SMALL["l1_grid_s"]}
    assert set(m.refinement_[:, 0]) <= allowed
    Xt, yt = _stream(seed=1)
    pred = m.predict(Xt)
    lab = yt != ""
    assert np.mean(pred[lab] == yt[lab]) > 0.9
    # stand vs walk needs the dev-feature, sit vs stand the p-feature
    stand = m.combination_[list(m.classes_).index("stand")]["features"]
    assert 1 in stand


def test_fit_configurations_equal_separate_fits():
    X, y = _stream()
    base = ThresholdClassifier(rate_hz=25.0, feature_kinds=["p", "dev"], null_label="", **SMALL)
    many = base.fit_configurations(X, y, [[1], None])
    one = ThresholdClassifier(rate_hz=25.0, feature_kinds=["p", "dev"], null_label="", allowed_features=[1],
                              **SMALL).fit(X, y)
    np.testing.assert_array_equal(many[0].predict(X), one.predict(X))
    assert all(c["features"] == [1] for c in many[0].combination_)


@pytest.mark.parametrize("block", [1, 7, 500])
def test_online_blocks_and_sample_by_sample_agree_with_batch(block):
    X, y = _stream()
    m = ThresholdClassifier(rate_hz=25.0, feature_kinds=["p", "dev"], null_label="", **SMALL).fit(X, y)
    Xt = _stream(seed=2, n_episodes=8)[0]
    on = OnlineThreshold(m)
    got = []
    for i in range(0, len(Xt), block):
        out = on.update(Xt[i:i + block])
        assert on._done >= min(i + block, len(Xt)) - on.delay  # the delay stays bounded
        got.append(out)
    got.append(on.finish())
    np.testing.assert_array_equal(np.concatenate(got), m.predict_codes(Xt))


def test_parameters_are_checked_in_fit():
    X, y = _stream(n_episodes=4)
    with pytest.raises(ValidationError, match="feature_kinds"):
        ThresholdClassifier(feature_kinds=["p"]).fit(X, y)
    with pytest.raises(ValidationError, match="n_separations"):
        ThresholdClassifier(n_separations=1).fit(X, y)
    with pytest.raises(ValidationError, match="r_grid"):
        ThresholdClassifier(r_grid=(120,)).fit(X, y)


def test_model_json_round_trip(tmp_path):
    X, y = _stream()
    m = ThresholdClassifier(rate_hz=25.0, feature_kinds=["p", "dev"], null_label="", **SMALL).fit(X, y)
    model = ActivityModel([NodeFeatures("thigh", ("p", "dev"), "x")], m, {"dataset": "synthetic", "subjects": ["1"]})
    model.save(tmp_path / "m.json")
    text = (tmp_path / "m.json").read_text()
    assert '"unit": "m/s^2"' in text and '"refinement_s"' in text and '"rate_hz": 25.0' in text
    back = ActivityModel.load(tmp_path / "m.json")
    np.testing.assert_array_equal(back.classifier.predict_codes(X), m.predict_codes(X))
    assert back.trained_on == {"dataset": "synthetic", "subjects": ["1"]}
