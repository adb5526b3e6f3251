"""Realistic sensor features (issue 21, item 1) on small synthetic motions: seeded and reproducible, zero noise
gives the ideal features back, NLOS bias only where the body blocks the path, the recording round-trips through
``run``, and the CLI's synth-inputs / evaluate --inputs virtual."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct import build_database
from inertia.reconstruct.evaluate import evaluate_rows
from inertia.reconstruct.realistic import (
    RealisticFeatures,
    RealisticModel,
    feature_table,
    mix_features,
    synthesize_features,
    table_source,
)
from inertia.reconstruct.recording import read_recording, write_recording
from inertia.sensors import UwbModel
from inertia.sensors.baro_drift import BaroModel
from inertia.sensors.blocking import BODY_CAPSULES, Capsule, blocked_path, body_blocked_ranges
from tests.cli._helpers import run_main
from tests.reconstruct.conftest import varied_motion


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(rot.angle_between(a, b))


def smooth_motion(seed: int, n_frames: int = 60, cadence_hz: float = 0.9, task: str = "walk"):
    """An example walk with seeded fixed joint offsets and a slowly turning pelvis (no per-frame noise: the
    conftest's jittered motions accelerate at > 100 m/s², which no accelerometer would read)."""
    from dataclasses import replace

    from inertia.body import example_motion, forward_kinematics, local_to_global

    rng = np.random.default_rng(seed)
    m = example_motion(n_frames, cadence_hz=cadence_hz)
    local = rot.multiply(m.local_rotations(), rot.from_rotvec(rng.normal(0, 0.15, (1, m.n_segments, 3))))
    yaw = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), rng.uniform(-np.pi, np.pi) + 0.01 * np.arange(n_frames))
    local[:, 0] = rot.multiply(yaw, local[:, 0])
    glob = local_to_global(m.skeleton, local)
    return replace(m, orientations=glob, positions=forward_kinematics(m.skeleton, glob, m.positions[:, 0]),
                   labels={"task": task, "style": f"s{seed}", "take": seed, "dataset": "synthetic"})


@pytest.fixture(scope="module")
def motion():
    return smooth_motion(3)


@pytest.fixture(scope="module")
def real(motion):
    return synthesize_features(motion, RealisticModel(), seed=7)


def test_seeded_and_reproducible(motion, real):
    again = synthesize_features(motion, RealisticModel(), seed=7)
    for a, b in ((real.features.orientations, again.features.orientations), (real.features.ranges,
                                                                             again.features.ranges),
                 (real.features.heights, again.features.heights)):
        np.testing.assert_array_equal(a, b)
    other = synthesize_features(motion, RealisticModel(), seed=8)
    assert not np.allclose(other.features.ranges, real.features.ranges)
    assert not np.allclose(other.features.heights, real.features.heights)
    assert real.features.n_frames == motion.n_frames and real.features.sensors == real.ideal.sensors


def test_errors_have_the_stated_size(real):
    f, i = real.features, real.ideal
    e = _angles_deg(f.orientations, i.orientations)
    assert 0.05 < e.mean() < 10.0
    assert 0.01 < np.abs(f.heights - i.heights).mean() < 0.2  # 0.5 Pa ~ 4 cm per sensor
    assert np.all(f.ranges - i.ranges > -0.3)  # noise 5 cm, NLOS bias only positive


def test_zero_noise_gives_the_ideal_features(motion):
    res = synthesize_features(motion, RealisticModel.ideal(), seed=1)
    f, i = res.features, res.ideal
    np.testing.assert_allclose(f.ranges, i.ranges, atol=1e-12)  # ideal UWB: the true distances
    np.testing.assert_allclose(f.heights, i.heights, atol=1e-6)  # ISA round trip
    e = _angles_deg(f.orientations, i.orientations)
    # the orientation filter's own error on ideal signals (VQF offline, 120 Hz from 30 Hz mocap)
    assert e.mean() < 2.0 and e.max() < 8.0, (e.mean(), e.max())


def test_six_d_aligns_each_sensor(motion):
    res = synthesize_features(motion, RealisticModel.ideal(orientation="6d"), seed=1)
    e = _angles_deg(res.features.orientations, res.ideal.orientations)
    assert e.mean() < 2.0
    nine = synthesize_features(motion, RealisticModel.ideal(), seed=1)
    assert len(set(nine.heading_offset_deg.values())) == 1  # 9D: one world offset for all sensors
    assert len(set(res.heading_offset_deg.values())) == len(res.features.sensors)


