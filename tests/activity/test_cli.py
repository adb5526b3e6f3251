"""``inertia activity`` end to end on a small synthetic DSADS-layout folder."""

from __future__ import annotations

import json

import pytest

from inertia.activity.model import ActivityModel, train_model
from inertia.activity.protocols.data import load_dsads
from inertia.core.stream import Channel, SensorStream


@pytest.fixture(scope="module")
def model_path(dsads_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("m") / "model.json"
    train_model(load_dsads(dsads_dir, [1, 2]), dataset="dsads").save(out)
    return out


def test_train_writes_a_readable_model(dsads_dir, tmp_path, activity_cli):
    out = tmp_path / "model.json"
    r = activity_cli("train", "--dataset", "dsads", "--data-dir", str(dsads_dir), "--subjects", "1",
                        "--subjects", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["rate_hz"] == 25.0 and d["trained_on"] == {"dataset": "dsads", "subjects": ["1", "2"]}
    assert set(d["activities"]) == {"sit", "stand", "lie", "walk"}
    for spec in d["activities"].values():
        assert set(spec["refinement_s"]) == {"l1", "l2", "l3"}
        assert all(t["unit"] in ("1", "m/s^2") for t in spec["thresholds"].values())
    ActivityModel.load(out)


def test_test_scores_held_out_subject_and_warns_on_training_subjects(model_path, dsads_dir, tmp_path, activity_cli):
    _run = activity_cli
    js = tmp_path / "s.json"
    r = _run("test", "--model", str(model_path), "--dataset", "dsads", "--data-dir", str(dsads_dir),
             "--subjects", "3", "--json", str(js))
    assert r.returncode == 0, r.stderr
    d = json.loads(js.read_text())
    assert set(d) >= {"f1_weighted", "f1_weighted_with_null", "per_class", "confusion", "n_samples", "subjects"}
    assert d["subjects"] == ["3"] and d["f1_weighted"] > 0.9  # the synthetic postures are separable
    r = _run("test", "--model", str(model_path), "--dataset", "dsads", "--data-dir", str(dsads_dir))
    assert r.returncode == 0 and "training data" in r.stderr


def test_classify_a_recording_and_bad_inputs(model_path, dsads_dir, tmp_path, activity_cli):
    _run = activity_cli
    rec = load_dsads(dsads_dir, [3])[0]
    walk = rec.labels == "walk"
    seg = tmp_path / "walk.npz"
    chans = {f"{n}.acc": Channel(a[walk], "m/s^2", frame="sensor", kind="acc") for n, a in rec.acc.items()}
    SensorStream.regular(50.0, chans).save(seg)  # declared at 50 Hz: resampled to the model's 25 Hz
    out = tmp_path / "labels.csv"
    r = _run("classify", "--model", str(model_path), str(seg), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "resampled from 50.0 Hz" in r.stderr
    rows = out.read_text().splitlines()
    assert rows[0] == "time_s,label" and abs(len(rows) - 1 - walk.sum() / 2) <= 1
    assert sum(row.endswith(",walk") for row in rows[1:]) > 0.9 * (len(rows) - 1)
    r = _run("classify", "--model", str(model_path), str(seg), "--out", str(out), "--nodes", "torso=back")
    assert r.returncode != 0 and "torso" in r.stderr and "--nodes" in r.stderr


def test_evaluate_within(dsads_dir, tmp_path, activity_cli):
    _run = activity_cli
    js = tmp_path / "e.json"
    r = _run("evaluate", "--dataset", "dsads", "--data-dir", str(dsads_dir), "--protocol", "within", "--subjects", "1",
             "--subjects", "2",
             "--algorithms", "threshold", "--algorithms", "lda", "--json", str(js))
    assert r.returncode == 0, r.stderr
    d = json.loads(js.read_text())
    assert len(d["configurations"]) == 31 and set(d["scores"]) == {"threshold", "lda"}
