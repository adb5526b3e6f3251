import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inertia.core.errors import FileFormatError, InertiaWarning
from inertia.io.opportunity import (
    can_read,
    read_opportunity_column_names,
    read_opportunity_dat,
    read_opportunity_label_legend,
)
from tests.conftest import dataset_dir
from tests.io import FUZZ_SETTINGS, corruption, read_or_refuse

# A small column_names.txt in the exact layout of the original (CRLF, "Data columns:", "Label columns:").
COLUMNS = [
    "MILLISEC",
    "Accelerometer RKN^ accX; value = round(original_value), unit = milli g",
    "Accelerometer RKN^ accY; value = round(original_value), unit = milli g",
    "Accelerometer RKN^ accZ; value = round(original_value), unit = milli g",
    "InertialMeasurementUnit BACK accX; value = round(original_value / 9.8 * 1000), unit = milli g",
    "InertialMeasurementUnit BACK accY; value = round(original_value / 9.8 * 1000), unit = milli g",
    "InertialMeasurementUnit BACK accZ; value = round(original_value / 9.8 * 1000), unit = milli g",
    "InertialMeasurementUnit BACK gyroX; value = round(original_value * 1000), unit = unknown",
    "InertialMeasurementUnit BACK gyroY; value = round(original_value * 1000), unit = unknown",
    "InertialMeasurementUnit BACK gyroZ; value = round(original_value * 1000), unit = unknown",
    "InertialMeasurementUnit BACK Quaternion1; value = round(original_value * 1000), unit = none",
    "InertialMeasurementUnit BACK Quaternion2; value = round(original_value * 1000), unit = none",
    "InertialMeasurementUnit BACK Quaternion3; value = round(original_value * 1000), unit = none",
    "InertialMeasurementUnit BACK Quaternion4; value = round(original_value * 1000), unit = none",
    "InertialMeasurementUnit L-SHOE EuX; value = round(original_value), unit = degrees",
    "InertialMeasurementUnit L-SHOE AngVelBodyFrameX; value = round(original_value * 1000), unit = mm/s",
    "InertialMeasurementUnit L-SHOE Compass; value = round(original_value), unit = degrees",
    "Accelerometer CUP accX; value = round(original_value), unit = milli g",
    "Accelerometer CUP accX; value = round(original_value), unit = milli g",
    "Accelerometer CUP accX; value = round(original_value), unit = milli g",
    "REED SWITCH FRIDGE S3; value = original_value, unit = logical (0/1)",
    "REED SWITCH FRIDGE S1; value = original_value, unit = logical (0/1)",
    "LOCATION TAG1 X; value = round(original_value), unit = millimetres",
    "LOCATION TAG1 Y; value = round(original_value), unit = millimetres",
    "LOCATION TAG1 Z; value = round(original_value), unit = millimetres",
]
LABELS = ["Locomotion", "HL_Activity"]
N_COLS = len(COLUMNS) + len(LABELS)
LEGEND = ("Unique index   -   Track name   -   Label name\r\n\r\n1   -   Locomotion   -   Stand\r\n"
          "2   -   Locomotion   -   Walk\r\n101   -   HL_Activity   -   Relaxing\r\n")


def _column_names_text() -> str:
    lines = ["Data columns:", ""]
    lines += [f"Column: {i} {c}" for i, c in enumerate(COLUMNS, start=1)]
    lines += ["", "Label columns: ", ""]
    lines += [f"Column: {len(COLUMNS) + i} {c}" for i, c in enumerate(LABELS, start=1)]
    return "\r\n".join(lines)  # no newline at the end, as the original


