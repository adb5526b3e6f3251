"""The learned peer (issue 21, item 3) on small synthetic databases: it fits and lowers its loss, predicts unit
quaternions of the right shape, is deterministic under a seed, round-trips through its file, refuses features of
the wrong width, and the CLI's train-peer / experiment peer run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.core import rotations as rot
from inertia.core.errors import FileFormatError, ValidationError
from inertia.reconstruct.evaluate import score_frames
from inertia.reconstruct.learned import PeerNetwork, PeerReconstructor, input_names, peer_inputs, six_d_to_matrix
from tests.cli._helpers import run_main

torch = pytest.importorskip("torch", reason="the learned peer needs PyTorch (the 'learned' extra, Python 3.11)")

from inertia.reconstruct.learned import train_peer  # noqa: E402
from inertia.reconstruct.learned_study import peer_study  # noqa: E402

SMALL = {"width": 32, "depth": 2, "max_epochs": 30, "patience": 30, "batch_size": 32, "learning_rate": 3e-3}


@pytest.fixture(scope="module")
def peer(db):
    return train_peer(db, network=PeerNetwork(**SMALL, seed=3))


def test_inputs_are_named_and_heading_free(db):
    f = db.features(np.arange(10))
    x = peer_inputs(f)
    assert x.shape == (10, len(input_names())) == (10, 4 * 6 + 3 + 10 + 4)
    yaw = rot.from_axis_angle([0.0, 0.0, 1.0], 1.1)
    turned = type(f)(f.sensors, rot.multiply(yaw, f.orientations), f.ranges, f.heights)
    np.testing.assert_allclose(peer_inputs(turned), x, atol=1e-9)  # a turn of the whole body changes nothing
    assert peer_inputs(f, "ro").shape == (10, 27)


def test_six_d_round_trip_numpy_and_torch():
    q = rot.normalize(np.random.default_rng(0).normal(size=(20, 4)))
    m = rot.to_matrix(q)
    six = m[..., :, :2].transpose(0, 2, 1).reshape(20, 6)
    np.testing.assert_allclose(six_d_to_matrix(six), m, atol=1e-12)
    np.testing.assert_allclose(six_d_to_matrix(torch.as_tensor(six)).numpy(), m, atol=1e-12)


def test_fit_lowers_the_loss_and_beats_the_mean_pose(db, peer):
    h = peer.network.history_
    assert h[-1]["train_loss"] < 0.5 * h[0]["train_loss"]
    assert peer.network.n_val_ > 0 and peer.network.n_train_ + peer.network.n_val_ == db.n_rows
    rows = np.arange(db.n_rows)
    q = peer.reconstruct(db.features(rows))
    fit = score_frames(db, rows, q, list(peer.layout.sensor_segments))["orientation_error"].mean()
    # the same composition with every predicted segment at one mean shape (a constant pose)
    mean_shape = rot.normalize(np.mean(rot.canonical(db.shapes), axis=0))
    const = db.global_orientations(rows)
    const[:, db.others] = rot.apply_reference(db.absolute[rows][:, None, :], mean_shape[None])
    const[:, list(peer.layout.sensor_segments)] = db.features(rows).orientations
    base = score_frames(db, rows, const, list(peer.layout.sensor_segments))["orientation_error"].mean()
    assert fit < 0.8 * base


def test_predicts_unit_quaternions_of_the_right_shape(db, peer):
    f = db.features(np.arange(7))
    shape = peer.network.predict(peer_inputs(f))
    assert shape.shape == (7, len(peer.layout.predicted), 4)
    np.testing.assert_allclose(np.linalg.norm(shape, axis=-1), 1.0, atol=1e-9)
    q = peer.reconstruct(f)
    assert q.shape == (7, db.skeleton.n_segments, 4)
    np.testing.assert_allclose(q[:, list(peer.layout.sensor_segments)], f.orientations)  # measured segments kept
    np.testing.assert_allclose(q[:, db.reference], f.reference)


def test_deterministic_under_a_seed(db):
    small = {**SMALL, "max_epochs": 3}
    a = train_peer(db, network=PeerNetwork(**small, seed=5)).reconstruct(db.features(np.arange(5)))
    b = train_peer(db, network=PeerNetwork(**small, seed=5)).reconstruct(db.features(np.arange(5)))
    c = train_peer(db, network=PeerNetwork(**small, seed=6)).reconstruct(db.features(np.arange(5)))
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4


def test_save_load_round_trip(db, peer, tmp_path):
    path = peer.save(tmp_path / "peer.pt")
    back = PeerReconstructor.load(path)
    f = db.features(np.arange(12))
    np.testing.assert_array_equal(back.reconstruct(f), peer.reconstruct(f))
    assert back.network.get_params() == peer.network.get_params() and back.sensors == peer.sensors
    (tmp_path / "bad.pt").write_bytes(b"not a model")
    with pytest.raises(FileFormatError, match="bad.pt"):
        PeerReconstructor.load(tmp_path / "bad.pt")
    torch.save({"format": "something else"}, tmp_path / "other.pt")
    with pytest.raises(FileFormatError, match="format"):
        PeerReconstructor.load(tmp_path / "other.pt")


def test_wrong_width_and_bad_params_are_refused(db, peer):
    x = peer_inputs(db.features(np.arange(4)))
    with pytest.raises(ValidationError, match=r"\(n, 41\)"):
        peer.network.predict(x[:, :-4])
    with pytest.raises(ValidationError, match="not fitted"):
        PeerNetwork().predict(x)
    with pytest.raises(ValidationError, match="width"):
        PeerNetwork(width=0).fit(x, np.tile(rot.identity((1, 3)), (4, 1, 1)), groups=[0, 0, 1, 1])
    with pytest.raises(ValidationError, match="y must be"):
        PeerNetwork().fit(x, np.zeros((4, 3)))


def test_study_scores_both_methods_on_the_same_folds(db):
    res = peer_study(db, {"ideal": None}, network=PeerNetwork(**{**SMALL, "max_epochs": 2}), k=3,
                     grid=({"width": 8, "depth": 1}, {"width": 16, "depth": 1}), select_epochs=1, latency_frames=2,
                     families=["walking", "running"])
    r = res["inputs"]["ideal"]
    assert [f["family"] for f in r["peer"]["folds"]] == [f["family"] for f in r["nearest_neighbour"]["folds"]]
    for a, b in zip(r["peer"]["folds"], r["nearest_neighbour"]["folds"], strict=True):
        assert a["evaluation"]["frames"] == b["evaluation"]["frames"] and a["train_rows"] == b["train_rows"]
    for f in r["folds"]:
        assert f["selection"][0]["inner_family"] != f["family"] and f["chosen"] in res["grid"]
        assert f["train_s"] > 0 and f["latency"]["peer"]["frames"] == 2


def test_cli_train_peer_and_experiment_peer(db, tmp_path, capsys):
    db_path = db.save(tmp_path / "db.npz")
    code, out, err = run_main(capsys, "reconstruct", "train-peer", "--db", str(db_path), "--out",
                              str(tmp_path / "m.pt"), "--epochs", "2", "--width", "16", "--depth", "1")
    assert code == 0, err
    assert "2 epochs" in out and PeerReconstructor.load(tmp_path / "m.pt").network.width == 16
    code, out, err = run_main(capsys, "reconstruct", "experiment", "peer", "--db", str(db_path), "--json",
                              str(tmp_path / "p.json"), "--epochs", "1", "--no-select", "--k", "3",
                              "--family", "walking", "--query-every", "2")
    assert code == 0, err
    data = json.loads((tmp_path / "p.json").read_text())
    assert set(data["inputs"]["ideal"]) == {"peer", "nearest_neighbour", "folds"}
    assert "nearest_neighbour" in out
    code, out, err = run_main(capsys, "reconstruct", "train-peer", "--db", str(db_path), "--out",
                              str(tmp_path / "m2.pt"), "--inputs", "both")
    assert code != 0 and "--inputs" in err
