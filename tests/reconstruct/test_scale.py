"""The chunked store of large databases: the same features, shapes and neighbours as the in-memory database."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import Reconstructor, ideal_features
from inertia.reconstruct._fast import FastSearch
from inertia.reconstruct.approx import ApproxSearch, have_faiss
from inertia.reconstruct.augment import augmented_database
from inertia.reconstruct.features import SENSORS
from inertia.reconstruct.scale import Prebuilt, build_store
from tests.reconstruct.conftest import varied_motion


def test_the_store_holds_the_augmented_rows_features_and_shapes(db, tmp_path):
    n = 4 * db.n_rows + 13
    big = augmented_database(db, n, seed=5)
    store = build_store(db, n, tmp_path / "s", seed=5, chunk=97)
    assert store.n_rows == n and (tmp_path / "s" / "shapes.npy").is_file()
    ref = FastSearch().prepare(big, SENSORS)
    for name in ("ro", "rr", "c"):
        np.testing.assert_array_equal(getattr(store.fast, name), getattr(ref, name))
    np.testing.assert_allclose(store.shapes, big.shapes, atol=1e-7)
    assert store.nbytes()["shapes_float32_on_disk"] == n * (db.skeleton.n_segments - 1) * 16
    f = ideal_features(varied_motion(91, 6, 1.1))
    a = Reconstructor(big, k=7, search=FastSearch()).reconstruct(f)
    b = Reconstructor(store.database, k=7, search=Prebuilt(FastSearch(), store.fast)).reconstruct(f)
    np.testing.assert_array_equal(a.neighbours, b.neighbours)
    np.testing.assert_allclose(a.orientations, b.orientations, atol=1e-6)
    with pytest.raises(ValidationError, match="sensors"):
        Reconstructor(store.database, sensors=("pelvis", "ankle_left"), search=Prebuilt(FastSearch(), store.fast))


@pytest.mark.skipif(not have_faiss(), reason="faiss is not installed (the `ann` extra)")
def test_the_index_over_the_store_equals_the_index_over_the_database(db, tmp_path):
    n = 3 * db.n_rows
    big = augmented_database(db, n, seed=1)
    store = build_store(db, n, tmp_path, seed=1)
    s = ApproxSearch(n_candidates=64, nprobe=4)
    p_db = s.prepare(big, SENSORS)
    p_st = s.prepare_arrays(SENSORS, *store.approx_arrays(), store.heights)
    f = big.features(np.arange(0, n, 37))
    a, _ = s.neighbours(p_db, f, 5, {"ro": 1.0, "rr": 1.0, "rh": 1.0})
    b, _ = s.neighbours(p_st, f, 5, {"ro": 1.0, "rr": 1.0, "rh": 1.0})
    assert np.mean(a == b) > 0.95  # float32 inputs of the embedding move few candidates
    assert (b[:, 0] == np.arange(0, n, 37)).mean() > 0.95
