"""Fingerprinting estimators (thesis eqs. 2.1-2.4) against hand-computed values and scikit-learn."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from sklearn.neighbors import KNeighborsRegressor

from inertia.core.errors import ValidationError
from inertia.posture import KNNFingerprint, ProbabilisticKNN, shepard_weights
from inertia.posture.features import rssi_representation


def _map(seed: int = 0, n_pos: int = 6, n_rep: int = 40, n_anchors: int = 4):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-0.5, 0.5, (n_pos, 3))
    mean = rng.uniform(-90, -40, (n_pos, n_anchors))
    X = np.repeat(mean, n_rep, axis=0) + rng.normal(0, 2.0, (n_pos * n_rep, n_anchors))
    return np.round(X), np.repeat(pos, n_rep, axis=0), pos, mean


def test_shepard_weights_follow_eq_2_2():
    w = shepard_weights([[1.0, 2.0]], 2.0)
    raw = np.array([1 / (1 + 1e-4), 1 / (4 + 1e-4)])
    np.testing.assert_allclose(w[0], raw / raw.sum())


def test_radio_map_is_the_mean_fingerprint_per_position_and_1nn_returns_a_trained_position():
    X, y, _pos, _ = _map()
    m = KNNFingerprint(k=1).fit(X, y)
    assert m.fingerprints_.shape == (6, 4)
    for i, p in enumerate(m.positions_):
        np.testing.assert_allclose(m.fingerprints_[i], X[np.isclose(y, p).all(axis=1)].mean(axis=0))
    pred = m.predict(X)
    assert np.isin(pred.round(9), m.positions_.round(9)).all()
    assert (np.linalg.norm(pred - y, axis=1) < 1e-9).mean() > 0.95  # well separated fingerprints


def test_interpolation_uses_the_k_nearest_with_shepard_weights():
    X, y, _, _ = _map(1)
    m = KNNFingerprint(k=3, p_s=2.0, metric="manhattan").fit(X, y)
    q = X[:5] + 3.0
    d, idx = m.kneighbors(q)
    full = np.abs(q[:, None, :] - m.fingerprints_[None]).sum(-1)
    np.testing.assert_allclose(d, np.sort(full, axis=1)[:, :3])
    w = 1 / (d ** 2 + 1e-4)
    np.testing.assert_allclose(m.predict(q), (w[..., None] * m.positions_[idx]).sum(1) / w.sum(1)[:, None])


def test_anchor_subset_uses_only_those_columns():
    X, y, _, _ = _map(2)
    a = KNNFingerprint(k=2, anchors=[0, 2]).fit(X, y)
    b = KNNFingerprint(k=2).fit(X[:, [0, 2]], y)
    np.testing.assert_allclose(a.predict(X[:30]), b.predict(X[:30, [0, 2]]))
    with pytest.raises(ValidationError, match="out of range"):
        KNNFingerprint(anchors=[7]).fit(X, y)


@pytest.mark.parametrize("metric", ["euclidean", "manhattan"])
@pytest.mark.parametrize("k", [1, 4])
def test_our_knn_equals_scikit_learn_on_identical_settings(metric, k):
    rng = np.random.default_rng(3)
    X, y = rng.normal(-70, 10, (300, 5)), rng.uniform(0, 10, (300, 2))
    q = rng.normal(-70, 10, (50, 5))
    ours = KNNFingerprint(k=k, p_s=2.0, metric=metric, radio_map="rows").fit(X, y).predict(q)
    ref = KNeighborsRegressor(n_neighbors=k, weights=lambda d: 1 / (d ** 2 + 1e-4), metric=metric,
                              algorithm="brute").fit(X, y).predict(q)
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_pknn_posteriors_are_bayes_with_uniform_priors_and_histogram_pmfs():
    X, y, _pos, _ = _map(4)
    m = ProbabilisticKNN(k=1, bin_db=1.0, pmf_floor=1e-3).fit(X, y)
    post = m.predict_posterior(X[:10])
    np.testing.assert_allclose(post.sum(axis=1), 1.0)
    # by hand for one row: product over anchors of the floored, renormalised histogram frequency at its bin
    i0 = np.flatnonzero(np.isclose(y, m.positions_[0]).all(axis=1))
    r = X[0]
    lik = []
    for p in m.positions_:
        rows = X[np.isclose(y, p).all(axis=1)]
        ll = 0.0
        for a in range(X.shape[1]):
            cnt = np.histogram(rows[:, a], bins=np.arange(m.bin_lo_, m.bin_lo_ + (m.n_bins_ + 1) * 1.0, 1.0))[0]
            pmf = np.maximum(cnt / len(rows), 1e-3)
            pmf /= pmf.sum()
            ll += np.log(pmf[int((r[a] - m.bin_lo_) // 1.0)])
        lik.append(ll)
    lik = np.exp(np.array(lik) - max(lik))
    np.testing.assert_allclose(post[0], lik / lik.sum(), rtol=1e-4)
    assert len(i0) == 40
    assert (np.linalg.norm(m.predict(X) - y, axis=1) < 1e-9).mean() > 0.9


def test_pknn_k_interpolates_posterior_weighted_and_bad_params_are_refused():
    X, y, _, _ = _map(5)
    m = ProbabilisticKNN(k=3, bin_db=2.0).fit(X, y)
    p, idx = m.kneighbors(X[:4])
    np.testing.assert_allclose(m.predict(X[:4]), (p[..., None] * m.positions_[idx]).sum(1) / p.sum(1)[:, None])
    for bad in ({"bin_db": 0.0}, {"pmf_floor": 1.5}, {"k": 0}):
        with pytest.raises(ValidationError):
            ProbabilisticKNN(**bad).fit(X, y)


def test_nan_is_not_heard():
    X, y, _, _ = _map(6)
    Xn = X.copy()
    Xn[::7, 1] = np.nan
    Xf = np.where(np.isnan(Xn), -100.0, Xn)
    np.testing.assert_allclose(KNNFingerprint().fit(Xn, y).predict(Xn), KNNFingerprint().fit(Xf, y).predict(Xf))
    r = rssi_representation(np.array([[np.nan, -50.0, 0.0, -120.0]]), "positive", -105.0)
    np.testing.assert_allclose(r, [[0.0, 55.0, 105.0, 0.0]])


_UJI = Path(os.environ.get("INERTIA_DATA", "/nonexistent")) / "ujiindoorloc"


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.skipif(not (_UJI / "validationData.csv").is_file(), reason="ujiindoorloc not in INERTIA_DATA")
def test_on_ujiindoorloc_our_knn_equals_scikit_learn():
    from inertia.io.ujiindoorloc import read_ujiindoorloc

    tr = read_ujiindoorloc(_UJI / "trainingData.csv")
    va = read_ujiindoorloc(_UJI / "validationData.csv").subset(slice(0, 200))
    Xtr, Xva = rssi_representation(tr.rssi, "powed"), rssi_representation(va.rssi, "powed")
    ours = KNNFingerprint(k=3, p_s=1.0, radio_map="rows").fit(Xtr, tr.position)
    d4, _ = ours.kneighbors(Xva, n_neighbors=4)
    untied = d4[:, 2] < d4[:, 3] * (1 - 1e-9)
    assert untied.sum() > 50
    ref = KNeighborsRegressor(n_neighbors=3, weights=lambda d: 1 / (d + 1e-4), algorithm="brute").fit(Xtr, tr.position)
    np.testing.assert_allclose(ours.predict(Xva[untied]), ref.predict(Xva[untied]), atol=1e-6)
