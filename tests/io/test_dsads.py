import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inertia.core.errors import FileFormatError
from inertia.io.dsads import SENSORS, can_read, read_dsads_segment
from tests.conftest import dataset_dir
from tests.io import FUZZ_SETTINGS, corruption, read_or_refuse


def _matrix(n=125, seed=0):
    rng = np.random.default_rng(seed)
    m = rng.normal(size=(n, 45)).round(6)
    for k in range(5):
        m[:, 9 * k + 2] += 9.81  # acc z
        m[:, 9 * k + 6: 9 * k + 9] *= 0.5  # mag, a.u.
    return m


def _write(path: Path, m: np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(",".join(f"{v:.6g}" for v in row) for row in m) + "\n")
    return path


@pytest.fixture
def segment(tmp_path):
    m = _matrix()
    return _write(tmp_path / "data" / "a09" / "p3" / "s02.txt", m), m


def test_layout_units_and_metadata(segment):
    path, m = segment
    s = read_dsads_segment(path)
    assert s.rate == 25.0 and s.n == 125 and s.time[-1] == pytest.approx(124 / 25)
    assert s.sensors == list(SENSORS)
    assert len(s.channel_names) == 15
    for k, sensor in enumerate(SENSORS):
        np.testing.assert_allclose(s[f"{sensor}.acc"], m[:, 9 * k: 9 * k + 3], rtol=1e-5)
        np.testing.assert_allclose(s[f"{sensor}.gyr"], m[:, 9 * k + 3: 9 * k + 6], rtol=1e-5)
        np.testing.assert_allclose(s[f"{sensor}.mag"], m[:, 9 * k + 6: 9 * k + 9], rtol=1e-5)
        assert s.channel(f"{sensor}.acc").unit == "m/s^2"
        assert s.channel(f"{sensor}.gyr").unit == "rad/s"
        assert s.channel(f"{sensor}.mag").unit == "a.u."
        assert s.channel(f"{sensor}.mag").kind == "mag"
    meta = s.metadata
    assert (meta["activity"], meta["subject"], meta["segment"]) == (9, 3, 2)
    assert meta["activity_name"] == "walking_in_parking_lot"
    assert meta["segment_start_s"] == 5.0
    (iv,) = s.intervals_of("activity")
    assert (iv.start, iv.stop, iv.label, iv.attrs["code"]) == (0.0, pytest.approx(4.96), "walking_in_parking_lot", 9)
    assert (s.labels_at() == "walking_in_parking_lot").all()
    assert read_dsads_segment(path, t0=10.0).time[0] == 10.0


def test_full_original_activity_codes(tmp_path):
    s = read_dsads_segment(_write(tmp_path / "data" / "a19" / "p8" / "s60.txt", _matrix()))
    assert s.metadata["activity_name"] == "basketball" and s.metadata["segment_start_s"] == 295.0


def test_path_without_layout_has_no_activity(tmp_path):
    p = _write(tmp_path / "segment.txt", _matrix())
    s = read_dsads_segment(p)
    assert "activity" not in s.metadata and s.intervals == ()


def test_can_read(segment, tmp_path):
    path, _ = segment
    assert can_read(path)
    assert not can_read(tmp_path / "missing" / "s01.txt")
    other = tmp_path / "s01.txt"
    other.write_text("1,2,3\n")
    assert not can_read(other)
    assert not can_read(tmp_path)


def test_wrong_column_count_names_line(tmp_path):
    lines = [",".join(["1"] * 45)] * 125
    lines[6] = ",".join(["1"] * 44)
    p = tmp_path / "s01.txt"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(FileFormatError, match="expected 45") as ei:
        read_dsads_segment(p)
    assert ei.value.line == 7 and ei.value.path == str(p)


def test_non_numeric_field_names_line_and_field(tmp_path):
    m = _matrix().astype(object)
    m[2, 9 * 3 + 8] = "x1"
    p = tmp_path / "s01.txt"
    p.write_text("\n".join(",".join(str(v) for v in row) for row in m) + "\n")
    with pytest.raises(FileFormatError) as ei:
        read_dsads_segment(p)
    assert ei.value.line == 3 and ei.value.field == "right_leg.mag[z]" and "'x1'" in str(ei.value)


