"""Robust matching (issue 21, item 2) on small synthetic databases: each variant switched off is the plain method,
a range with a large injected bias is dropped and the others kept, the masked search is eq. 5.24 on the kept pairs,
the online temporal consistency is causal, and the nested selection never sees the held-out family."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.core.errors import FileFormatError, ValidationError
from inertia.reconstruct import Reconstructor, build_database, ideal_features
from inertia.reconstruct._fast import FastSearch
from inertia.reconstruct._search import ExhaustiveSearch
from inertia.reconstruct.features import Features, sensor_pairs
from inertia.reconstruct.robust import (
    RobustOptions,
    candidate_sets,
    predicted_ranges,
    reject_ranges,
    robust_reconstruct,
    run_starts,
    select,
)
from inertia.reconstruct.robust_study import gamma_grid, load_table, robust_study, save_table
from tests.cli._helpers import run_main
from tests.reconstruct.conftest import varied_motion

SEARCHES = [FastSearch, ExhaustiveSearch]


@pytest.fixture(scope="module")
def query():
    return ideal_features(varied_motion(11, 40, 0.9, "walk"))


def _biased(f: Features, pair: int, bias: float) -> Features:
    r = f.ranges.copy()
    r[:, pair] += bias
    return Features(f.sensors, f.orientations, r, f.heights)


@pytest.mark.parametrize("make", SEARCHES)
def test_switched_off_is_the_plain_method(db, query, make):
    recon = Reconstructor(db, k=5, search=make(), batch_size=16)
    plain = recon.reconstruct(query)
    for opt in (None, RobustOptions(), RobustOptions(range_threshold_m=50.0), RobustOptions(candidates=4)):
        rob = robust_reconstruct(recon, query, opt)
        np.testing.assert_array_equal(rob.neighbours, plain.neighbours)
        np.testing.assert_array_equal(rob.weights, plain.weights)
        np.testing.assert_array_equal(rob.orientations, plain.orientations)
        assert not rob.rejected.any()
    # gamma 0 for RR: nothing to reject, whatever the threshold
    recon2 = Reconstructor(db, k=5, search=make(), gamma={"ro": 1.0, "rr": 0.0, "rh": 0.5})
    rob = robust_reconstruct(recon2, _biased(query, 0, 5.0), RobustOptions(range_threshold_m=0.0))
    np.testing.assert_array_equal(rob.neighbours, recon2.reconstruct(query).neighbours)


def test_temporal_weight_zero_and_restarts_are_plain(db, query):
    recon = Reconstructor(db, k=5, search=FastSearch())
    plain = recon.reconstruct(query)
    rows, d, _ = candidate_sets(recon, query, RobustOptions(temporal_weight=1.0, candidates=3))
    assert rows.shape == (query.n_frames, 15)
    nb, w = select(recon, rows, d, 0.0)
    np.testing.assert_array_equal(nb, plain.neighbours)
    np.testing.assert_allclose(w, plain.weights, rtol=0, atol=1e-12)
    # every frame a run of its own: nothing to be consistent with
    nb, w = select(recon, rows, d, 5.0, starts=np.ones(query.n_frames, dtype=bool))
    np.testing.assert_array_equal(nb, plain.neighbours)


def test_temporal_consistency_changes_poses_and_is_causal(db, query):
    recon = Reconstructor(db, k=5, search=FastSearch())
    opt = RobustOptions(temporal_weight=4.0, candidates=4)
    base = robust_reconstruct(recon, query, opt)
    plain = recon.reconstruct(query)
    assert (base.neighbours != plain.neighbours).any()  # the term does something
    # change the future (frames 25 on): frames 0-24 unchanged
    q, r, h = query.orientations.copy(), query.ranges.copy(), query.heights.copy()
    q[25:], r[25:], h[25:] = q[25:][::-1], r[25:][::-1], h[25:][::-1]
    changed = Features(query.sensors, q, r, h)
    later = robust_reconstruct(recon, changed, opt)
    np.testing.assert_array_equal(later.neighbours[:25], base.neighbours[:25])
    np.testing.assert_array_equal(later.orientations[:25], base.orientations[:25])
    assert (later.neighbours[25:] != base.neighbours[25:]).any()


def test_run_starts():
    rec = np.array([0, 0, 0, 1, 1, 1, 1])
    fr = np.array([0, 1, 2, 0, 1, 3, 4])
    np.testing.assert_array_equal(run_starts(rec, fr), [True, False, False, True, False, True, False])


def test_reject_ranges_one_sided():
    measured = np.array([[1.0, 2.0, 3.0]])
    predicted = np.array([[1.05, 1.5, 3.5]])
    np.testing.assert_array_equal(reject_ranges(measured, predicted, 0.2), [[False, True, False]])
    assert not reject_ranges(measured, predicted, None).any()
    rows = np.array([[0, 1]])
    w = np.array([[0.75, 0.25]])
    np.testing.assert_allclose(predicted_ranges(np.array([[1.0, 2.0], [3.0, 4.0]]), rows, w), [[1.5, 2.5]])


@pytest.mark.parametrize("make", SEARCHES)
def test_a_biased_range_is_rejected_and_the_others_kept(motions, make):
    # the query motion is in the database: its neighbours predict its true ranges closely
    database = build_database(motions)
    truth = ideal_features(motions[2])
    recon = Reconstructor(database, k=3, search=make())
    pair = 4
    rob = robust_reconstruct(recon, _biased(truth, pair, 1.0), RobustOptions(range_threshold_m=0.3))
    assert rob.rejected[:, pair].all()
    assert not np.delete(rob.rejected, pair, axis=1).any()
    # with the bias dropped the search finds the motion's own rows again; without rejection it does not always
    own = set(database.rows_of([2]).tolist())
    assert all(r in own for r in rob.neighbours[:, 0])
    assert not robust_reconstruct(recon, truth, RobustOptions(range_threshold_m=0.3)).rejected.any()


def test_masked_search_fast_equals_exact(db, query):
    """Eq. 5.24 on the kept pairs: the compiled path and the float64 path agree, and both equal a database whose
    dropped pairs are the query's own values (a zero term)."""
    biased = _biased(_biased(query, 1, 0.8), 6, 1.2)
    opt = RobustOptions(range_threshold_m=0.25)
    fast = robust_reconstruct(Reconstructor(db, k=5, search=FastSearch()), biased, opt)
    exact = robust_reconstruct(Reconstructor(db, k=5, search=ExhaustiveSearch()), biased, opt)
    np.testing.assert_array_equal(fast.rejected, exact.rejected)
    assert fast.rejected[:, [1, 6]].any()
    np.testing.assert_array_equal(fast.neighbours, exact.neighbours)
    np.testing.assert_allclose(fast.weights, exact.weights, atol=1e-5)


