"""RepoIMU T-stick, real data (fast: 4 trials of 90 s): reference-frame conventions and vqf's inclination error.

Bounds come from the full benchmark (`benchmarks/orientation.py ... --repoimu`, docs/orientation.md): on the 19
unsaturated T-stick trials vqf's inclination RMSE against the aligned reference is 0.17-2.16 deg (mean 0.56
offline 6D, 0.60 online); on the four trials used here (marker rotation fitted on them: 2.68 deg) 0.50-0.74 deg.
The asserted bounds leave a margin of ~2x, so they catch a broken convention (tens of degrees) or a reference
compared with itself (~0), not small changes.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from inertia.core import rotations
from inertia.core.errors import InertiaWarning
from inertia.evaluation.orientation import REPOIMU_GYRO_RANGE
from inertia.orientation.alignment import align_reference, fit_marker_to_imu
from inertia.orientation.methods.vqf import vqf_batch
from inertia.orientation.metrics import broad_errors
from tests.conftest import dataset_dir

TRIALS = ("TStick_Test02_Trial1", "TStick_Test04_Trial2", "TStick_Test07_Trial1", "TStick_Test11_Trial1")


@pytest.fixture(scope="module")
def streams():
    from inertia.io.repoimu import read_repoimu

    d = dataset_dir("repoimu") / "TStick"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        return {n: read_repoimu(d / f"{n}.csv") for n in TRIALS}


def test_vicon_quaternion_is_sensor_to_world_with_z_up(streams):
    """The gyroscope agrees with the angular velocity of opt.quat read as sensor-to-world (not its inverse), and
    the accelerometer at rest points along the reference world's +Z within 3 deg (Z up, not Y up)."""
    for name, s in streams.items():
        q, g, a = (np.asarray(s[c]) for c in ("opt.quat", "imu.gyr", "imu.acc"))
        w_s2w = rotations.angular_velocity(q, s.time)
        w_w2s = rotations.angular_velocity(rotations.inverse(q), s.time)
        e_s2w = np.sqrt(np.mean(np.sum((w_s2w - g) ** 2, axis=1)))
        e_w2s = np.sqrt(np.mean(np.sum((w_w2s - g) ** 2, axis=1)))
        assert e_s2w < 0.25 and e_w2s > 3 * e_s2w, (name, e_s2w, e_w2s)
        rest = np.linalg.norm(g, axis=1) < 0.05
        up = rotations.rotate(q[rest], a[rest] / np.linalg.norm(a[rest], axis=1, keepdims=True))
        assert np.rad2deg(np.arccos(np.median(up[:, 2]))) < 3.0, name


def test_reference_alignment_and_vqf_inclination(streams):
    fit = fit_marker_to_imu([(np.asarray(s["imu.gyr"]), np.asarray(s["opt.quat"]), s.time) for s in streams.values()],
                            max_gyr=REPOIMU_GYRO_RANGE)
    angle = np.rad2deg(rotations.angle_between(rotations.identity(), np.asarray(fit.quat)))
    assert 1.0 < angle < 5.0  # measured 2.68 deg on these four (2.79 all trials pooled), mostly about x
    errs = {}
    bad = {}
    for name, s in streams.items():
        g, a = np.asarray(s["imu.gyr"]), np.asarray(s["imu.acc"])
        ref = align_reference(np.asarray(s["opt.quat"]), a, g, s.time, marker_to_imu=fit.quat)
        assert 0.5 < ref.world_tilt_deg < 3.0  # the Vicon world is the stick's first pose: 1.2-1.8 deg off vertical
        for offline in (False, True):
            e = broad_errors(vqf_batch(g, a, None, s.rate, offline=offline).quat, ref.quat)
            assert e.reference_nan == 0 and e.samples_used == s.time.size
            errs[(name, offline)] = e.inclination_rmse_deg
        # negative control: the inverse reference is far off (measured 6.0-98 deg)
        bad[name] = broad_errors(vqf_batch(g, a, None, s.rate).quat, rotations.inverse(ref.quat)).inclination_rmse_deg
    assert min(bad.values()) > 3.0 and np.mean(list(bad.values())) > 20.0, bad
    vals = np.array(list(errs.values()))
    assert np.all((vals > 0.05) & (vals < 1.5)), errs
    assert vals.mean() < 1.0, errs