def test_truncated_files(tmp_path):
    full = _write(tmp_path / "s01.txt", _matrix()).read_bytes()
    cut = tmp_path / "cut.txt"
    cut.write_bytes(full[: len(full) // 2])
    with pytest.raises(FileFormatError, match="truncated"):
        read_dsads_segment(cut)
    short = tmp_path / "short.txt"
    short.write_bytes(b"".join(full.splitlines(keepends=True)[:100]))
    with pytest.raises(FileFormatError, match="found 100 rows, expected 125") as ei:
        read_dsads_segment(short)
    assert ei.value.line == 101
    assert read_dsads_segment(short, expected_rows=None).n == 100
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    with pytest.raises(FileFormatError, match="empty"):
        read_dsads_segment(empty)
    with pytest.raises(FileFormatError, match="no such file"):
        read_dsads_segment(tmp_path / "nope.txt")


def test_nan_and_inf_are_refused(tmp_path):
    # DSADS has no missing samples: NaN is damage (the policy of inertia.io._checks), refused with line and column
    m = _matrix()
    m[5, 0] = np.nan
    with pytest.raises(FileFormatError, match="sample 5, component 0 is NaN") as ei:
        read_dsads_segment(_write(tmp_path / "s01.txt", m))
    assert ei.value.line == 6 and ei.value.field == "torso.acc"
    m[5, 0] = np.inf
    with pytest.raises(FileFormatError, match="finite") as ei:
        read_dsads_segment(_write(tmp_path / "s02.txt", m))
    assert ei.value.line == 6 and ei.value.field == "torso.acc[x]"
    m[5, 0] = 0.0
    m[7, 4] = 3e9  # right column block 1 (gyr y) far beyond any gyroscope
    with pytest.raises(FileFormatError, match=r"sample 7, component 1 is 3e\+09 rad/s, beyond") as ei:
        read_dsads_segment(_write(tmp_path / "s03.txt", m))
    assert ei.value.line == 8 and ei.value.field == "torso.gyr"


@FUZZ_SETTINGS
@given(data=st.data())
def test_fuzz_corrupted_segment(tmp_path, data):
    good = _write(tmp_path / "good" / "s01.txt", _matrix(n=125, seed=1)).read_bytes()
    bad = tmp_path / "s01.txt"
    bad.write_bytes(data.draw(corruption(good)))

    def check(s):
        assert s.n == 125 and len(s.channel_names) == 15

    read_or_refuse(read_dsads_segment, bad, check)


# ---- real data ------------------------------------------------------------------------------------------


@pytest.mark.realdata
def test_real_segments():
    d = dataset_dir("dsads") / "data"
    files = sorted(d.glob("a*/p*/s*.txt"))
    assert len(files) == 1680  # 7 activities x 4 subjects x 60 segments (SOURCE.md)
    sit = read_dsads_segment(d / "a01" / "p1" / "s01.txt")
    assert sit.n == 125 and sit.metadata["activity_name"] == "sitting"
    acc_norm = np.linalg.norm(sit["torso.acc"], axis=1)
    assert 9.0 < np.median(acc_norm) < 10.6  # a still unit reads |acc| = 9.8 m/s^2
    mag_norm = np.median(np.linalg.norm(sit["torso.mag"], axis=1))
    assert 0.3 < mag_norm < 2.0  # normalised units, not uT
    walk = read_dsads_segment(d / "a10" / "p2" / "s30.txt")
    assert walk.metadata["subject"] == 2 and walk.metadata["segment"] == 30
    peak = np.max(np.linalg.norm(walk["left_leg.gyr"], axis=1))
    assert 1.0 < peak < 15.0  # rad/s, not deg/s


@pytest.mark.slow
@pytest.mark.realdata
def test_real_whole_dataset():
    d = dataset_dir("dsads") / "data"
    files = sorted(d.glob("a*/p*/s*.txt"))
    t = time.perf_counter()
    seen = set()
    for f in files:
        s = read_dsads_segment(f)
        assert s.n == 125 and len(s.channel_names) == 15
        seen.add((s.metadata["activity"], s.metadata["subject"]))
    assert len(files) == 1680 and len(seen) == 28
    assert time.perf_counter() - t < 60
