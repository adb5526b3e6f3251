"""The runtime on real Bandai-Namco motions: the production path equals the reference on a fixed sample of queries
(held-out family), and the database records its files and takes."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.reconstruct import Reconstructor
from inertia.reconstruct.database import build_database
from inertia.reconstruct.experiments import family_folds
from inertia.reconstruct.protocols import find_motion_files, read_motions
from tests.conftest import dataset_dir
from tests.reconstruct.reference import reconstruct_one

pytestmark = pytest.mark.realdata


@pytest.fixture(scope="module")
def small_bandai():
    root = dataset_dir("bandai-namco-motion")
    files = find_motion_files([root])
    pick = [f for f in files if "_normal_" in f.name and f.name.startswith("dataset-1_")]
    pick = [f for f in pick if any(f"_{t}_" in f.name for t in ("walk", "run", "bye", "punch", "raise-up-both-hands"))]
    assert len(pick) >= 5, pick
    return build_database(read_motions(pick[:6]))


def test_production_equals_reference_on_bandai_queries(small_bandai):
    db = small_bandai
    folds = dict(family_folds(db))
    assert "walking" in folds and all(db.recordings[i]["file"] for i in folds["walking"])
    recs = folds["walking"]
    train = db.without(recs)
    rows = db.rows_of(recs[:1])[[10, 70]]
    f = db.features(rows)
    rec = Reconstructor(train, k=33).reconstruct(f)
    for t in range(len(rows)):
        q, order, w = reconstruct_one(train, f.sensors, f.orientations[t], f.ranges[t], f.heights[t], 33,
                                      {"ro": 1.0, "rr": 1.0, "rh": 1.0})
        assert rec.neighbours[t].tolist() == order
        np.testing.assert_allclose(rec.weights[t], w, atol=1e-9)
        sign = np.sign(np.sum(q * rec.orientations[t], axis=1))[:, None]
        np.testing.assert_allclose(rec.orientations[t] * sign, q, atol=1e-6)
    assert {r["take"] for r in db.recordings} and len(db.skeletons) >= 1


def _fast_vs_reference(train, f):
    from inertia.reconstruct._fast import HAVE_NUMBA, FastSearch
    from tests.reconstruct.test_fast import compare

    if not HAVE_NUMBA:
        pytest.skip("numba is not installed (the `fast` extra)")
    gamma = {"ro": 1.0, "rr": 1.0, "rh": 1.0}
    ties, n = compare(train, f, 33, gamma, FastSearch())
    a = Reconstructor(train, k=33).reconstruct(f)
    b = Reconstructor(train, k=33, search=FastSearch()).reconstruct(f)
    sign = np.sign(np.sum(a.orientations * b.orientations, axis=2))[..., None]
    np.testing.assert_allclose(b.orientations * sign, a.orientations, atol=1e-5)
    return ties, n


def test_fast_search_equals_the_reference_on_bandai_queries(small_bandai):
    db = small_bandai
    recs = dict(family_folds(db))["walking"]
    rows = db.rows_of(recs)[::7][:40]  # a fixed sample of held-out queries
    ties, n = _fast_vs_reference(db.without(recs), db.features(rows))
    assert ties <= 2, f"{ties} of {n} queries differ by near-ties"


@pytest.mark.slow
def test_fast_search_equals_the_reference_on_the_whole_bandai_database():
    from inertia.reconstruct.protocols import bandai_database

    dataset_dir("bandai-namco-motion")  # skips when absent
    db = bandai_database()
    fam = np.array([db.recordings[r]["family"] for r in db.recording])
    rows = np.flatnonzero(fam == "running")[::53][:64]  # 64 fixed held-out queries; N = 80,837 training rows
    ties, n = _fast_vs_reference(db.subset(fam != "running"), db.features(rows))
    assert ties <= 3, f"{ties} of {n} queries differ by near-ties"