def test_masked_search_is_the_distance_on_kept_pairs(db, query):
    recon = Reconstructor(db, k=4, search=ExhaustiveSearch(), gamma="rr")
    f = query.slice(0, 3)
    mask = np.ones(len(sensor_pairs(recon.sensors)), dtype=bool)
    mask[[0, 5]] = False
    from inertia.reconstruct.robust import _neighbours

    rows, _ = _neighbours(recon.search, recon._prepared, db.n_rows, f, 4, recon.gamma, mask)
    d = np.linalg.norm(f.ranges[:, None, mask] - db.feature_rr(recon.sensors)[None, :, mask], axis=2)
    np.testing.assert_array_equal(rows, np.argsort(d, axis=1, kind="stable")[:, :4])


def test_options_are_validated():
    with pytest.raises(ValidationError, match="range_threshold_m"):
        RobustOptions(range_threshold_m=-1.0)
    with pytest.raises(ValidationError, match="temporal_weight"):
        RobustOptions(temporal_weight=float("nan"))
    with pytest.raises(ValidationError, match="candidates"):
        RobustOptions(candidates=0)


def test_gamma_grid():
    grid = gamma_grid()
    assert len(grid) == 19 and all(max(g.values()) == 1.0 for g in grid)
    assert {"ro": 1.0, "rr": 1.0, "rh": 1.0} in grid
    with pytest.raises(ValidationError, match="1.0"):
        gamma_grid((0.25, 0.5))


