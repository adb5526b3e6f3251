"""BROAD reader: synthetic files (layout, errors, fuzz) and the real dataset when present."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import given
from hypothesis import strategies as st

from inertia.core.errors import FileFormatError, InertiaWarning
from inertia.io.broad import BROAD_RATE_HZ, can_read, read_broad_trial
from tests.conftest import dataset_dir
from tests.io import corruption, fuzz_settings, read_or_refuse


def _fields(n=50, rng=None):
    rng = rng or np.random.default_rng(0)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[3:5] = np.nan
    mov = np.zeros((n, 1), np.uint8)
    mov[10:40] = 1
    return {
        "imu_gyr": rng.normal(0, 0.5, (n, 3)), "imu_acc": rng.normal(0, 1, (n, 3)) + [0, 0, 9.81],
        "imu_mag": rng.normal(0, 1, (n, 3)) + [10, 20, -40], "opt_quat": q, "opt_pos": rng.normal(size=(n, 3)),
        "movement": mov, "sampling_rate": np.array([[BROAD_RATE_HZ]]), "info": np.array(["synthetic trial"]),
    }


def _write(tmp_path: Path, name="01_undisturbed_slow_rotation_A.mat", **changes) -> Path:
    d = _fields()
    for k, v in changes.items():
        if v is None:
            d.pop(k)
        else:
            d[k] = v
    p = tmp_path / name
    scipy.io.savemat(p, d)
    return p


def test_reads_synthetic_trial(tmp_path):
    p = _write(tmp_path)
    assert can_read(p)
    s = read_broad_trial(p)
    assert s.rate == pytest.approx(285.714285, rel=1e-6) and s.n == 50
    assert s.channel("imu.gyr").unit == "rad/s" and s.channel("imu.acc").unit == "m/s^2"
    assert s.channel("imu.mag").unit == "uT"
    qc = s.channel("opt.quat")
    assert qc.kind == "quat" and qc.frame == "ENU"
    assert np.isnan(s["opt.quat"][3:5]).all() and s.metadata["reference_nan_samples"] == 2
    assert s.channel("trial.movement").kind == "mask" and s["trial.movement"].sum() == 30
    md = s.metadata
    assert md["trial"] == 1 and md["group"] == "undisturbed" and md["name"] == "01_undisturbed_slow_rotation_A"
    assert md["format"] == "broad-mat" and md["source"] == str(p)


def test_trials_json_beside_is_used(tmp_path):
    p = _write(tmp_path)
    (tmp_path / "trials.json").write_text(
        '{"groups": [], "trials": {"01_undisturbed_slow_rotation_A": {"description": "d", "groups": ["all_trials"]}}}')
    md = read_broad_trial(p).metadata
    assert md["description"] == "d" and md["groups"] == ["all_trials"]


@pytest.mark.parametrize("field", ["imu_gyr", "imu_acc", "opt_quat", "movement", "sampling_rate"])
def test_missing_field(tmp_path, field):
    p = _write(tmp_path, **{field: None})
    with pytest.raises(FileFormatError, match=field) as ei:
        read_broad_trial(p)
    assert ei.value.field == field and ei.value.path == str(p)


def test_wrong_shapes_and_values(tmp_path):
    # the shared .mat helper's messages: the expected shape with the row count bound by imu_gyr
    with pytest.raises(FileFormatError, match=r"expected shape \(50 x 4\), got \(50, 3\)") as ei:
        read_broad_trial(_write(tmp_path, opt_quat=np.zeros((50, 3))))
    assert ei.value.field == "opt_quat"
    with pytest.raises(FileFormatError, match=r"n = 50 as in the fields before, got \(49, 3\)") as ei:
        read_broad_trial(_write(tmp_path, imu_acc=np.zeros((49, 3))))
    assert ei.value.field == "imu_acc"
    with pytest.raises(FileFormatError, match="0/1"):
        read_broad_trial(_write(tmp_path, movement=np.full((50, 1), 2.0)))
    with pytest.raises(FileFormatError, match="positive"):
        read_broad_trial(_write(tmp_path, sampling_rate=np.array([[0.0]])))
    with pytest.raises(FileFormatError, match="numeric"):
        read_broad_trial(_write(tmp_path, imu_mag=np.array(["abc"])))


def test_non_unit_quaternion_is_a_handled_quirk(tmp_path):
    q = _fields()["opt_quat"]
    q[7] *= 2.0
    q[8] = 50.0
    p = _write(tmp_path, opt_quat=q)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.warns(InertiaWarning, match="2 opt_quat rows not unit norm"):
            s = read_broad_trial(p)
    assert np.isnan(s["opt.quat"][7:9]).all() and s.metadata["quirks"]
    q[8] = 1e200  # beyond any value a quaternion component can have: damage, refused (docs/reliability.md)
    with pytest.raises(FileFormatError, match=r"sample 8, component 0 is 1e\+200"):
        read_broad_trial(_write(tmp_path, "02_undisturbed_x.mat", opt_quat=q))


def test_can_read_never_raises(tmp_path):
    assert not can_read(tmp_path / "nope.mat")
    bad = tmp_path / "01_undisturbed_x.mat"
    bad.write_bytes(b"not matlab")
    assert not can_read(bad)
    assert not can_read(tmp_path)


def test_not_a_mat_file(tmp_path):
    bad = tmp_path / "01_undisturbed_x.mat"
    bad.write_bytes(b"MATLAB 5.0 garbage" * 3)
    with pytest.raises(FileFormatError):
        read_broad_trial(bad)
    with pytest.raises(FileFormatError, match="no such file"):
        read_broad_trial(tmp_path / "missing.mat")


@pytest.fixture(scope="module")
def valid_trial(tmp_path_factory):
    return _write(tmp_path_factory.mktemp("broadfuzz")).read_bytes()


@fuzz_settings(60)
@given(data=st.data())
def test_fuzz_corrupted_files(tmp_path, valid_trial, data):
    p = tmp_path / "02_disturbed_fuzz.mat"
    p.write_bytes(data.draw(corruption(valid_trial)))

    def check(s):
        assert s.n > 0 and "imu.gyr" in s

    read_or_refuse(read_broad_trial, p, check, sniff=can_read)


@pytest.mark.realdata
def test_real_trial():
    d = dataset_dir("broad") / "data_mat"
    s = read_broad_trial(d / "01_undisturbed_slow_rotation_A.mat")
    assert s.n == 56940 and s.rate == pytest.approx(2000 / 7, rel=1e-6)
    assert s.metadata["reference_nan_samples"] == 162 and int(s["trial.movement"].sum()) == 36007
    assert s.metadata["groups"][:2] == ["all_trials", "undisturbed"]
    # at rest at the start the accelerometer measures about +g
    assert np.linalg.norm(s["imu.acc"][:100].mean(axis=0)) == pytest.approx(9.81, abs=0.2)
    assert np.linalg.norm(s["imu.mag"][:100].mean(axis=0)) > 10  # uT, Earth's field order


@pytest.mark.realdata
@pytest.mark.slow
def test_all_real_trials_read():
    d = dataset_dir("broad") / "data_mat"
    files = sorted(d.glob("[0-9][0-9]_*.mat"))
    assert len(files) == 17
    for f in files:
        s = read_broad_trial(f)
        assert s.metadata["group"] in ("undisturbed", "disturbed")
        assert not np.isnan(s["imu.gyr"]).any()