def _matrix(n=60, seed=0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    m = rng.integers(-2000, 2000, (n, N_COLS)).astype(float)
    m[:, 0] = np.round(np.arange(n) * 1000 / 30) + 1000
    m[:, 20:22] = rng.integers(0, 2, (n, 2))
    m[:, -2:] = 0
    m[10:20, -2] = 1
    m[25:40, -2] = 2
    m[5:50, -1] = 101
    m[3:6, 1:4] = np.nan  # lost wireless samples
    return m


def _dat_text(m: np.ndarray) -> str:
    return "\n".join(" ".join("NaN" if np.isnan(v) else str(int(v)) for v in row) for row in m) + "\n"


def _cell(text: str, row: int, col: int, token: str) -> str:
    lines = text.split("\n")
    parts = lines[row].split(" ")
    parts[col] = token
    lines[row] = " ".join(parts)
    return "\n".join(lines)


@pytest.fixture
def opp(tmp_path):
    (tmp_path / "column_names.txt").write_bytes(_column_names_text().encode())
    (tmp_path / "label_legend.txt").write_bytes(LEGEND.encode())
    m = _matrix()
    dat = tmp_path / "S2-ADL3.dat"
    dat.write_text(_dat_text(m))
    return dat, m


def _read(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        return read_opportunity_dat(path, **kw)


def test_column_names(opp):
    dat, _ = opp
    with pytest.warns(InertiaWarning, match="accX"):
        cols = read_opportunity_column_names(dat.parent / "column_names.txt")
    assert len(cols) == N_COLS and cols[0].role == "time" and cols.label_tracks == tuple(LABELS)
    assert cols[0].line == 3
    groups = cols.channels()
    assert list(groups) == ["acc_rkn_up.acc", "imu_back.acc", "imu_back.gyr", "imu_back.quat", "imu_l-shoe.euler",
                            "imu_l-shoe.gyr", "imu_l-shoe.compass", "acc_cup.acc", "reed_fridge.state", "tag1.pos"]
    assert [c.component for c in groups["acc_cup.acc"]] == ["x", "y", "z"]
    assert [c.component for c in groups["reed_fridge.state"]] == ["s3", "s1"]
    assert len(cols.quirks) == 2  # the mm/s angular velocity and the repeated accX


def test_dat_units_labels_and_nan(opp):
    dat, m = opp
    s = _read(dat)
    assert s.n == 60 and s.rate is None and s.metadata["nominal_rate_hz"] == 30.0
    np.testing.assert_allclose(s.time, m[:, 0] / 1000)
    # milli g with standard gravity; IMU acc with the data set's g = 9.8
    np.testing.assert_allclose(s["acc_rkn_up.acc"][10], m[10, 1:4] * 9.80665e-3)
    np.testing.assert_allclose(s["imu_back.acc"], m[:, 4:7] * 9.8e-3)
    np.testing.assert_allclose(s["imu_back.gyr"], m[:, 7:10] / 1000)
    assert s.channel("imu_back.gyr").unit == "a.u." and s.channel("imu_back.acc").unit == "m/s^2"
    q = s.channel("imu_back.quat")
    assert q.unit == "1" and q.components == ("q1", "q2", "q3", "q4")
    np.testing.assert_allclose(s["imu_l-shoe.euler"][:, 0], np.deg2rad(m[:, 14]))
    assert s.channel("imu_l-shoe.gyr").unit == "a.u." and s["imu_l-shoe.compass"].ndim == 1
    np.testing.assert_allclose(s["tag1.pos"], m[:, 22:25] / 1000)
    assert s.channel("tag1.pos").unit == "m"
    assert np.isnan(s["acc_rkn_up.acc"][3:6]).all() and s.metadata["nan_samples"]["acc_rkn_up.acc"] == 3
    loc = s.channel("label.locomotion")
    assert loc.kind == "label" and loc.data.dtype == np.int64 and loc.data[12] == 1
    ivs = s.intervals_of("Locomotion")
    assert [(iv.label, iv.start, iv.stop) for iv in ivs] == [
        ("Stand", s.time[10], s.time[19]), ("Walk", s.time[25], s.time[39])]
    (hl,) = s.intervals_of("HL_Activity")
    assert hl.label == "Relaxing" and hl.attrs == {"code": 101}
    assert (s.metadata["subject"], s.metadata["run"]) == (2, "ADL3")


def test_without_legend_labels_are_codes(opp, tmp_path):
    dat, _ = opp
    (dat.parent / "label_legend.txt").unlink()
    s = _read(dat)
    assert [iv.label for iv in s.intervals_of("Locomotion")] == ["1", "2"]


def test_missing_column_names(tmp_path):
    d = tmp_path / "x"
    d.mkdir()
    (d / "S1-Drill.dat").write_text("1 2\n")
    with pytest.raises(Exception, match="column_names"):
        read_opportunity_dat(d / "S1-Drill.dat")


@pytest.mark.parametrize("edit, line, field, match", [
    (lambda m, t: t.replace("\n", " 5\n", 4), 1, None, f"expected {N_COLS}"),
    (lambda m, t: "\n".join(r if i != 7 else r.rsplit(" ", 1)[0] for i, r in enumerate(t.split("\n"))), 8, None,
     "expected"),
    (lambda m, t: "\n".join(r if i != 7 else r.replace(" ", " abc ", 1).replace(" ", "", 1)
                            for i, r in enumerate(t.split("\n"))), 8, None, "number"),
    (lambda m, t: _dat_text(np.vstack([m[:9], m[8:]])), 10, "MILLISEC", "duplicate"),
    (lambda m, t: _dat_text(np.vstack([m[:9], m[7:8], m[9:]])), 10, "MILLISEC", "goes back"),
    (lambda m, t: _cell(t, 4, N_COLS - 2, "0.5"), 5, "Locomotion", "integer"),
    (lambda m, t: _cell(t, 4, N_COLS - 1, "NaN"), 5, "HL_Activity", "integer"),
    (lambda m, t: _cell(t, 4, 0, "NaN"), 5, "MILLISEC", "NaN"),
    (lambda m, t: _cell(t, 4, 7, "1e999"), 5, "InertialMeasurementUnit BACK gyroX", "finite"),
    (lambda m, t: t.replace("\n", "\n\n", 1), 2, None, "empty line"),
])
def test_dat_errors(opp, edit, line, field, match):
    dat, m = opp
    dat.write_text(edit(m, dat.read_text()))
    with pytest.raises(FileFormatError, match=match) as ei:
        _read(dat)
    assert ei.value.line == line and ei.value.path == str(dat)
    if field is not None:
        assert ei.value.field == field


def test_column_names_errors(tmp_path):
    p = tmp_path / "column_names.txt"
    p.write_text(_column_names_text().replace("Column: 5 ", "Column: 6 "))
    with pytest.raises(FileFormatError, match="out of order") as ei:
        read_opportunity_column_names(p)
    assert ei.value.line == 7
    p.write_text("Data columns:\n\nColumn: 1 TIME\n")
    with pytest.raises(FileFormatError, match="MILLISEC"):
        read_opportunity_column_names(p)
    p.write_text("Data columns:\n\nColumn: 1 MILLISEC\nsomething else\n")
    with pytest.raises(FileFormatError, match="Column") as ei:
        read_opportunity_column_names(p)
    assert ei.value.line == 4


def test_label_legend(tmp_path):
    p = tmp_path / "label_legend.txt"
    p.write_bytes(LEGEND.encode())
    assert read_opportunity_label_legend(p) == {"Locomotion": {1: "Stand", 2: "Walk"}, "HL_Activity": {101: "Relaxing"}}
    p.write_text("1 - Locomotion\n")
    with pytest.raises(FileFormatError):
        read_opportunity_label_legend(p)


def test_can_read(opp, tmp_path):
    dat, _ = opp
    assert can_read(dat)
    (tmp_path / "other.dat").write_text("1 2 3\n")
    assert not can_read(tmp_path / "other.dat") and not can_read(tmp_path / "column_names.txt")


@FUZZ_SETTINGS
@given(data=st.data())
def test_fuzz(opp, data):
    dat, m = opp
    good = _dat_text(m[:25]).encode()
    dat.write_bytes(data.draw(corruption(good)))

    def check(s):
        assert s.n >= 1 and np.all(np.diff(s.time) > 0) and "label.locomotion" in s.channel_names

    read_or_refuse(read_opportunity_dat, dat, check, sniff=can_read)


# ---- real metadata --------------------------------------------------------------------------------------


def _real_meta() -> Path:
    return dataset_dir("opportunity") / "meta"


@pytest.mark.realdata
def test_real_column_names_and_legend():
    meta = _real_meta()
    with pytest.warns(InertiaWarning):
        cols = read_opportunity_column_names(meta / "column_names.txt")
    assert len(cols) == 250 and cols[0].name == "MILLISEC"
    assert cols.label_tracks == ("Locomotion", "HL_Activity", "LL_Left_Arm", "LL_Left_Arm_Object",
                                 "LL_Right_Arm", "LL_Right_Arm_Object", "ML_Both_Arms")
    groups = cols.channels()
    assert sum(len(v) for v in groups.values()) == 242
    assert {c.unit for c in groups["imu_back.acc"]} == {"m/s^2"}
    assert groups["acc_rkn_up.acc"][0].index == 2 and groups["acc_rkn_low.acc"][0].index == 20
    assert [c.component for c in groups["acc_knife1.acc"]] == ["x", "y", "z"]
    legend = read_opportunity_label_legend(meta / "label_legend.txt")
    assert {k: len(v) for k, v in legend.items()} == {
        "Locomotion": 4, "HL_Activity": 5, "LL_Left_Arm": 13, "LL_Left_Arm_Object": 23, "LL_Right_Arm": 13,
        "LL_Right_Arm_Object": 23, "ML_Both_Arms": 17}


@pytest.mark.realdata
def test_real_layout_synthetic_dat(tmp_path):
    """A .dat in the full 250-column layout of the real column_names.txt."""
    meta = _real_meta()
    rng = np.random.default_rng(7)
    n = 300
    m = rng.integers(-1500, 1500, (n, 250)).astype(float)
    m[:, 0] = np.round(np.arange(n) * 1000 / 30)
    m[:, 243:] = 0
    m[50:120, 243] = 2
    m[100:200, 244] = 102
    m[10:12, 37:50] = np.nan
    dat = tmp_path / "S3-Drill.dat"
    dat.write_text(_dat_text(m))
    s = _read(dat, column_names=meta / "column_names.txt", label_legend=meta / "label_legend.txt")
    assert s.n == n and len([c for c in s.channel_names if c.startswith("label.")]) == 7
    assert [iv.label for iv in s.intervals_of("Locomotion")] == ["Walk"]
    assert [iv.label for iv in s.intervals_of("HL_Activity")] == ["Coffee time"]
    assert np.isnan(s["imu_back.acc"][10:12]).all() and s.metadata["nan_samples"]["imu_back.quat"] == 2
    np.testing.assert_allclose(s["imu_back.acc"][20], m[20, 37:40] * 9.8e-3)
    assert s.nominal_rate == pytest.approx(30.0, rel=0.02)


@pytest.mark.realdata
def test_real_dat_files_if_present():
    """Read any real .dat a user brought next to the metadata (none in this copy; verified in tests/datasets)."""
    root = dataset_dir("opportunity")
    dats = sorted(root.rglob("S*-*.dat"))
    if not dats:
        pytest.skip("no OPPORTUNITY .dat files in the data home (metadata-only copy)")
    for f in dats[:2]:
        s = _read(f, column_names=root / "meta" / "column_names.txt")
        assert s.n > 1000
