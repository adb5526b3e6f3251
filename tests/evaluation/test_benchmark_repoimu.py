"""The RepoIMU part of the benchmark: skipped with a message without the reader, run with a stand-in reader."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from inertia.core import rotations
from inertia.core.stream import Channel, SensorStream
from inertia.evaluation.orientation import _repoimu


def test_skips_with_a_message_without_the_reader(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "inertia.io.repoimu", None)  # import fails
    out = _repoimu(tmp_path, lambda m: None)
    assert out["status"] == "skipped" and "io-binary" in out["reason"]


def test_runs_inclination_only_with_a_reader(tmp_path, monkeypatch):
    n, rate = 3000, 100.0
    t = np.arange(n) / rate
    tm = np.clip(t - 2.0, 0.0, None)  # at rest for the first 2 s (the reference is levelled there)
    q = rotations.from_rotvec(np.stack([0.6 * np.sin(1.5 * tm), 0.5 * np.sin(0.9 * tm), 0.8 * tm / tm[-1]], axis=1))
    gyr = rotations.angular_velocity(q, t)
    acc = rotations.rotate_inverse(q, [0, 0, 9.81])
    # Vicon world: another heading and tilted by 1.5 deg; markers rotated 3 deg about x from the IMU axes
    world = rotations.multiply(rotations.from_axis_angle([0, 1, 0], np.deg2rad(1.5)),
                               rotations.from_axis_angle([0, 0, 1], 1.0))
    x = rotations.from_axis_angle([1, 0, 0], np.deg2rad(3.0))
    ref = rotations.multiply(rotations.multiply(world, q), x)
    ref[1000:1010] = np.nan

    def read_repoimu(path):
        return SensorStream.regular(rate, {
            "imu.gyr": Channel(gyr, "rad/s", kind="gyr"), "imu.acc": Channel(acc, "m/s^2", kind="acc"),
            "imu.mag": Channel(np.ones((n, 3)), "a.u.", kind="mag"),
            "opt.quat": Channel(ref, frame="world", kind="quat")})

    mod = types.ModuleType("inertia.io.repoimu")
    mod.read_repoimu = read_repoimu
    monkeypatch.setitem(sys.modules, "inertia.io.repoimu", mod)
    (tmp_path / "TStick").mkdir()
    (tmp_path / "TStick" / "TStick_Test02_Trial1.csv").write_text("x")
    out = _repoimu(tmp_path, lambda m: None)
    assert out["status"] == "ok" and "inclination" in out["rule"]
    assert out["marker_to_imu"]["angle_deg"] == pytest.approx(3.0, abs=0.1)
    info = out["trials"]["TStick_Test02_Trial1"]
    assert info["alignment"]["world_tilt_deg"] == pytest.approx(1.5, abs=0.05)
    m = out["methods"]
    row = m["vqf_offline_6d"]["trials"]["TStick_Test02_Trial1"]
    assert row["reference_nan"] == 10
    assert row["inclination_rmse_deg"] < 0.3 < 1.0 < row["inclination_rmse_raw_reference_deg"]
    assert m["madgwick_6d"]["trials"]["TStick_Test02_Trial1"]["inclination_rmse_deg"] < 1.0
    assert m["vqf_offline_9d"]["trials"]["TStick_Test02_Trial1"]["total_rmse_deg"] is not None
    assert m["accel_inclination"]["trials"]["TStick_Test02_Trial1"]["total_rmse_deg"] is None
