"""The fast search against part 1's float64 reference path (ExhaustiveSearch over ThesisKernel, itself tested
against the one-row-at-a-time reference): the same k neighbours except near-ties (combined distances within 1e-6
relative, counted), poses equal to 1e-5."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import ExhaustiveSearch, Reconstructor, ideal_features
from inertia.reconstruct._fast import HAVE_NUMBA, FastSearch, chord_angle_coefficients
from inertia.reconstruct._search import combine
from tests.reconstruct.conftest import varied_motion

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed (the `fast` extra)")
GAMMAS = [{"ro": 1.0, "rr": 1.0, "rh": 1.0}, {"ro": 1.0, "rr": 0.0, "rh": 1.0}, {"ro": 0.7, "rr": 0.3, "rh": 0.5},
          {"ro": 1.0, "rr": 0.0, "rh": 0.0}]


def compare(db, features, k, gamma, search, rel=1e-6):
    """(frames whose neighbour lists differ only by near-ties, frames compared); fails on any other difference."""
    exact = ExhaustiveSearch()
    pe = exact.prepare(db, features.sensors)
    which = [f for f in ("ro", "rr", "rh") if gamma.get(f, 0) > 0]
    d_all = combine(exact.kernel.distances(pe.kernel_state, features, which), gamma)
    ref_i, _ = exact.query(pe, features, k, gamma)
    got_i, got_d = search.neighbours(search.prepare(db, features.sensors), features, k, gamma)
    ties = 0
    for t in range(features.n_frames):
        if got_i[t].tolist() == ref_i[t].tolist():
            continue
        d_ref = d_all[t, ref_i[t]]
        d_got = d_all[t, got_i[t]]
        scale = np.abs(d_ref[np.isfinite(d_ref)]).max()
        assert np.allclose(d_got, d_ref, rtol=0, atol=rel * scale), (t, d_got - d_ref)
        ties += 1
    fin = np.isfinite(got_d)
    np.testing.assert_allclose(got_d[fin], np.take_along_axis(d_all, got_i, axis=1)[fin], rtol=1e-6)
    return ties, features.n_frames


def test_the_chord_polynomial_is_eq_5_23_to_float32_rounding():
    coef = chord_angle_coefficients()
    c2 = np.linspace(0, 2, 100001).astype(np.float32)
    u = c2 * np.float32(0.25)
    r = np.zeros_like(u)
    for a in coef[::-1]:
        r = r * u + a
    theta = np.float32(2) * np.sqrt(c2) * r
    ref = 2 * np.arccos(np.clip(1 - c2.astype(np.float64) / 2, -1, 1))  # 2 arccos|w| with |w| = 1 - c²/2
    assert np.abs(theta - ref).max() < 1e-6


@needs_numba
@pytest.mark.parametrize("gamma", GAMMAS)
def test_fast_equals_the_reference_on_synthetic_queries(db, gamma):
    f = ideal_features(varied_motion(99, 12, 0.9))
    ties, n = compare(db, f, 9, gamma, FastSearch())
    assert ties <= 1, f"{ties} of {n} frames differ by near-ties"
    one = f.slice(3, 4)  # the online path
    compare(db, one, 9, gamma, FastSearch(threads=2))


@needs_numba
def test_fast_handles_subsets_small_databases_and_flat_features(db):
    f = ideal_features(varied_motion(5, 4, 1.1), ("pelvis", "wrist_right", "ankle_left"))
    compare(db, f, 5, {"ro": 1.0, "rr": 1.0, "rh": 1.0}, FastSearch())
    tiny = db.subset(np.arange(4))
    i, _d = FastSearch().neighbours(FastSearch().prepare(tiny, f.sensors), f, 33, {"ro": 1.0, "rr": 0.0, "rh": 0.0})
    assert i.shape == (4, 4) and sorted(i[0].tolist()) == [0, 1, 2, 3]
    same = db.subset(np.zeros(5, dtype=np.int64))  # five copies of one row: every distance equal (uniform weights)
    rec = Reconstructor(same, sensors=f.sensors, k=3, search=FastSearch()).reconstruct(f.slice(0, 2))
    np.testing.assert_allclose(rec.weights, 1 / 3)
    assert rec.neighbours[0].tolist() == [0, 1, 2]


@needs_numba
def test_poses_equal_the_reference_to_1e_5(db):
    f = ideal_features(varied_motion(42, 10, 0.8))
    a = Reconstructor(db, k=17).reconstruct(f)
    b = Reconstructor(db, k=17, search=FastSearch()).reconstruct(f)
    c = Reconstructor(db, k=17, search=FastSearch(), batch_size=1).reconstruct(f)
    for other in (b, c):
        sign = np.sign(np.sum(a.orientations * other.orientations, axis=2))[..., None]
        np.testing.assert_allclose(other.orientations * sign, a.orientations, atol=1e-5)


def test_without_numba_the_reference_path_runs(db):
    f = ideal_features(varied_motion(8, 5))
    s = FastSearch(use_numba=False)
    a = Reconstructor(db, k=5).reconstruct(f)
    b = Reconstructor(db, k=5, search=s).reconstruct(f)
    assert b.neighbours.tolist() == a.neighbours.tolist()
    np.testing.assert_allclose(b.orientations, a.orientations)
    with pytest.raises(ValidationError, match="threads"):
        FastSearch(threads=0)


@needs_numba
def test_large_database_batches_run_frame_by_frame_and_agree(db, monkeypatch):
    from inertia.reconstruct import _fast

    monkeypatch.setattr(_fast, "_TWO_PASS", 0)
    f = ideal_features(varied_motion(11, 40, 1.2))
    for gamma in GAMMAS[:3]:
        ties, n = compare(db, f, 9, gamma, FastSearch())
        assert ties <= 1, f"{ties} of {n} frames differ by near-ties"
