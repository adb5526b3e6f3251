"""``inertia reconstruct``: build-db, evaluate (self-exclusion), run (BVH that re-imports with the same poses),
experiment loto; and the recording file format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.body import Motion
from inertia.reconstruct import ShapeDatabase, build_database, ideal_features
from inertia.reconstruct.experiments import family_folds, loto, sweep
from inertia.reconstruct.recording import read_recording, write_recording
from tests.cli._helpers import run_main
from tests.reconstruct.conftest import varied_motion

TASKS = ["walk", "walk-back", "run", "dash", "bye", "punch"]


@pytest.fixture(scope="module")
def bvh_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("bvh")
    data = root / "part" / "data"
    data.mkdir(parents=True)
    for i, task in enumerate(TASKS):
        varied_motion(i, 24, 0.7 + 0.1 * i, task).to_bvh(data / f"dataset-1_{task}_normal_{i + 1:03d}.bvh")
    (root / "linked").symlink_to(data, target_is_directory=True)
    return root


def test_build_db_evaluate_and_run(bvh_dir, tmp_path, capsys):
    db_path = tmp_path / "db.npz"
    code, out, err = run_main(capsys, "reconstruct", "build-db", str(bvh_dir / "linked"), "--out", str(db_path))
    assert code == 0, err
    db = ShapeDatabase.load(db_path)
    assert db.n_rows == 6 * 24 and {r["task"] for r in db.recordings} == set(TASKS)
    assert {r["family"] for r in db.recordings} == {"walking", "running", "greeting", "fighting"}

    one = tmp_path / "one"
    one.mkdir()
    src = next((bvh_dir / "part" / "data").glob("*_run_*.bvh"))
    (one / src.name).symlink_to(src)
    js = tmp_path / "eval.json"
    code, out, err = run_main(capsys, "reconstruct", "evaluate", "--db", str(db_path), "--test-dir", str(one),
                              "--k", "3", "--json", str(js))
    assert code == 0, err
    res = json.loads(js.read_text())
    for key in ("position_error_cm", "orientation_error_deg", "relative_accuracy_pct", "joint_position_error_cm",
                "jitter", "frames", "frames_per_s", "per_task"):
        assert key in res
    assert res["frames"] == 24 and res["per_task"].keys() == {"run"}
    assert len(res["excluded"]) == 1 and "left out" in res["excluded"][0] and "excluded" in out
    assert res["position_error_cm"] > 0.1  # not matched against itself
    assert "fast search" in out
    js2 = tmp_path / "eval_exact.json"
    code, out, err = run_main(capsys, "reconstruct", "evaluate", "--db", str(db_path), "--test-dir", str(one),
                              "--k", "3", "--json", str(js2), "--search", "exact")
    assert code == 0, err
    exact = json.loads(js2.read_text())
    assert abs(exact["position_error_cm"] - res["position_error_cm"]) < 1e-4
    code, out, err = run_main(capsys, "reconstruct", "evaluate", "--db", str(db_path), "--test-dir", str(one),
                              "--json", str(js2), "--search", "bogus")
    assert code != 0 and "bogus" in out + err

    bvh_out = tmp_path / "rec.bvh"
    code, out, err = run_main(capsys, "reconstruct", "run", "--db", str(db_path), "--input", str(src),
                              "--out", str(bvh_out), "--k", "3")
    assert code == 0, err
    back = Motion.from_bvh(bvh_out)
    assert back.n_frames == 24
    # the written BVH re-imports with the reconstructed poses (its own frames are in the database: k=3 mixes)
    rec_q = back.orientations
    assert np.allclose(np.linalg.norm(rec_q, axis=2), 1.0)


def test_run_output_reimports_with_the_same_poses(db, tmp_path):
    from inertia.reconstruct import Reconstructor
    from inertia.reconstruct.output import motion_from_reconstruction

    m = varied_motion(40, 12)
    rec = Reconstructor(db, k=3).reconstruct(ideal_features(m))
    out = motion_from_reconstruction(db.skeleton, rec, 30.0)
    p = out.to_bvh(tmp_path / "r.bvh")
    back = Motion.from_bvh(p)
    dots = np.abs(np.sum(back.orientations * rec.orientations, axis=2))
    np.testing.assert_allclose(dots, 1.0, atol=1e-6)
    np.testing.assert_allclose(back.pose_positions("pelvis"), out.pose_positions("pelvis"), atol=1e-4)


def test_recording_round_trip_and_run_from_it(db, tmp_path, capsys):
    m = varied_motion(41, 10)
    f = ideal_features(m)
    path = write_recording(f, tmp_path / "rec.npz", 30.0)
    g, stream = read_recording(path)
    assert g.sensors == f.sensors and stream.rate == 30.0
    np.testing.assert_allclose(g.ranges, f.ranges)
    np.testing.assert_allclose(g.heights, f.heights, atol=1e-6)
    db_path = db.save(tmp_path / "db.npz")
    code, out, err = run_main(capsys, "reconstruct", "run", "--db", str(db_path), "--input", str(path),
                              "--out", str(tmp_path / "o.bvh"), "--k", "5", "--features", "ro,rh")
    assert code == 0, err
    assert "10 frames" in out
    assert Motion.from_bvh(tmp_path / "o.bvh").n_frames == 10


def test_a_recording_without_a_sensor_is_refused_by_name(tmp_path, capsys, db):
    f = ideal_features(varied_motion(42, 5)).subset("pelvis,wrist_left")
    path = write_recording(f, tmp_path / "rec.npz", 30.0)
    db_path = db.save(tmp_path / "db.npz")
    code, _, err = run_main(capsys, "reconstruct", "run", "--db", str(db_path), "--input", str(path),
                            "--out", str(tmp_path / "o.bvh"))
    assert code == 1 and "wrist_right.quat" in err


def test_loto_folds_hold_out_whole_families(tmp_path, capsys):
    motions = [varied_motion(i, 20, 0.7 + 0.1 * i, t) for i, t in enumerate(TASKS)]
    db = build_database(motions)
    folds = dict(family_folds(db))
    assert sorted(folds) == ["fighting", "greeting", "running", "walking"]
    assert sorted(db.recordings[i]["task"] for i in folds["running"]) == ["dash", "run"]
    res = loto(db, k=3, bounds_every=5)
    assert [f.family for f in res.folds] == sorted(folds)
    for f in res.folds:
        assert f.train_rows == db.n_rows - 20 * len(f.files)
    assert np.isfinite(res.average["position_error_cm"]) and res.average["frames"] == db.n_rows
    pts = sweep(db, "features", k=3, query_every=4)
    assert [p.name for p in pts] == ["RO", "RO+RH", "RO+RR", "RO+RR+RH"]
    js = tmp_path / "loto.json"
    db_path = db.save(tmp_path / "db.npz")
    code, out, err = run_main(capsys, "reconstruct", "experiment", "loto", "--db", str(db_path), "--json", str(js),
                              "--k", "3", "--family", "running")
    assert code == 0, err
    assert "running" in out and "average" in out
    data = json.loads(js.read_text())
    assert [f["family"] for f in data["folds"]] == ["running"] and len(data["folds"][0]["files"]) == 2


def test_figures_are_written(tmp_path, capsys):
    motions = [varied_motion(i, 20, 0.7 + 0.1 * i, t) for i, t in enumerate(TASKS)]
    db = build_database(motions)
    pts = sweep(db, "k", query_every=5)
    js = tmp_path / "sweep.json"
    js.write_text(json.dumps({"over": "k", "points": [p.to_dict() for p in pts]}))
    db_path = db.save(tmp_path / "db.npz")
    code, out, err = run_main(capsys, "reconstruct", "figures", "--db", str(db_path), "--out", str(tmp_path / "img"),
                              "--sweep", str(js), "--k", "3", "--animation-s", "0.4")
    assert code == 0, err
    for name in ("reconstruct_poses.png", "reconstruct_walk.gif", "reconstruct_sweep_k.png"):
        assert (tmp_path / "img" / name).stat().st_size > 1000, out


def test_build_db_extend_reads_only_new_files(bvh_dir, tmp_path, capsys):
    files = sorted((bvh_dir / "part" / "data").glob("*.bvh"))
    db_path = tmp_path / "db.npz"
    code, _, err = run_main(capsys, "reconstruct", "build-db", str(files[0]), str(files[1]), "--out", str(db_path))
    assert code == 0, err
    first = ShapeDatabase.load(db_path)
    code, out, err = run_main(capsys, "reconstruct", "build-db", str(bvh_dir / "part"), "--out", str(db_path),
                              "--extend")
    assert code == 0, err
    assert "4 read now" in out
    grown = ShapeDatabase.load(db_path)
    assert grown.n_rows == 6 * 24 and len(grown.recordings) == 6
    np.testing.assert_array_equal(grown.shapes[: first.n_rows], first.shapes)
