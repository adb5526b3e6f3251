"""virtual_imu on a small synthetic motion (the Motion API of the SPEC, duck-typed here)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from inertia.core import rotations as R
from inertia.core.errors import ValidationError
from inertia.core.units import STANDARD_GRAVITY
from inertia.sensors.noise import MPU9250
from inertia.sensors.placement import Placement, sensor_pose
from inertia.sensors.synthesize import synthesize_segment, virtual_imu
from inertia.sensors.uwb import UwbModel


@dataclass
class FakeMotion:
    time: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray
    names: tuple[str, ...]
    rate: float = 30.0
    source: str = "synthetic"
    labels: dict = field(default_factory=lambda: {"content": "spin"})

    def segment_index(self, name: str) -> int:
        return self.names.index(name)


def _motion(duration=3.0):
    t = np.arange(0.0, duration + 1e-12, 1 / 30)
    n = t.size
    pelvis_q = R.from_axis_angle([0, 0, 1], 0.8 * t)
    arm_q = R.multiply(pelvis_q, R.from_axis_angle([1, 0, 0], 0.5 * np.sin(2 * t)))
    pos = np.zeros((n, 2, 3))
    pos[:, 0] = [0, 0, 1.0]
    pos[:, 1] = pos[:, 0] + R.rotate(pelvis_q, np.broadcast_to([0.2, 0, 0.4], (n, 3)))
    return FakeMotion(t, pos, np.stack([pelvis_q, arm_q], axis=1), ("pelvis", "upper_arm_left"))


def test_stream_layout_units_and_truth():
    m = _motion()
    pls = [Placement("pelvis", "pelvis"), Placement("arm", "upper_arm_left", offset=(0, 0, -0.15))]
    s = virtual_imu(m, pls, 100.0, noise=None, uwb_pairs=[("pelvis", "arm")], uwb=UwbModel(noise_std=0.0))
    assert s.rate == 100.0 and s.n == 301 and s.time[0] == 0.0
    for nm in ("pelvis", "arm"):
        assert s.channel(f"{nm}.acc").unit == "m/s^2" and s.channel(f"{nm}.acc").frame == "sensor"
        assert s.channel(f"{nm}.gyr").unit == "rad/s" and s.channel(f"{nm}.mag").unit == "uT"
        assert s.channel(f"{nm}.baro").unit == "Pa" and s.channel(f"{nm}.quat").kind == "quat"
    # the pelvis spins at 0.8 rad/s about the vertical: its gyro says so, its accelerometer reads +g
    np.testing.assert_allclose(s["pelvis.gyr"], np.broadcast_to([0, 0, 0.8], (s.n, 3)), atol=1e-9)
    np.testing.assert_allclose(s["pelvis.acc"], np.broadcast_to([0, 0, STANDARD_GRAVITY], (s.n, 3)), atol=1e-8)
    # the arm sensor's true position is the placement applied to the segment pose
    p_true, q_true = sensor_pose(m.positions[::1, 1], m.orientations[:, 1], (0, 0, -0.15))
    k = np.flatnonzero(np.isclose(s.time[:, None], m.time[None, :]).any(axis=1))
    j = np.searchsorted(m.time, s.time[k] - 1e-9)
    np.testing.assert_allclose(s["arm.pos"][k], p_true[j], atol=1e-9)
    assert np.max(R.angle_between(s["arm.quat"][k], q_true[j])) < 1e-9
    np.testing.assert_allclose(s["pelvis-arm.range"], np.linalg.norm(s["arm.pos"] - s["pelvis.pos"], axis=1))
    assert s.metadata["labels"] == {"content": "spin"} and s.metadata["noise"]["part"] == "ideal"


def test_mapping_and_names_and_noise_seeds():
    m = _motion()
    a = virtual_imu(m, {"p": "pelvis"}, 50.0, seed=3, channels=("acc", "gyr"), truth=False)
    b = virtual_imu(m, {"p": "pelvis"}, 50.0, seed=3, channels=("acc", "gyr"), truth=False)
    c = virtual_imu(m, {"p": "pelvis"}, 50.0, seed=4, channels=("acc", "gyr"), truth=False)
    assert a.channel_names == ["p.acc", "p.gyr"]
    assert a.equals(b) and not np.array_equal(a["p.acc"], c["p.acc"])
    assert a.metadata["noise"]["part"] == MPU9250.part
    # adding a sensor does not change the first one's noise
    d = virtual_imu(m, ["pelvis", "upper_arm_left"], 50.0, seed=3, channels=("acc", "gyr"), truth=False)
    np.testing.assert_array_equal(d["pelvis.acc"], a["p.acc"])
    with pytest.raises(ValidationError):
        virtual_imu(m, [Placement("x", "pelvis"), Placement("x", "pelvis")], 50.0)
    with pytest.raises(ValidationError):
        virtual_imu(m, ["pelvis"], 50.0, uwb_pairs=[("pelvis", "nobody")])


def test_timestamp_jitter_evaluates_truth_at_jittered_instants():
    m = _motion()
    t = m.time
    noise = MPU9250.with_(timestamp_jitter=0.002, acc=MPU9250.acc.__class__(), gyr=MPU9250.gyr.__class__())
    s = synthesize_segment(t, m.positions[:, 0], m.orientations[:, 0], 100.0, noise=noise, seed=0)
    assert np.allclose(np.diff(s.time), 0.01)
    assert 0.001 < np.std(s.sample_time - s.time) < 0.003
    yaw = R.heading(s.quat)
    np.testing.assert_allclose(np.unwrap(yaw), 0.8 * s.sample_time, atol=1e-9)


def test_thesis_sites_agree_with_the_body_model_sites():
    from inertia.body.motion import example_motion
    from inertia.body.naming import sensor_sites
    from inertia.sensors.placement import thesis_sites

    m = example_motion(n_frames=30)
    ours = {p.name: p for p in thesis_sites(m)}
    theirs = sensor_sites(m.skeleton)
    assert set(ours) == set(theirs)
    for nm, site in theirs.items():
        assert ours[nm].segment == site.segment
        np.testing.assert_allclose(ours[nm].offset, site.offset, atol=1e-9)
    half = {p.name: p for p in thesis_sites(m, fraction=0.5)}
    np.testing.assert_allclose(half["wrist_left"].offset, 0.5 * np.asarray(theirs["wrist_left"].offset), atol=1e-9)
    with pytest.raises(ValidationError):
        thesis_sites(m, fraction=1.5)


def test_placement_validation_and_round_trip():
    p = Placement("wrist", "forearm_left", offset=(0.2, 0, 0), rotation=(2.0, 0, 0, 0))
    assert p.rotation == (1.0, 0.0, 0.0, 0.0)  # normalised
    assert Placement.from_dict(p.to_dict()) == p
    with pytest.raises(ValidationError):
        Placement("a.b", "pelvis")
    with pytest.raises(ValidationError):
        Placement("a", "pelvis", offset=(0, 0))
    with pytest.raises(ValidationError):
        Placement("a", "pelvis", rotation=(0, 0, 0, 0))


def test_nan_frames_are_refused_with_the_frame_number():
    m = _motion()
    pos = m.positions.copy()
    pos[7, 0] = np.nan
    bad = FakeMotion(m.time, pos, m.orientations, m.names)
    with pytest.raises(ValidationError, match="sample 7"):
        virtual_imu(bad, ["pelvis"], 100.0)


def test_a_rate_too_high_for_the_memory_is_refused_before_allocating(monkeypatch):
    import inertia.sensors.synthesize as synth

    monkeypatch.setattr(synth, "_available_bytes", lambda: 10 * 2**20)  # 10 MiB
    with pytest.raises(ValidationError, match=r"rate 1e\+06 Hz .* samples per sensor .* GiB"):
        virtual_imu(_motion(), ["pelvis", "upper_arm_left"], 1e6)
    s = virtual_imu(_motion(), ["pelvis"], 100.0)  # 301 samples: well within 10 MiB
    assert len(s.time) == 301


def test_the_memory_check_counts_every_sensor():
    import inertia.sensors.synthesize as synth

    t = np.arange(0.0, 10.0, 0.1)
    synth._check_size(t, 100.0, 2)  # nothing raised on this machine
    assert synth._available_bytes() is None or synth._available_bytes() > 0
