"""The vectorised kNN search equals KNNFingerprint (flat and zone-first) on sparse WiFi-like fingerprints."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.posture import KNNFingerprint
from inertia.posture._knn_search import grid_errors, sparse_distance_set, sparse_distances
from inertia.posture.features import not_heard_value, rssi_representation


def _wifi(seed: int = 0, n: int = 300, n_ap: int = 50):
    rng = np.random.default_rng(seed)
    rss = np.where(rng.random((n, n_ap)) < 0.25, rng.uniform(-100, -30, (n, n_ap)), np.nan)
    rss[0] = np.nan  # a row that hears nothing
    return rss, rng.uniform(0, 50, (n, 2)), rng.integers(0, 3, n)


@pytest.mark.parametrize("rep", ["positive", "exponential", "powed"])
@pytest.mark.parametrize("metric", ["euclidean", "manhattan", "sorensen"])
def test_sparse_distances_and_grid_equal_the_estimator(rep, metric):
    rss, pos, zones = _wifi()
    X = rssi_representation(rss, rep)
    q, t = np.arange(220, 300), np.arange(220)
    D = sparse_distances(X[q], X[t], metric, not_heard_value(rep))
    m = KNNFingerprint(k=4, p_s=2.0, metric=metric, radio_map="rows").fit(X[t], pos[t], zones=zones[t])
    np.testing.assert_allclose(D, m._distances(X[q]), atol=1e-9)
    errs = grid_errors(D, pos[t], pos[q], zones[t], [1, 4], [2.0], [False, True])
    assert set(errs) == {(1, 2.0, False), (1, 2.0, True), (4, 2.0, False), (4, 2.0, True)}
    for zf in (False, True):
        pred = m.set_params(zone_first=zf).predict(X[q])
        np.testing.assert_allclose(errs[(4, 2.0, zf)], np.linalg.norm(pred - pos[q], axis=1), atol=1e-9)


def test_zone_first_keeps_every_neighbour_in_the_voted_zone():
    rss, pos, zones = _wifi(1)
    X = rssi_representation(rss, "positive")
    m = KNNFingerprint(k=5, p_s=1.0, radio_map="rows", zone_first=True).fit(X[:250], pos[:250], zones=zones[:250])
    z, _, idx = m._zone_neighbours(X[250:])
    assert (m.zones_[idx] == z[:, None]).all()
    flat = KNNFingerprint(k=5, p_s=1.0, radio_map="rows").fit(X[:250], pos[:250], zones=zones[:250])
    np.testing.assert_array_equal(flat.predict_zone(X[250:]), z)  # the vote is the flat kNN's
    assert not np.allclose(flat.predict(X[250:]), m.predict(X[250:]))
    with pytest.raises(ValidationError, match="needs zones"):
        KNNFingerprint(zone_first=True).fit(X, pos)


def test_representations_order_heard_above_not_heard():
    rss = np.array([[-104.0, -40.0, np.nan]])
    for rep in ("positive", "exponential", "powed"):
        x = rssi_representation(rss, rep)
        assert x[0, 2] == not_heard_value(rep) < x[0, 0] < x[0, 1]
    np.testing.assert_allclose(rssi_representation(rss, "exponential")[0, 1], np.exp(-40 / 24))
    with pytest.raises(ValidationError, match="not-heard"):
        sparse_distances(np.zeros((1, 2)), np.zeros((1, 2)), "manhattan", not_heard=1.0)


_UJI = Path(os.environ.get("INERTIA_DATA", "/nonexistent")) / "ujiindoorloc"


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.skipif(not (_UJI / "trainingData.csv").is_file(), reason="ujiindoorloc not in INERTIA_DATA")
def test_on_ujiindoorloc_the_sparse_distances_equal_scipy():
    from inertia.io.ujiindoorloc import read_ujiindoorloc

    tr = read_ujiindoorloc(_UJI / "trainingData.csv").subset(slice(0, 3000))
    for rep in ("positive", "exponential", "powed"):
        X = rssi_representation(tr.rssi, rep)
        for metric, D in sparse_distance_set(X[:100], X[100:], ("euclidean", "manhattan", "sorensen"),
                                             not_heard_value(rep)).items():
            ref = KNNFingerprint(metric=metric, radio_map="rows").fit(X[100:], tr.position[100:])._distances(X[:100])
            np.testing.assert_allclose(D, ref, rtol=1e-9, atol=1e-9)
