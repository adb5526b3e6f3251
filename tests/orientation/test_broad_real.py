"""Real BROAD data (skipped without the data home): package reproduction, published Madgwick, benchmark, CLI."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from inertia.evaluation.orientation import BenchmarkResult, run_benchmark
from inertia.io.broad import read_broad_trial
from inertia.orientation import broad_errors, estimate_orientation
from tests.conftest import dataset_dir

pytestmark = pytest.mark.realdata

T01 = "01_undisturbed_slow_rotation_A"
T32 = "32_disturbed_attached_magnet_1cm"


def _trial(name):
    return read_broad_trial(dataset_dir("broad") / "data_mat" / f"{name}.mat")


def _published(name):
    d = json.loads((dataset_dir("broad") / "results_madgwick_average_rmse.json").read_text())
    return d["trials"][name]["tagp_parameters"]


def test_vqf_default_is_the_package():
    from vqf import VQF, offlineVQF

    s = _trial(T01)
    g, a, m = (np.ascontiguousarray(s[c]) for c in ("imu.gyr", "imu.acc", "imu.mag"))
    ours = estimate_orientation(s, "vqf", sensor="imu")["imu.quat"]
    assert np.array_equal(ours, VQF(1 / s.rate).updateBatch(g, a, m)["quat9D"])
    off = estimate_orientation(s, "vqf", sensor="imu", offline=True)["imu.quat"]
    assert np.array_equal(off, offlineVQF(g, a, m, 1 / s.rate)["quat9D"])
    e = broad_errors(ours, s["opt.quat"], s["trial.movement"])
    assert e.total_rmse_deg == pytest.approx(1.9858, abs=1e-3)
    assert e.reference_nan > 0 and e.samples_used + e.reference_nan == e.movement_samples


@pytest.mark.parametrize("name", [T01, T32])
def test_madgwick_original_c_reproduces_broad_published_trial(name):
    s = _trial(name)
    q = estimate_orientation(s, "madgwick", sensor="imu", beta=0.12, variant="original_c")["imu.quat"]
    e = broad_errors(q, s["opt.quat"], s["trial.movement"])
    pub = _published(name)
    assert e.total_rmse_deg == pytest.approx(pub["total_rmse_deg"], abs=0.01)
    assert e.heading_rmse_deg == pytest.approx(pub["heading_rmse_deg"], abs=0.01)
    assert e.inclination_rmse_deg == pytest.approx(pub["inclination_rmse_deg"], abs=0.01)
    qf = estimate_orientation(s, "madgwick", sensor="imu", beta=0.12, variant="fixed")["imu.quat"]
    ef = broad_errors(qf, s["opt.quat"], s["trial.movement"])
    assert abs(ef.total_rmse_deg - pub["total_rmse_deg"]) > 0.1  # the fixed variant is a different filter


def test_benchmark_on_two_trials_roundtrips(tmp_path):
    d = dataset_dir("broad")
    res = run_benchmark(d, trials=[T01, "24_disturbed_tapping_A"], quick=True)
    assert set(res.trials.values()) == {"undisturbed", "disturbed"}
    m = res.methods["vqf_online_9d"]
    assert m.means["all"]["total_rmse_deg"] == pytest.approx(
        np.mean([m.trials[t].total_rmse_deg for t in m.trials]))
    assert m.means["undisturbed"]["total_rmse_deg"] == pytest.approx(m.trials[T01].total_rmse_deg)
    assert res.methods["vqf_online_6d"].trials[T01].total_rmse_deg is None
    assert res.methods["madgwick_beta0.12"].trials[T01].total_rmse_deg == pytest.approx(
        _published(T01)["total_rmse_deg"], abs=0.01)
    for mres in res.methods.values():
        assert mres.throughput_samples_per_s is None or mres.throughput_samples_per_s > 0
    back = BenchmarkResult.from_json(res.to_json())
    assert back.methods["madgwick"].trials[T01] == res.methods["madgwick"].trials[T01]
    assert res.repoimu["status"] == "not requested"


def test_cli_estimate_and_benchmark(tmp_path):
    from typer.testing import CliRunner

    from inertia.cli.main import app
    from inertia.core.stream import SensorStream

    f = dataset_dir("broad") / "data_mat" / f"{T01}.mat"
    out = tmp_path / "q.npz"
    r = CliRunner().invoke(app, ["orientation", "estimate", str(f), "--method", "vqf", "--out", str(out)])
    assert r.exit_code == 0, r.output
    s = SensorStream.load(out)
    assert s.channel("imu.quat").frame == "ENU" and s.n == 56940
    js = tmp_path / "b.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = CliRunner().invoke(app, ["orientation", "benchmark", "--broad", str(dataset_dir("broad")), "--quick",
                                     "--trial", "24_disturbed_tapping_A", "--json", str(js),
                                     "--repoimu", str(tmp_path)])
    assert r.exit_code == 0, r.output
    d = json.loads(js.read_text())
    t = d["methods"]["madgwick"]["trials"]["24_disturbed_tapping_A"]
    assert {"total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"} <= set(t)
    assert set(d["methods"]["madgwick"]["means"]) == {"all", "undisturbed", "disturbed"}
    assert d["repoimu"]["status"] in ("skipped", "ok")
