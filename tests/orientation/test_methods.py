"""Orientation methods: frames, Madgwick variants vs ahrs, online state restore, unit and NaN checks."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core import rotations
from inertia.core.errors import UnitError, ValidationError
from inertia.core.stream import Channel, SensorStream
from inertia.orientation import estimate_orientation, make_filter
from inertia.orientation.methods._frames import NWU_TO_ENU, accmag_quat
from inertia.orientation.methods.inclination import pitch_normalized, pitch_static, segment_pitch, tilt_quaternions
from inertia.orientation.methods.madgwick import MadgwickFilter, madgwick_ahrs, madgwick_batch, madgwick_many

RATE = 100.0
B_ENU = np.array([0.0, 20.0, -40.0])  # Earth field in ENU (north, downwards), uT
G_UP = np.array([0.0, 0.0, 9.81])


def imu_from_quats(q, rate=RATE, rng=None, noise=0.0):
    """Gyro/acc/mag a static-field sensor measures along orientation ``q`` (sensor-to-ENU), no linear acceleration."""
    rng = rng or np.random.default_rng(1)
    t = np.arange(q.shape[0]) / rate
    gyr = rotations.angular_velocity(q, t)
    acc = rotations.rotate_inverse(q, G_UP)
    mag = rotations.rotate_inverse(q, B_ENU)
    if noise:
        gyr = gyr + rng.normal(0, 0.01 * noise, gyr.shape)
        acc = acc + rng.normal(0, 0.05 * noise, acc.shape)
        mag = mag + rng.normal(0, 0.5 * noise, mag.shape)
    return gyr, acc, mag


def smooth_motion(n=3000, rate=RATE, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    rv = np.zeros((n, 3))
    for k in range(3):
        for f in rng.uniform(0.05, 0.4, 2):
            rv[:, k] += rng.uniform(0.2, 0.5) * np.sin(2 * np.pi * f * t + rng.uniform(0, 6))
    ramp = np.clip((t - 2.0) / 2.0, 0.0, 1.0)
    rv *= (ramp * ramp * (3 - 2 * ramp))[:, None]  # still for 2 s, then a smooth start
    q0 = rotations.from_axis_angle([0, 0, 1], 0.7)  # start heading 0.7 rad in ENU
    return rotations.multiply(q0, rotations.from_rotvec(rv))


def stream_of(gyr, acc, mag=None, gyr_unit="rad/s", acc_unit="m/s^2"):
    ch = {"imu.gyr": Channel(gyr, gyr_unit, kind="gyr"), "imu.acc": Channel(acc, acc_unit, kind="acc")}
    if mag is not None:
        ch["imu.mag"] = Channel(mag, "uT", kind="mag")
    return SensorStream.regular(RATE, ch)


def test_nwu_to_enu_constant():
    # the NWU x axis (north) is the ENU y axis
    assert np.allclose(rotations.rotate(NWU_TO_ENU, [1.0, 0, 0]), [0, 1, 0])
    assert np.allclose(rotations.rotate(NWU_TO_ENU, [0, 1.0, 0]), [-1, 0, 0])


def test_accmag_quat_recovers_orientation(rng):
    for _ in range(20):
        q = rotations.normalize(rng.normal(size=4))
        est = accmag_quat(rotations.rotate_inverse(q, G_UP), rotations.rotate_inverse(q, B_ENU))
        assert np.rad2deg(rotations.angle_between(est, q)) < 1e-6


@pytest.mark.parametrize("method,kw", [("vqf", {}), ("vqf", {"offline": True}),
                                       ("madgwick", {"variant": "fixed"}), ("madgwick", {"variant": "original_c"})])
def test_9d_methods_output_enu(method, kw):
    q = smooth_motion()
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    out = estimate_orientation(stream_of(gyr, acc, mag), method, beta=0.1, **kw)
    assert out.channel("imu.quat").frame == "ENU" and out.metadata["heading_observable"]
    err = np.rad2deg(rotations.angle_between(out["imu.quat"], q))
    assert np.sqrt(np.mean(err[300:] ** 2)) < 2.0, (method, kw, err[300:].max())


def test_6d_output_is_world_frame_and_inclination_matches():
    q = smooth_motion()
    gyr, acc, _ = imu_from_quats(q, noise=1.0)
    for method in ("vqf", "madgwick", "accel_inclination"):
        out = estimate_orientation(stream_of(gyr, acc), method)
        assert out.channel("imu.quat").frame == "world" and not out.metadata["heading_observable"]
        incl = np.rad2deg(np.abs(rotations.inclination(out["imu.quat"]) - rotations.inclination(q)))
        assert np.mean(incl[300:]) < (3.0 if method == "accel_inclination" else 1.0), method


def test_numpy_fixed_matches_ahrs():
    pytest.importorskip("ahrs")
    q = smooth_motion(800)
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    a = madgwick_ahrs(gyr, acc, mag, RATE, 0.2)
    b = madgwick_batch(gyr, acc, mag, RATE, 0.2, variant="fixed")
    assert np.abs(a - b).max() < 1e-9
    a6 = madgwick_ahrs(gyr, acc, None, RATE, 0.2)
    b6 = madgwick_batch(gyr, acc, None, RATE, 0.2, variant="fixed")
    assert np.abs(a6 - b6).max() < 1e-9


def test_original_c_variant_differs_only_with_magnetometer():
    q = smooth_motion(800)
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    c = madgwick_batch(gyr, acc, mag, RATE, 0.2, variant="original_c")
    f = madgwick_batch(gyr, acc, mag, RATE, 0.2, variant="fixed")
    assert np.abs(c - f).max() > 1e-6
    c6 = madgwick_batch(gyr, acc, None, RATE, 0.2, variant="original_c")
    f6 = madgwick_batch(gyr, acc, None, RATE, 0.2, variant="fixed")
    assert np.abs(c6 - f6).max() == 0.0


def test_batch_many_and_online_agree():
    q = smooth_motion(400)
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    ref = madgwick_batch(gyr, acc, mag, RATE, 0.15, variant="original_c")
    vec = madgwick_batch(gyr, acc, mag, RATE, [0.15, 0.3], variant="original_c")
    assert np.abs(vec[0] - ref).max() < 1e-12
    many = madgwick_many([(gyr, acc, mag), (gyr[:100], acc[:100], mag[:100])], RATE, [0.15, 0.15],
                         ["original_c", "original_c"])
    assert np.abs(many[0] - ref).max() < 1e-12 and np.abs(many[1] - ref[:100]).max() < 1e-12
    f = MadgwickFilter(RATE, beta=0.15, variant="original_c")
    online = np.array([f.update(g, a, m) for g, a, m in zip(gyr, acc, mag, strict=True)])
    assert np.abs(rotations.canonical(online) - rotations.canonical(ref)).max() < 1e-12


@pytest.mark.parametrize("method,params", [("madgwick", {"beta": 0.1}), ("vqf", {}), ("vqf", {"use_mag": False})])
def test_online_state_restore(method, params):
    q = smooth_motion(600)
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    f = make_filter(method, RATE, **params)
    for k in range(300):
        f.update(gyr[k], acc[k], mag[k])
    st = f.state
    cont = [f.update(gyr[k], acc[k], mag[k]) for k in range(300, 600)]
    g = make_filter(method, RATE, **params)
    g.state = st
    again = [g.update(gyr[k], acc[k], mag[k]) for k in range(300, 600)]
    assert np.abs(np.array(cont) - np.array(again)).max() < 1e-12
    assert f.params == g.params


def test_vqf_online_filter_matches_batch():
    from inertia.orientation.methods.vqf import vqf_batch

    q = smooth_motion(500)
    gyr, acc, mag = imu_from_quats(q, noise=1.0)
    f = make_filter("vqf", RATE)
    online = np.array([f.update(g, a, m) for g, a, m in zip(gyr, acc, mag, strict=True)])
    assert np.abs(online - vqf_batch(gyr, acc, mag, RATE).quat).max() < 1e-9


def test_units_checked_at_the_boundary():
    q = smooth_motion(500)
    gyr, acc, mag = imu_from_quats(q)
    # deg/s data declared rad/s
    with pytest.raises(UnitError, match="deg/s"):
        estimate_orientation(stream_of(np.rad2deg(gyr) * 20, acc, mag))
    # g data declared m/s^2
    with pytest.raises(UnitError, match="in g"):
        estimate_orientation(stream_of(gyr, acc / 9.81, mag))
    # declared correctly: converted, same result
    a = estimate_orientation(stream_of(gyr, acc, mag))["imu.quat"]
    b = estimate_orientation(stream_of(np.rad2deg(gyr), acc / 9.80665, mag, "deg/s", "g"))["imu.quat"]
    assert np.abs(a - b).max() < 1e-6


def test_nan_input_reported_with_sample_range():
    q = smooth_motion(600)
    gyr, acc, mag = imu_from_quats(q)
    gyr[200:210] = np.nan
    with pytest.warns(match="200-209"):
        out = estimate_orientation(stream_of(gyr, acc, mag), "madgwick")
    assert out.metadata["input_nan_ranges"] == [[200, 210]]
    assert np.isnan(out["imu.quat"][200:210]).all() and np.isfinite(out["imu.quat"][210:]).all()


def test_bad_arguments():
    q = smooth_motion(100)
    gyr, acc, mag = imu_from_quats(q)
    with pytest.raises(ValidationError, match="unknown orientation method"):
        estimate_orientation(stream_of(gyr, acc, mag), "kalman")
    with pytest.raises(ValidationError, match="variant"):
        madgwick_batch(gyr, acc, mag, RATE, 0.1, variant="nope")
    with pytest.raises(ValidationError):
        make_filter("nope", RATE)


def test_accelerometer_pitch_equations():
    th = np.deg2rad(np.array([-80.0, -30.0, 0.0, 25.0, 89.0]))
    acc_g = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], axis=1)
    assert np.allclose(pitch_static(acc_g * 9.80665), th)           # eq. 2.5
    assert np.allclose(pitch_normalized(acc_g * 3.7), th)           # eq. 2.6 (any norm)
    assert np.allclose(segment_pitch(acc_g * 2.0, [1, 0, 0]), th)    # eq. 2.7
    assert np.allclose(segment_pitch(acc_g[:, [1, 0, 2]], [0, 1, 0]), th)
    q = tilt_quaternions(acc_g)
    assert np.allclose(rotations.rotate_inverse(q, [0, 0, 1.0]), acc_g, atol=1e-12)
