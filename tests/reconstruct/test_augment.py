"""The augmented database without mirrors: exact size, seeded, distinct consistent poses, folds hold out copies."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import Reconstructor
from inertia.reconstruct.augment import augmented_database, database_bytes


def test_copies_are_distinct_consistent_poses(db):
    big = augmented_database(db, 2 * db.n_rows + 7, seed=3, mirror=False)
    assert big.n_rows == 2 * db.n_rows + 7
    np.testing.assert_array_equal(big.shapes[: db.n_rows], db.shapes)
    copy = big.shapes[db.n_rows: 2 * db.n_rows]
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(copy * db.shapes, axis=-1)), 0, 1))
    assert 0.005 < np.median(angle) < 0.15  # small: about 1-3 degrees per segment
    np.testing.assert_array_equal(big.recording[db.n_rows: 2 * db.n_rows], db.recording)
    # the stored features are those of the stored pose (ranges and positions recomputed by forward kinematics)
    rows = np.array([db.n_rows + 4, 2 * db.n_rows + 3])
    rec = Reconstructor(big, k=1).reconstruct(big.features(rows))
    assert rec.neighbours[:, 0].tolist() == rows.tolist()
    again = augmented_database(db, 2 * db.n_rows + 7, seed=3, mirror=False)
    np.testing.assert_array_equal(again.shapes, big.shapes)
    assert not np.array_equal(augmented_database(db, db.n_rows + 5, seed=4, mirror=False).shapes[-5:], big.shapes[-5:])
    assert database_bytes(big) > database_bytes(db)
    held = big.without([0])
    assert not np.isin(held.recording, [0]).any()


def test_bad_sizes_are_refused(db):
    with pytest.raises(ValidationError, match="n_rows"):
        augmented_database(db, 3)
    with pytest.raises(ValidationError, match="sigma"):
        augmented_database(db, db.n_rows + 1, sigma_rad=1.0)
