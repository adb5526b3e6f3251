"""``inertia legagility simulate`` then ``analyze`` on its files, as a clinician would run them."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from inertia.cli.legagility import HELP, app
from inertia.cli.main import GROUPS


def test_group_is_registered_with_its_help():
    assert ("legagility", "legagility", HELP) in GROUPS


def test_simulate_then_analyze(tmp_path):
    run = CliRunner()
    r = run.invoke(app, ["simulate", "--preset", "pd-updrs1", "--seed", "2", "--out", str(tmp_path / "s")])
    assert r.exit_code == 0, r.output
    s = tmp_path / "s"
    r = run.invoke(app, ["analyze", "--left", str(s / "left.csv"), "--right", str(s / "right.csv"),
                         "--json", str(tmp_path / "out.json"), "--report", str(tmp_path / "r.html")])
    assert r.exit_code == 0, r.output
    out = json.loads((tmp_path / "out.json").read_text())
    truth = json.loads((s / "truth.json").read_text())
    assert set(out) == set(truth)
    assert len(out["left"]["repetitions"]) == len(truth["left"]["repetitions"]) == 10
    assert set(out["left"]["repetitions"][0]) == set(truth["left"]["repetitions"][0])
    assert out["left"]["updrs"]["score"] == truth["left"]["updrs"]["score"] == 1
    assert "Omega" in out["right_left_difference_pct"]
    assert (tmp_path / "r.html").stat().st_size > 10_000


def test_analyze_one_leg_reports_the_missing_one(tmp_path):
    run = CliRunner()
    assert run.invoke(app, ["simulate", "--preset", "healthy", "--out", str(tmp_path)]).exit_code == 0
    r = run.invoke(app, ["analyze", "--right", str(tmp_path / "right.csv"), "--json", str(tmp_path / "o.json")])
    assert r.exit_code == 0 and "left leg is missing" in r.output
    assert json.loads((tmp_path / "o.json").read_text())["left"] is None


def test_manual_labels_override_the_detection(tmp_path):
    run = CliRunner()
    assert run.invoke(app, ["simulate", "--preset", "healthy", "--seed", "4", "--out", str(tmp_path)]).exit_code == 0
    truth = json.loads((tmp_path / "truth.json").read_text())
    labels = [[r["t_S"], r["t_P"], r["t_E"]] for r in truth["left"]["repetitions"][:8]]
    (tmp_path / "labels.json").write_text(json.dumps(labels))
    left = str(tmp_path / "left.csv")
    r = run.invoke(app, ["analyze", "--left", left, "--left-labels", str(tmp_path / "labels.json"),
                         "--json", str(tmp_path / "o.json")])
    assert r.exit_code == 0, r.output
    out = json.loads((tmp_path / "o.json").read_text())["left"]
    assert [x["t_S"] for x in out["repetitions"]] == [x[0] for x in labels]
    assert any("manual labels" in i for i in out["issues"]) and any("8 repetitions" in i for i in out["issues"])
    (tmp_path / "bad.json").write_text("{")
    bad = run.invoke(app, ["analyze", "--left", left, "--left-labels", str(tmp_path / "bad.json")])
    assert bad.exit_code != 0
