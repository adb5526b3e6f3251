"""The acti-motus peer: axis mapping (always), its labels and the DSADS comparison (with the actimotus extra)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from tests.conftest import dataset_dir
from typer.testing import CliRunner

from inertia.activity.peers import acti_motus
from inertia.activity.peers.acti_motus import ACTI_MOTUS_CLASSES, classify_acti_motus, thigh_axes, trunk_axes
from inertia.core.errors import InertiaWarning, ValidationError

G = 9.80665
RATE = 25.0
needs_actimotus = pytest.mark.skipif(not acti_motus.available(),
                                     reason="acti-motus not installed (pip install 'inertia[actimotus]')")


def _rotation(rng: np.random.Generator) -> np.ndarray:
    """A random signed permutation with determinant +1 (a sensor mounted along other axes)."""
    while True:
        r = np.eye(3)[rng.permutation(3)] * rng.choice([-1.0, 1.0], 3)[:, None]
        if np.linalg.det(r) > 0:
            return r


def test_axes_recover_the_mounting():
    rng = np.random.default_rng(1)
    for _ in range(6):
        r = _rotation(rng)  # rows: acti-motus axes in the sensor frame
        # in acti-motus's frame: standing x = +1 g; sitting the thigh's z (into the body) reads -1 g
        stand = (np.array([1.0, 0.05, 0.1]) * G) @ r + 0.1 * rng.standard_normal((50, 3))
        sit = (np.array([0.2, 0.1, -1.0]) * G) @ r + 0.1 * rng.standard_normal((50, 3))
        np.testing.assert_array_equal(thigh_axes(stand, sit), r)
        lie = (np.array([[0.1, 0.3, 1.0]]) * G) @ r
        np.testing.assert_array_equal(trunk_axes(stand, lie), r)
    with pytest.raises(ValidationError, match="finite"):
        thigh_axes(np.full((4, 3), np.nan), np.ones((4, 3)))


def test_class_mapping_is_stated():
    assert set(ACTI_MOTUS_CLASSES.values()) == {"walk", "stand", "sit", "lie"}
    assert "bicycle" not in ACTI_MOTUS_CLASSES and ACTI_MOTUS_CLASSES["shuffle"] == "stand"


def test_refuses_without_the_extra(monkeypatch):
    monkeypatch.setattr(acti_motus, "available", lambda: False)
    with pytest.raises(ValidationError, match="actimotus"):
        classify_acti_motus(np.ones((500, 3)), RATE, thigh_rotation=np.eye(3))


def _walk_sit_stand(rng: np.random.Generator, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    parts = []
    for kind in ("stand", "walk", "sit", "walk", "stand"):
        t = np.arange(int(60 * RATE)) / RATE
        up = np.array([0, 0, -1.0]) if kind == "sit" else np.array([1.0, 0, 0])
        mv = np.sin(2 * np.pi * t) if kind == "walk" else 0 * t
        a = G * up + (0.5 * G * mv)[:, None] * np.array([1, 0.2, 0.5]) + 0.02 * G * rng.standard_normal((t.size, 3))
        parts.append((kind, a @ r))  # into the sensor's frame
    return np.concatenate([p for _, p in parts]), np.concatenate([[k] * len(p) for k, p in parts])


@needs_actimotus
def test_acti_motus_labels_a_mounted_thigh():
    rng = np.random.default_rng(2)
    r = _rotation(rng)
    acc, truth = _walk_sit_stand(rng, r)
    out = classify_acti_motus(acc, RATE, thigh_rotation=r)
    assert out.labels.shape == truth.shape
    assert (out.labels == truth).mean() > 0.95
    assert {"sit", "stand"} <= set(out.epochs)
    wrong = classify_acti_motus(acc, RATE, thigh_rotation=np.diag([-1.0, 1.0, -1.0]) @ r)  # upside down
    assert (wrong.labels == truth).mean() < 0.6
    with pytest.raises(ValidationError, match="rotation"):
        classify_acti_motus(acc, RATE, thigh_rotation=2 * np.eye(3))
    with pytest.raises(ValidationError, match="10 s"):
        classify_acti_motus(acc[:100], RATE, thigh_rotation=r)


@needs_actimotus
def test_cli_peer_on_the_synthetic_dsads(dsads_dir, tmp_path):
    from inertia.cli.main import app

    out = tmp_path / "peer.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        r = CliRunner().invoke(app, ["activity", "evaluate", "--dataset", "dsads", "--data-dir", str(dsads_dir),
                                     "--peer", "acti-motus", "--algorithms", "ncc", "--json", str(out)])
    assert r.exit_code == 0, r.output
    assert "acti_motus" in r.output and "ncc@right_leg" in r.output
    data = json.loads(out.read_text())
    assert set(data["scores"]["acti_motus"]) == {"1", "2", "3"} and set(data["scores"]["ncc"]) == {"1", "2", "3"}
    assert all(0.0 <= v <= 1.0 for v in data["scores"]["acti_motus"].values())

def test_cli_peer_refuses_other_datasets(capsys):
    from inertia.cli import main as cli_main

    with pytest.raises(SystemExit) as info:
        cli_main.main(["activity", "evaluate", "--dataset", "hapt", "--peer", "acti-motus"])
    assert info.value.code != 0 and "dsads" in capsys.readouterr().err


@needs_actimotus
@pytest.mark.realdata
@pytest.mark.slow
def test_acti_motus_on_real_dsads():
    from inertia.activity.protocols.peer import run_acti_motus_dsads

    res = run_acti_motus_dsads(dataset_dir("dsads"), algorithms=("ncc",))
    assert set(res.scores["acti_motus"]) == {"1", "2", "3", "4"}
    # measured 0.995-0.999 per fold (docs/activity.md); a wrong axis mapping falls far below
    assert min(res.scores["acti_motus"].values()) > 0.95, res.scores["acti_motus"]