@pytest.fixture(scope="module")
def family_db():
    tasks = ["walk", "walk", "run", "run", "wave", "bye", "punch", "kick"]
    return build_database([varied_motion(i, 24, 0.6 + 0.1 * i, t) for i, t in enumerate(tasks)])


SMALL = {"k": 3, "query_every": 2, "inner_recordings": 1, "search_of": FastSearch,
         "gammas": [{"ro": 1.0, "rr": 1.0, "rh": 1.0}, {"ro": 1.0, "rr": 0.25, "rh": 0.5}],
         "thresholds": (None, 0.05), "weights": (0.0, 2.0)}


def test_selection_never_sees_the_held_out_family(family_db):
    """By construction: wreck the held-out family's features; its chosen settings stay, its scores change."""
    table = family_db.features()
    res = robust_study(family_db, table, families=["running"], **SMALL)
    held = family_db.rows_of([i for i, r in enumerate(family_db.recordings) if r["family"] == "running"])
    rng = np.random.default_rng(0)
    q = table.orientations.copy()
    q[held] = rng.normal(size=q[held].shape)
    q[held] /= np.linalg.norm(q[held], axis=-1, keepdims=True)
    r = table.ranges.copy()
    r[held] += rng.uniform(0, 1, r[held].shape)
    wrecked = Features(table.sensors, q, r, table.heights)
    res2 = robust_study(family_db, wrecked, families=["running"], **SMALL)
    (f1,), (f2,) = res["folds"], res2["folds"]
    assert f1["chosen"] == f2["chosen"]
    assert f1["scores"]["plain"]["position_error_cm"] != f2["scores"]["plain"]["position_error_cm"]
    assert set(f1["scores"]) == {"plain", "gamma", "reject", "temporal", "combined"}
    # and the inner scores do depend on the training families' features
    others = np.setdiff1d(np.arange(family_db.n_rows), held)
    r3 = table.ranges.copy()
    r3[others] += rng.uniform(0, 1, r3[others].shape)
    res3 = robust_study(family_db, Features(table.sensors, table.orientations, r3, table.heights),
                        families=["running"], variants=["reject"], **SMALL)
    assert res3["folds"][0]["chosen"]["reject"]["inner"] != f1["chosen"]["reject"]["inner"]


def test_table_round_trip_and_bad_file(tmp_path, family_db):
    table = family_db.features()
    save_table(table, tmp_path / "t.npz", {"seed": 3})
    back, summary = load_table(tmp_path / "t.npz", family_db.n_rows)
    np.testing.assert_array_equal(back.ranges, table.ranges)
    assert summary == {"seed": 3}
    with pytest.raises(FileFormatError, match="rows"):
        load_table(tmp_path / "t.npz", family_db.n_rows + 1)
    (tmp_path / "bad.npz").write_bytes(b"not an archive")
    with pytest.raises(FileFormatError, match="bad.npz"):
        load_table(tmp_path / "bad.npz")


def test_cli_experiment_robust(tmp_path, capsys, family_db):
    family_db.save(tmp_path / "db.npz")
    save_table(family_db.features(), tmp_path / "table.npz", {"seed": 0})
    code, out, err = run_main(capsys, "reconstruct", "experiment", "robust", "--db", str(tmp_path / "db.npz"),
                              "--table", str(tmp_path / "table.npz"), "--json", str(tmp_path / "r.json"), "--k",
                              "3", "--query-every", "3", "--inner-recordings", "1", "--variant", "plain",
                              "--variant", "reject", "--family", "greeting")
    assert code == 0, err
    res = json.loads((tmp_path / "r.json").read_text())
    assert [f["family"] for f in res["folds"]] == ["greeting"]
    assert set(res["mean"]) == {"plain", "reject"}
    assert "mean over families" in out
    code, _, err = run_main(capsys, "reconstruct", "experiment", "robust", "--db", str(tmp_path / "db.npz"),
                            "--table", str(tmp_path / "table.npz"), "--json", str(tmp_path / "r2.json"),
                            "--variant", "bogus")
    assert code != 0 and "bogus" in err