def test_warmup_off_uses_the_motion_start(motion):
    res = synthesize_features(motion, RealisticModel.ideal(warmup_s=0.0), seed=1)
    np.testing.assert_allclose(res.features.heights, res.ideal.heights, atol=1e-6)
    assert res.features.n_frames == motion.n_frames


def test_barometer_offset_is_calibrated_out_and_drift_stays(motion):
    only_offset = RealisticModel.ideal(baro=BaroModel(noise_pa=0.0, offset_std_pa=8.0, drift_pa_sqrt_s=0.0))
    res = synthesize_features(motion, only_offset, seed=2)
    np.testing.assert_allclose(res.features.heights, res.ideal.heights, atol=1e-5)
    drift = RealisticModel.ideal(baro=BaroModel(noise_pa=0.0, offset_std_pa=0.0, drift_pa_sqrt_s=2.0))
    d = synthesize_features(motion, drift, seed=2)
    err = np.abs(d.features.heights - d.ideal.heights)
    assert err[-10:].mean() > err[:3].mean()


def test_blocked_path_geometry():
    a = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.5, 0.0]])
    b = np.array([[1.0, 0.0, 0.0], [1.0, 0.5, 0.0]])
    axis0 = np.array([[[0.0, 0.0, -1.0]]] * 2)
    axis1 = np.array([[[0.0, 0.0, 1.0]]] * 2)
    # a vertical capsule of radius 0.1 m at the origin: the first path crosses it, the second passes 0.5 m away
    np.testing.assert_array_equal(blocked_path(a, b, axis0, axis1, [0.1]), [True, False])
    # the capsule near an end point is inside the end margin
    np.testing.assert_array_equal(blocked_path(a, b, axis0 - [1.0, 0, 0], axis1 - [1.0, 0, 0], [0.1]),
                                  [False, False])
    with pytest.raises(ValidationError):
        blocked_path(a, b[:1], axis0, axis1, [0.1])
    with pytest.raises(ValidationError):
        Capsule("x", "a", "b", 0.0)


def test_nlos_bias_only_where_blocked():
    d = np.linspace(0.5, 1.5, 200)
    blocked = np.arange(200) % 3 == 0
    r = body_blocked_ranges(d, blocked, UwbModel(noise_std=0.0, nlos_bias_mean=0.2), rng=4)
    np.testing.assert_array_equal(r[~blocked], d[~blocked])
    assert np.all(r[blocked] > d[blocked]) and 0.1 < (r - d)[blocked].mean() < 0.3


def test_nlos_in_the_synthesis_follows_the_geometry(motion):
    model = RealisticModel.ideal(uwb=UwbModel(noise_std=0.0, nlos_bias_mean=0.2), nlos=True)
    res = synthesize_features(motion, model, seed=3)
    extra = res.features.ranges - res.ideal.ranges
    frac = np.array(list(res.nlos_fraction.values()))
    assert frac.max() > 0  # some pair is blocked sometimes (the arms swing by the trunk)
    blocked = extra > 1e-12
    np.testing.assert_allclose(blocked.mean(axis=0), frac, atol=1e-12)
    assert np.all(extra[~blocked] == 0.0)
    assert {c.segment for c in BODY_CAPSULES} >= {"pelvis", "chest", "thigh_left", "forearm_right"}


def test_recording_round_trips_through_run(motion, real, tmp_path, capsys):
    path = write_recording(real.features, tmp_path / "virtual.npz", rate=motion.rate)
    back, _ = read_recording(path)
    np.testing.assert_allclose(back.orientations, real.features.orientations, atol=1e-12)
    np.testing.assert_allclose(back.ranges, real.features.ranges, atol=1e-12)
    np.testing.assert_allclose(back.heights, real.features.heights, atol=1e-6)
    db = build_database([varied_motion(i, 30, 0.7 + 0.1 * i) for i in range(3)])
    db_path = db.save(tmp_path / "db.npz")
    code, out, err = run_main(capsys, "reconstruct", "run", "--db", str(db_path), "--input", str(path), "--out",
                              str(tmp_path / "out.bvh"), "--k", "3")
    assert code == 0, err
    assert (tmp_path / "out.bvh").stat().st_size > 0 and f"{motion.n_frames} frames" in out


