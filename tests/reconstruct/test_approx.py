"""The approximate search: FAISS candidates re-ranked by the thesis's distance with the stated bound."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import Reconstructor, ideal_features
from inertia.reconstruct._fast import FastSearch
from inertia.reconstruct.approx import ApproxSearch, have_faiss
from tests.reconstruct.conftest import varied_motion

pytestmark = pytest.mark.skipif(not have_faiss(), reason="faiss is not installed (the `ann` extra)")
GAMMA = {"ro": 1.0, "rr": 1.0, "rh": 1.0}


def test_rows_find_themselves_and_all_candidates_give_the_bound_ranking(db):
    s = ApproxSearch(n_candidates=db.n_rows, nprobe=10_000)
    p = s.prepare(db, ("pelvis", "wrist_left", "wrist_right", "ankle_left", "ankle_right"))
    rows = np.array([2, 40, 130])
    idx, _ = s.neighbours(p, db.features(rows), 1, GAMMA)
    assert idx[:, 0].tolist() == rows.tolist()
    # every row a candidate: the re-ranking alone; with the bound instead of the maxima most neighbours stay
    f = ideal_features(varied_motion(77, 8, 0.9))
    got, _ = s.neighbours(p, f, 9, GAMMA)
    fs = FastSearch()
    exact, _ = fs.neighbours(fs.prepare(db, f.sensors), f, 9, GAMMA)
    recall = np.mean([len(set(a) & set(b)) / 9 for a, b in zip(got, exact, strict=True)])
    assert recall > 0.6
    rec = Reconstructor(db, k=9, search=ApproxSearch(n_candidates=64)).reconstruct(f)
    assert np.isfinite(rec.orientations).all() and rec.neighbours.shape == (8, 9)
    np.testing.assert_allclose(rec.weights.sum(axis=1), 1.0)


def test_bad_settings_are_refused(db):
    with pytest.raises(ValidationError, match="n_candidates"):
        ApproxSearch(n_candidates=0).prepare(db, ("pelvis", "ankle_left"))
    with pytest.raises(ValidationError, match="weights"):
        ApproxSearch(weights=(1.0, 0.0, 1.0)).prepare(db, ("pelvis", "ankle_left"))