@pytest.mark.parametrize("make", SEARCHES)
def test_robust_search_in_the_runtime(db, query, make):
    """As a search of the runtime: off, the plain neighbours; with both steps, robust_reconstruct's over one take,
    whatever the batch size (the temporal chain runs across batches)."""
    from inertia.reconstruct.robust import RobustSearch

    plain = Reconstructor(db, k=5, search=make()).reconstruct(query)
    off = Reconstructor(db, k=5, search=RobustSearch(make())).reconstruct(query)
    np.testing.assert_array_equal(off.neighbours, plain.neighbours)
    opt = RobustOptions(range_threshold_m=0.1, temporal_weight=2.0)
    biased = _biased(query, 3, 0.7)
    ref = robust_reconstruct(Reconstructor(db, k=5, search=make()), biased, opt)
    via = Reconstructor(db, k=5, search=RobustSearch(make(), opt), batch_size=7).reconstruct(biased)
    np.testing.assert_array_equal(via.neighbours, ref.neighbours)
    np.testing.assert_allclose(via.orientations, ref.orientations, atol=1e-12)
    with pytest.raises(ValidationError, match="fast or the exact"):
        RobustSearch(object())


def test_cli_run_and_evaluate_robust_options(tmp_path, capsys, motions):
    from inertia.body import Motion

    data = tmp_path / "data"
    data.mkdir()
    for i, m in enumerate(motions[:4]):
        m.to_bvh(data / f"dataset-1_{m.labels['task']}_normal_{i + 1:03d}.bvh")
    test = tmp_path / "test"
    test.mkdir()
    motions[5].to_bvh(test / "dataset-1_kick_normal_009.bvh")
    code, _, err = run_main(capsys, "reconstruct", "build-db", str(data), "--out", str(tmp_path / "db.npz"))
    assert code == 0, err
    common = ["--db", str(tmp_path / "db.npz"), "--k", "3"]
    js = tmp_path / "e.json"
    code, _, err = run_main(capsys, "reconstruct", "evaluate", *common, "--test-dir", str(test), "--json", str(js),
                            "--bounds-every", "0", "--gamma", "ro=1,rr=0.5,rh=0.25", "--range-threshold", "0.2",
                            "--temporal-weight", "1")
    assert code == 0, err
    res = json.loads(js.read_text())
    assert res["robust"] == {"range_threshold_m": 0.2, "temporal_weight": 1.0}
    assert res["settings"]["gamma"] == {"ro": 1.0, "rr": 0.5, "rh": 0.25}
    assert res["settings"]["search"] == "RobustSearch"
    kick = str(test / "dataset-1_kick_normal_009.bvh")
    code, _, err = run_main(capsys, "reconstruct", "run", *common, "--input", kick,
                            "--out", str(tmp_path / "r.bvh"), "--temporal-weight", "2")
    assert code == 0, err
    assert Motion.from_bvh(tmp_path / "r.bvh").n_frames == motions[5].n_frames
    code, out, err = run_main(capsys, "reconstruct", "run", *common, "--input", kick,
                              "--out", str(tmp_path / "r2.bvh"), "--gamma", "ro=2")
    assert code != 0 and "--gamma" in out + err


def test_given_settings_are_only_scored(tmp_path, capsys, family_db):
    table = family_db.features()
    res = robust_study(family_db, table, families=["running"], **SMALL)
    again = robust_study(family_db, table, families=["running"],
                         chosen={f["family"]: f["chosen"] for f in res["folds"]}, **SMALL)
    assert again["selection"] == "given"
    assert again["folds"][0]["scores"] == res["folds"][0]["scores"]
    with pytest.raises(ValidationError, match="running"):
        robust_study(family_db, table, families=["running"], chosen={"running": {}}, **SMALL)
    (tmp_path / "bad.json").write_text("{}")
    family_db.save(tmp_path / "db.npz")
    save_table(table, tmp_path / "table.npz")
    code, out, err = run_main(capsys, "reconstruct", "experiment", "robust", "--db", str(tmp_path / "db.npz"),
                              "--table", str(tmp_path / "table.npz"), "--json", str(tmp_path / "r.json"),
                              "--chosen", str(tmp_path / "bad.json"))
    assert code != 0 and "bad.json" in out + err