def test_cli_synth_inputs_and_evaluate_virtual(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    for i, task in enumerate(["walk", "run", "bye"]):
        smooth_motion(i, 30, 0.7 + 0.1 * i, task).to_bvh(data / f"dataset-1_{task}_normal_{i + 1:03d}.bvh")
    db_path = tmp_path / "db.npz"
    assert run_main(capsys, "reconstruct", "build-db", str(data), "--out", str(db_path))[0] == 0
    rec = tmp_path / "walk.npz"
    code, out, err = run_main(capsys, "reconstruct", "synth-inputs", str(data / "dataset-1_walk_normal_001.bvh"),
                              "--out", str(rec), "--seed", "5", "--noise", "bmi270")
    assert code == 0, err
    feats, _stream = read_recording(rec)
    assert feats.ranges is not None and feats.heights is not None and "walk.npz" in out
    one = tmp_path / "one"
    one.mkdir()
    (one / "dataset-1_walk_normal_001.bvh").symlink_to(data / "dataset-1_walk_normal_001.bvh")
    keys = None
    for inputs in ("ideal", "virtual"):
        js = tmp_path / f"{inputs}.json"
        code, out, err = run_main(capsys, "reconstruct", "evaluate", "--db", str(db_path), "--test-dir", str(one),
                                  "--k", "2", "--json", str(js), "--inputs", inputs, "--noise", "bmi160",
                                  "--seed", "1", "--bounds-every", "0")
        assert code == 0, err
        res = json.loads(js.read_text())
        keys = set(res) if keys is None else keys
        assert set(res) == keys and res["inputs"]["inputs"] == inputs and res["frames"] == 30
    assert res["inputs"]["seed"] == 1
    code, out, err = run_main(capsys, "reconstruct", "evaluate", "--db", str(db_path), "--test-dir", str(one),
                              "--json", str(tmp_path / "x.json"), "--inputs", "virtual", "--noise", "nope")
    assert code != 0 and "nope" in (out + err)
    study = tmp_path / "study.json"
    code, out, err = run_main(capsys, "reconstruct", "experiment", "realistic", "--db", str(db_path), "--json",
                              str(study), "--k", "2", "--query-every", "3", "--headline", "--seed", "2")
    assert code == 0, err
    res = json.loads(study.read_text())
    assert [(p["inputs"], p["orientation"]) for p in res["points"]] == [("ideal", "-"), ("virtual", "9d"),
                                                                         ("virtual", "6d")]
    assert res["seed"] == 2 and {f["family"] for f in res["points"][0]["study"]["folds"]} == {
        "walking", "running", "greeting"}
    ideal, virtual = (p["study"]["average"]["position_error_cm"] for p in res["points"][:2])
    assert ideal != virtual


def test_feature_table_and_budget_source(motion):
    motions = [smooth_motion(i, 30, 0.7 + 0.1 * i, t) for i, t in enumerate(["walk", "run", "bye"])]
    db = build_database(motions)
    table, summary = feature_table(db, lambda i: motions[i], RealisticModel(), seed=4)
    again, _ = feature_table(db, lambda i: motions[i], RealisticModel(), seed=4)
    np.testing.assert_array_equal(table.ranges, again.ranges)
    assert table.n_frames == db.n_rows and set(summary["nlos_fraction"]) and summary["seed"] == 4
    err = summary["errors"]
    assert 0 < err["orientation_deg"]["pelvis"] < 10 and 0.01 < err["range_abs_m"] < 0.3
    assert all(0.01 < v < 0.2 for v in err["height_abs_m"].values())
    rows = db.rows_of([1])
    ideal = db.features(rows)
    only_rr = table_source(table, ideal_types=["ro", "rh"])(db, rows, ideal.sensors)
    np.testing.assert_array_equal(only_rr.orientations, ideal.orientations)
    np.testing.assert_array_equal(only_rr.heights, ideal.heights)
    np.testing.assert_array_equal(only_rr.ranges, table.ranges[rows])
    res, _ = evaluate_rows(db.without([1]), db, rows, k=2, bounds_every=0, source=table_source(table))
    assert np.isfinite(res.metrics["position_error_cm"])
    with pytest.raises(ValidationError):
        mix_features(ideal, only_rr, ["xx"])


def test_model_validation_and_round_trip(real):
    with pytest.raises(ValidationError):
        RealisticModel(orientation="7d")
    with pytest.raises(ValidationError):
        RealisticModel(noise="nope")
    with pytest.raises(ValidationError):
        RealisticModel(imu_upsample=0)
    m = RealisticModel(orientation="6d", baro=BaroModel(1.0, 2.0, 0.1))
    assert RealisticModel.from_json(m.to_json()) == m
    back = RealisticFeatures.from_json(real.to_json())
    np.testing.assert_array_equal(back.features.ranges, real.features.ranges)
