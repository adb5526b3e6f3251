"""``inertia posture``: simulate -> train -> run -> evaluate on a tiny preset (the thesis preset is the same code)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.core.stream import SensorStream
from inertia.posture.online import OnlineEstimator, run_recording, train_model
from inertia.posture.simulate import simulate_user

from .test_simulate import SMALL


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("sessions")
    for u in range(2):
        tr, on = simulate_user(SMALL, u, 3)
        tr.save(d / f"{SMALL.users[u].name}_training.npz")
        on.save(d / f"{SMALL.users[u].name}_online.npz")
    return d


def test_train_run_packet_by_packet_matches_the_batch_evaluation(folder):
    pairs = [(SensorStream.load(folder / f"U{u}_training.npz"), SensorStream.load(folder / f"U{u}_online.npz"))
             for u in (1, 2)]
    model = train_model(pairs)
    out = run_recording(model, pairs[0][1])
    est = out["T1.est_pos"]
    assert est.shape == (len(pairs[0][1].time), 3) and np.isfinite(est).all()
    err = np.linalg.norm(est - pairs[0][1]["T1.pos"], axis=1)
    assert np.median(err) < 0.1
    with pytest.raises(Exception, match="no radio map"):
        OnlineEstimator(model, "nobody")


def test_the_cli_chain_train_run_evaluate(folder, tmp_path, capsys):
    from tests.cli._helpers import run_main

    code, _, err = run_main(capsys, "posture", "train", "--data", str(folder), "--out", str(tmp_path / "m.json"))
    assert code == 0, err
    code, _, err = run_main(capsys, "posture", "run", "--model", str(tmp_path / "m.json"), "--input",
                              str(folder / "U1_online.npz"), "--out", str(tmp_path / "est.npz"))
    assert code == 0, err
    assert SensorStream.load(tmp_path / "est.npz")["T2.est_pos"].shape[1] == 3
    code, _, err = run_main(capsys, "posture", "evaluate", "--data", str(folder), "--json", str(tmp_path / "e.json"),
                              "--no-thesis")
    assert code == 0, err
    rep = json.loads((tmp_path / "e.json").read_text())
    for k in ("radio_only", "accelerometer_only", "hybrid", "fusion", "per_movement", "per_target", "static",
              "dynamic", "params"):
        assert k in rep
    for k in ("radio_only", "hybrid"):
        assert {"average_pe_cm", "deterministic", "probabilistic"} <= set(rep[k])
    fus = rep["fusion"]
    assert fus["chosen_variant"] in ("filter", "smoother") and fus["average_pe_cm"] == fus[fus["chosen_variant"]][
        "average_pe_cm"]
    assert fus["filter"]["online"] and not fus["smoother"]["online"]
    assert all(len(fus[v]["params"]) == 2 for v in ("filter", "smoother"))  # one choice per fold
    code, _, err = run_main(capsys, "posture", "train", "--data", str(tmp_path), "--out", str(tmp_path / "x.json"))
    assert code != 0 and "no <user>_training.npz" in err
