"""Jobs longer than a couple of seconds show a counted progress bar on stderr; stdout keeps only the results.
(``body animate``'s bar is tested in test_body_animate.py.)"""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from inertia.datasets import REGISTRY

from ._helpers import flat, run_main


def _fake_benchmark(stages: list[str]):
    """A run_benchmark that reports ``stages`` and returns an empty result (what the command prints from)."""

    def run(broad, *, repoimu_dir=None, quick=False, trials=None, progress=None):
        for m in stages:
            progress(m)
        repo = {"status": "ok", "groups": {"all": [], "unsaturated": []}, "methods": {}} if repoimu_dir else {}
        return SimpleNamespace(trials={}, repoimu=repo, wall_time_s=0.5, table=lambda: [],
                               to_json=lambda: json.dumps({"stages": stages}))

    return run


BROAD = ["vqf online 9D", "vqf online 6D", "vqf offline 9D", "vqf offline 6D", "madgwick grid: 2 trials x 2 betas",
         "accel_inclination", "throughput"]


@pytest.mark.parametrize("n_repo", [0, 1, 3])
def test_benchmark_stages_are_counted_bars(tmp_path, capsys, monkeypatch, n_repo):
    import inertia.evaluation.orientation as bench

    stages = BROAD + ((["repoimu: marker-to-IMU rotation"] + [f"repoimu trial_{i}" for i in range(n_repo)])
                      if n_repo else [])
    monkeypatch.setattr(bench, "run_benchmark", _fake_benchmark(stages))
    args = ["orientation", "benchmark", "--broad", str(tmp_path), "--json", str(tmp_path / "b.json")]
    if n_repo:
        args += ["--repoimu", str(tmp_path)]
    code, out, err = run_main(capsys, *args)
    assert code == 0, err
    err = flat(err)
    assert "BROAD ━" in err and "7/7" in err
    assert ("RepoIMU T-stick ━" in err and f"{n_repo}/{n_repo}" in err) if n_repo else "RepoIMU" not in err
    assert "7/7" not in out and "BROAD ━" not in out and "wall time 0.5 s" in out
    assert json.loads((tmp_path / "b.json").read_text()) == {"stages": stages}


def test_a_failing_benchmark_keeps_its_bar_where_it_stopped(tmp_path, capsys, monkeypatch):
    import inertia.evaluation.orientation as bench
    from inertia.core.errors import DatasetError

    def run(broad, *, progress=None, **kw):
        for m in BROAD[:3]:
            progress(m)
        raise DatasetError("trial 02 is damaged")

    monkeypatch.setattr(bench, "run_benchmark", run)
    code, out, err = run_main(capsys, "orientation", "benchmark", "--broad", str(tmp_path), "--json",
                              str(tmp_path / "b.json"))
    assert code == 1 and out == ""
    assert "BROAD: vqf offline 9D" in flat(err) and "2/7" in flat(err)
    assert err.rstrip().endswith("error: trial 02 is damaged")


@pytest.mark.parametrize("present", [[], ["broad"], ["broad", "dsads"]])
def test_verify_counts_datasets(tmp_path, capsys, present):
    for name in present:
        (tmp_path / name).mkdir()
    code, out, err = run_main(capsys, "datasets", "verify", "--home", str(tmp_path), "--no-checksums")
    n = len(REGISTRY)
    assert "verify ━" in flat(err) and f"{n}/{n}" in flat(err)
    assert f"{n}/{n}" not in out and "verify ━" not in out
    assert code == (1 if present else 0)  # an empty folder lacks its required files


def test_verify_of_one_dataset_counts_one(tmp_path, capsys):
    code, out, err = run_main(capsys, "datasets", "verify", "broad", "--home", str(tmp_path), "--json")
    assert code == 1 and json.loads(out)["requested"] == ["broad"]
    assert "1/1" in flat(err)
