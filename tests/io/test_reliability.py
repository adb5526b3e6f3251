"""Issue 12, items 5 (FIFO/device), 7, 8 and 9 across every reader: one sample-value policy (inf and impossible
values refused, NaN kept only where a format means "missing"), damaged files of a known format reported as damaged,
special files refused at once, and valid-but-unusual files read with a note. Fixtures are built in the tests."""

from __future__ import annotations

import io
import os
import socket
import struct
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from inertia.core.errors import FileFormatError, InertiaWarning
from inertia.core.units import physical_limit
from inertia.io._checks import check_channels, check_samples
from inertia.io._sniff import head_bytes, read_bytes
from inertia.io.open import describe_file, detect_format, open_recording


def _refused(fn, *args, match: str, **kw) -> FileFormatError:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        with pytest.raises(FileFormatError, match=match) as ei:
            fn(*args, **kw)
    assert "no reader recognises" not in str(ei.value)
    return ei.value


# ---- 7: the value policy ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("values", "unit", "missing", "where", "match"), [
    ([[0.0, 1.0, 2.0], [0.0, np.inf, 0.0]], "rad/s", False, (1, None), r"sample 1, component 1 is inf"),
    ([[0.0, 1.0, 2.0], [0.0, -np.inf, 0.0]], "m", True, (1, None), r"is -inf; expected a finite number \(a missing"),
    ([1.0, 2.0, np.nan, 3.0], "m/s^2", False, (2, None), r"sample 2 is NaN; expected a number"),
    ([1.0, 1.2e34, 3.0], "mm", True, (1, None), r"1\.2e\+34 mm, beyond what it can physically be"),
    ([[0.0, 2e5, 0.0]], "g", False, (0, None), r"200000 g, beyond"),  # 2e5 g > 1e4 m/s^2
    ([5.0, -1e30], "dBm", True, (1, None), r"-1e\+30 dBm"),
    ([0.1, 0.2, 9.9e9], "deg/s", False, (2, 12), r"sample 2 is 9\.9e\+09 deg/s"),
])
def test_check_samples_refuses_inf_nan_and_impossible_values(values, unit, missing, where, match):
    first_line = None if where[1] is None else where[1] - where[0]
    with pytest.raises(FileFormatError, match=match) as ei:
        check_samples("f.bin", "chan", np.asarray(values), unit, missing=missing, first_line=first_line)
    assert ei.value.field == "chan" and ei.value.path == "f.bin" and ei.value.line == where[1]


def test_check_samples_keeps_missing_nan_and_counts_it():
    v = np.array([[1.0, np.nan], [np.nan, np.nan], [2.0, 3.0]])
    assert check_samples("f", "c", v, "m", missing=True) == 2
    assert check_samples("f", "c", np.full(4, 5e3), "uT") == 0  # 5 mT: a magnetometer at saturation
    assert check_samples("f", "c", np.full(3, 1e14), "a.u.") == 0  # no physical unit: bounded far above raw counts
    assert physical_limit("1") == 1e15 and physical_limit("cm") == pytest.approx(1e10)


def test_check_channels_notes_missing_once(tmp_path):
    from inertia.core.stream import Channel
    from inertia.io._quirks import Quirks

    chans = {"a.pos": Channel(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), "m", "world", kind="pos"),
             "b.pos": Channel(np.array([[np.nan, 0, 0], [np.nan, 0, 0]]), "m", "world", kind="pos"),
             "c.acc": Channel(np.zeros((2, 3)), "m/s^2", "sensor", kind="acc")}
    quirks = Quirks(tmp_path / "x")
    with pytest.warns(InertiaWarning, match=r"x: NaN \(missing\) samples kept in 2 channel\(s\): a\.pos 1, b\.pos 2"):
        counts = check_channels(tmp_path / "x", chans, missing=True, quirks=quirks)
    assert counts == {"a.pos": 1, "b.pos": 2, "c.acc": 0} and len(quirks) == 1
    with pytest.raises(FileFormatError, match="sample 1, component 0 is NaN") as ei:
        check_channels(tmp_path / "x", chans, missing={"b.pos"})
    assert ei.value.field == "a.pos"


def test_broad_inf_gyroscope_refused_and_nan_reference_noted(tmp_path):
    from tests.io.test_broad import _fields, _write

    gyr = _fields()["imu_gyr"]
    gyr[7, 2] = np.inf
    err = _refused(__import__("inertia.io.broad", fromlist=["x"]).read_broad_trial, _write(tmp_path, imu_gyr=gyr),
                   match="sample 7, component 2 is inf")
    assert err.field == "imu_gyr"
    acc = _fields()["imu_acc"]
    acc[3, 0] = np.nan  # the IMU has no missing samples in BROAD
    assert _refused(open_recording, _write(tmp_path, "02_undisturbed_x.mat", imu_acc=acc), match="is NaN").field \
        == "imu_acc"
    pos = _fields()["opt_pos"]
    pos[0:4] = np.nan  # untracked: the format's missing sample
    from inertia.io.broad import read_broad_trial

    with pytest.warns(InertiaWarning, match=r"opt_quat 2, opt_pos 4"):
        s = read_broad_trial(_write(tmp_path, "03_undisturbed_x.mat", opt_pos=pos))
    assert np.isnan(s["opt.pos"][:4]).all() and any("opt_pos 4" in q for q in s.metadata["quirks"])
    pos[0:4] = 0.0
    pos[9, 1] = 3e20  # a flipped exponent byte
    assert _refused(read_broad_trial, _write(tmp_path, "04_undisturbed_x.mat", opt_pos=pos),
                    match=r"sample 9, component 1 is 3e\+20 m, beyond").field == "opt_pos"


def test_qmt_inf_and_nan_refused(tmp_path):
    from inertia.io.qmt import read_qmt_fullbody
    from tests.io.test_qmt import _content, _write

    for field, value in (("gyr", np.inf), ("acc", np.nan), ("acc", -5e6)):
        c = _content()
        c["hand_left"][field][4, 1] = value
        err = _refused(read_qmt_fullbody, _write(tmp_path / f"{field}{value}.mat", c), match="sample 4, component 1")
        assert err.field == f"hand_left.{field}"


def _c3d(tmp_path, name="walk.c3d", n=8, value=None, at=(3, 1, 2)):
    from tests.io.test_c3d import write_c3d

    xyz = np.random.default_rng(3).normal(size=(n, 2, 3)) * 500.0
    if value is not None:
        xyz[at] = value
    return write_c3d(tmp_path / name, xyz, ["LASI", "RASI"])


def test_c3d_positions_beyond_physical_refused(tmp_path):
    pytest.importorskip("ezc3d")
    from inertia.io.c3d import read_c3d

    err = _refused(read_c3d, _c3d(tmp_path, value=1e34), match=r"sample 3, component 2 is 1e\+31 m, beyond")
    assert err.field == "POINT:RASI"
    # the same by flipping the exponent byte of one stored float32 of a valid file
    good = _c3d(tmp_path, "good.c3d")
    raw = bytearray(good.read_bytes())
    start = (struct.unpack_from("<H", raw, 16)[0] - 1) * 512  # header word 9: first block of the data section
    raw[start + 3] = 0x7A  # frame 0, marker 0, x: sign/exponent byte -> about 1e35 mm
    bad = tmp_path / "flipped.c3d"
    bad.write_bytes(bytes(raw))
    assert _refused(open_recording, bad, match="sample 0, component 0 is .* m, beyond").field == "POINT:LASI"


def _xdf(values, *, fmt="float32", unit="deg/s", srate=100):
    from tests.io.test_xdf import file_header, samples, stream_header

    chans = [{"label": f"g{a}", "unit": unit, "type": "GYR"} for a in "xyz"]
    t = 1.0 + np.arange(len(values)) / srate
    return (b"XDF:" + file_header() + stream_header(1, "imu", "IMU", 3, srate, fmt, chans)
            + samples(1, fmt, t, values))


def test_xdf_inf_and_impossible_refused_nan_noted(tmp_path):
    pytest.importorskip("pyxdf")
    from inertia.io.xdf import read_xdf

    rows = [[1.0, 2.0, 3.0]] * 6
    for k, (value, match) in enumerate(((np.inf, "sample 4, component 0 is inf"),
                                        (3e37, r"sample 4, component 0 is .*e\+35 rad/s, beyond"))):
        p = tmp_path / f"bad{k}.xdf"
        p.write_bytes(_xdf([*rows[:4], [value, 0.0, 0.0], rows[5]]))
        assert _refused(read_xdf, p, match=match).field == "imu.gyr"
    p = tmp_path / "gap.xdf"
    p.write_bytes(_xdf([*rows[:2], [np.nan, np.nan, np.nan], *rows[3:]]))
    with pytest.warns(InertiaWarning, match=r"NaN \(missing\) samples kept in 1 channel\(s\): imu\.gyr 1"):
        s = read_xdf(p)["imu"]
    assert np.isnan(s["imu.gyr"][2]).all() and s.n == 6 and any("imu.gyr 1" in q for q in s.metadata["quirks"])


def test_text_readers_refuse_impossible_values_with_line(tmp_path):
    from inertia.io.movella_dot import read_movella_dot_csv
    from inertia.io.repoimu import read_repoimu
    from tests.io.test_movella_dot import _rows, _write
    from tests.io.test_repoimu import rows, write

    r = _rows()
    r[3][7, 1] = 4e9  # Gyr_Y of data row 8 in deg/s
    err = _refused(read_movella_dot_csv, _write(tmp_path / "a" / "femur.csv", r), match=r"4e\+09 deg/s, beyond")
    assert err.field == "Gyr_Y" and err.line == 12 + 1 + 7  # 11 preamble lines, the header, then row 8
    data = rows()
    data[4] = data[4].replace(";9.8;", ";inf;", 1)  # repoimu's own parser read inf before
    err = _refused(read_repoimu, write(tmp_path / "TStick_Test01_Trial1.csv", data), match="is inf")
    assert (err.field, err.line) == ("acc.z", 7)
    data = rows()
    data[2] = data[2].replace(";-0.3;", ";nan;", 1)
    err = _refused(read_repoimu, write(tmp_path / "TStick_Test01_Trial2.csv", data), match="is NaN")
    assert (err.field, err.line) == ("mag.x", 5)


def test_hapt_uji_tabular_opportunity_values(tmp_path):
    from inertia.io.hapt import read_hapt_recording
    from inertia.io.tabular import ColumnMapping, read_imu_table
    from inertia.io.ujiindoorloc import read_ujiindoorloc
    from tests.io.test_ujiindoorloc import _csv

    acc = tmp_path / "acc_exp01_user01.txt"
    acc.write_text("\n".join("0.1 0.2 1.0" for _ in range(5)) + "\n")
    gyro = tmp_path / "gyro_exp01_user01.txt"
    gyro.write_text("0 0 0\n0 NaN 0\n0 0 0\n0 0 0\n0 0 0\n")
    err = _refused(read_hapt_recording, acc, match="sample 1, component 1 is NaN")
    assert err.path == str(gyro) and err.line == 2  # names the gyro file, not the acc file

    csv = tmp_path / "imu.csv"
    csv.write_text("t,ax,ay,az\n0,0,0,9.8\n0.01,0,1e12,9.8\n0.02,,0,9.8\n")
    m = ColumnMapping({"imu.acc": (("ax", "ay", "az"), "m/s^2", "acc")}, time_column="t")
    err = _refused(read_imu_table, csv, m, match=r"sample 1, component 1 is 1e\+12 m/s\^2")
    assert (err.field, err.line) == ("imu.acc", 3)
    csv.write_text("t,ax,ay,az\n0,0,0,9.8\n0.01,0,1,9.8\n0.02,,0,9.8\n")
    with pytest.warns(InertiaWarning, match=r"imu\.acc 1"):
        s = read_imu_table(csv, m)
    assert np.isnan(s["imu.acc"][2, 0]) and s.metadata["quirks"]

    text = _csv([[-50, 100, 100, 100, 100, 100, -7600.0, 4864900.0, 1, 0, 1, 1, 1, 1, 1371713733]])
    p = tmp_path / "trainingData.csv"
    p.write_text(text.replace("-50,", "-1e30,", 1))
    assert _refused(read_ujiindoorloc, p, match=r"-1e\+30 dBm").field == "RSSI"
    p.write_text(text.replace("4864900.0", "4.8e19"))
    assert _refused(read_ujiindoorloc, p, match=r"4\.8e\+19 m, beyond").field == "LATITUDE"


def test_opportunity_lost_samples_are_noted(tmp_path):
    from inertia.io.opportunity import read_opportunity_dat
    from tests.io.test_opportunity import _column_names_text, _dat_text, _matrix

    (tmp_path / "column_names.txt").write_bytes(_column_names_text().encode())
    m = _matrix()
    dat = tmp_path / "S1-ADL1.dat"
    dat.write_text(_dat_text(m))
    with pytest.warns(InertiaWarning, match=r"NaN \(missing\) samples kept"):
        s = read_opportunity_dat(dat)
    assert any("NaN (missing) samples kept" in q and " 3" in q for q in s.metadata["quirks"])


# ---- 8: a damaged file of a known format is reported as damaged --------------------------------------------------
def _mat_bytes(**variables):
    b = io.BytesIO()
    scipy.io.savemat(b, variables)
    return b.getvalue()


@pytest.mark.parametrize(("name", "content", "match"), [
    ("walk.c3d", b"\x02\x50" + b"\x00" * 100, "512-byte header is truncated"),
    ("walk.c3d", b"not a c3d file at all" * 40, "byte 2 is 0x6f, expected 0x50"),
    ("rec.xdf", b"XDF:" + b"\x01", "truncated chunk 1 length"),
    ("rec.xdf", b"garbage with the right extension", "missing the magic 'XDF:'"),
    ("rec.bin", b"XDF:\x01\x05\x09\x00abc", "the first chunk must be the FileHeader"),  # claimed by its magic bytes
    ("trial.mat", b"garbage garbage garbage", "not a MATLAB 5 file"),
    ("trial.mat", b"\x89HDF\r\n\x1a\n" + b"\x00" * 200, "v7.3"),
    ("trial.mat", _mat_bytes(a=np.ones(30))[:150], "corrupt MATLAB 5 file"),
    ("trial.mat", _mat_bytes(a=np.ones(3)), "not one of the layouts inertia knows.*it holds a"),
    ("05_disturbed_magnet.mat", _mat_bytes(imu_gyr=np.ones((4, 3))), "missing variable 'imu_acc'"),
    ("s01.txt", b"1,2,3\n4,5,6\n", "found 3 comma-separated values, expected 45"),
    ("acc_exp01_user01.txt", b"1 2\n", "found 2 whitespace-separated values, expected 3"),
    ("TStick_Test01_Trial1.csv", b"Time (s);Vicon\n", "expected 2 header lines"),
    ("TStick_Test01_Trial2.csv", b"Time (s);Vicon\nW;X\n1;2\n", "expected the RepoIMU header"),
    ("validationData.csv", b"WAP001,WAP002\n-50,100\n", "unexpected header field"),
])
def test_damaged_file_of_known_format_reports_its_damage(tmp_path, name, content, match):
    p = tmp_path / name
    p.write_bytes(content)
    if name.endswith(".c3d"):
        pytest.importorskip("ezc3d")
    if ".xdf" in name or content.startswith(b"XDF:"):
        pytest.importorskip("pyxdf")
    err = _refused(open_recording, p, match=match)
    assert err.path == str(p)
    _refused(describe_file, p, match=match)


def test_damaged_opportunity_file_without_its_column_names_names_what_is_missing(tmp_path):
    from inertia.core.errors import ValidationError

    p = tmp_path / "S1-Drill.dat"
    p.write_text("1 2 3\n")
    with pytest.raises(ValidationError, match="no column_names.txt beside it"):
        open_recording(p)


@pytest.mark.parametrize("name", ["x.bvh", "x.csv", "x.c3d", "x.xdf", "x.mat", "x.npz", "s01.txt", "x.unknown"])
def test_empty_file_is_reported_empty(tmp_path, name):
    p = tmp_path / name
    p.write_bytes(b"")
    assert _refused(detect_format, p, match=r"empty file \(0 bytes\)").path == str(p)


def test_truncated_copies_of_valid_files_name_the_damage(tmp_path):
    pytest.importorskip("ezc3d")
    pytest.importorskip("pyxdf")
    from tests.io.test_xdf import make_xdf

    good_c3d = _c3d(tmp_path, "good.c3d").read_bytes()
    data_start = (struct.unpack_from("<H", good_c3d, 16)[0] - 1) * 512
    good_xdf = make_xdf()
    # C3D: inside the header, the parameter section and the data (the end of the file is block padding)
    for k, cut in enumerate((300, 700, data_start + 100)):
        p = tmp_path / f"cut{k}.c3d"
        p.write_bytes(good_c3d[:cut])
        _refused(open_recording, p, match="truncated|ends .* early|outside the file")
    for k, frac in enumerate((0.3, 0.6, 0.95)):
        p = tmp_path / f"cut{k}.xdf"
        p.write_bytes(good_xdf[: int(len(good_xdf) * frac)])
        _refused(open_recording, p, match="truncated|declares .* bytes")


# ---- 5: special files are refused at once, never read ----------------------------------------------------------
def _returns_quickly(fn, *args, timeout=10.0):
    """Run fn(*args) in a thread; the result (or the exception) when it returns within ``timeout``."""
    box: dict = {}

    def run():
        try:
            box["value"] = fn(*args)
        except BaseException as exc:  # handed back to the test
            box["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(timeout)
    assert not t.is_alive(), f"{getattr(fn, '__name__', fn)} blocked on {args}"
    return box


def _special_files(tmp_path):
    out = []
    for name in ("fifo.bvh", "fifo.csv", "fifo.c3d", "s01.txt"):
        p = tmp_path / name
        os.mkfifo(p)
        out.append((p, "FIFO"))
    if os.path.exists("/dev/urandom"):
        for name in ("rand.bvh", "rand.xdf", "rand.mat"):
            (tmp_path / name).symlink_to("/dev/urandom")
            out.append((tmp_path / name, "character device.*symbolic link"))
    d = tmp_path / "dir.csv"
    d.mkdir()
    out.append((d, "directory"))
    return out


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs (POSIX)")
def test_fifo_device_directory_refused_by_open_recording(tmp_path):
    for p, kind in _special_files(tmp_path):
        for fn in (open_recording, describe_file, detect_format):
            box = _returns_quickly(fn, p)
            err = box.get("error")
            assert isinstance(err, FileFormatError), (p, box)
            assert "not a regular file" in str(err) and kind.split(".*")[0] in str(err)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs (POSIX)")
def test_fifo_and_device_refused_by_every_reader_open_path(tmp_path):
    from inertia.io._mat import MatFile
    from inertia.io.c3d import read_c3d
    from inertia.io.dsads import read_dsads_segment
    from inertia.io.repoimu import read_repoimu
    from inertia.io.tabular import ColumnMapping, read_imu_table
    from inertia.io.xdf import read_xdf

    mapping = ColumnMapping({"a.acc": ("ax", "m/s^2", "acc")}, rate=10.0)
    readers = [read_bytes, read_c3d, read_xdf, read_dsads_segment, read_repoimu, MatFile.load,
               lambda p: read_imu_table(p, mapping),
               lambda p: read_imu_table(p.with_name(p.name + ".parquet"), mapping)]
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    os.mkfifo(tmp_path / "pipe.csv.parquet")
    specials = [fifo]
    if os.path.exists("/dev/urandom"):
        (tmp_path / "rand.csv").symlink_to("/dev/urandom")
        os.symlink("/dev/urandom", tmp_path / "rand.csv.parquet")
        specials.append(tmp_path / "rand.csv")
    for p in specials:
        assert _returns_quickly(head_bytes, p, 16)["value"] is None
        for read in readers:
            err = _returns_quickly(read, p).get("error")
            assert isinstance(err, FileFormatError) and "not a regular file" in str(err), (read, p, err)


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="needs Unix sockets")
def test_socket_refused(tmp_path):
    p = tmp_path / "s.xdf"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(p))
        _refused(open_recording, p, match="not a regular file: it is a socket")
        _refused(read_bytes, p, match="socket")


# ---- 9: lenient with valid files of unusual content --------------------------------------------------------------
def _ezc3d_file(tmp_path, name, edit):
    ezc3d = pytest.importorskip("ezc3d")
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [50.0]
    c["parameters"]["POINT"]["LABELS"]["value"] = ("A", "B")
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.ones((4, 2, 6))
    pts[:3] = np.arange(36).reshape(3, 2, 6)
    c["data"]["points"] = pts
    edit(c)
    c.write(str(tmp_path / name))
    return tmp_path / name


@pytest.mark.parametrize(("edit", "quirk"), [
    # ezc3d's own writer stores FORCE_PLATFORM:USED as a float: equipment this reader does not use
    (lambda c: c.add_parameter("FORCE_PLATFORM", "USED", [1]), "FORCE_PLATFORM:USED stored as a float"),
    (lambda c: (c.add_parameter("FORCE_PLATFORM", "USED", [2]), c.add_parameter("FORCE_PLATFORM", "CORNERS",
                                                                                 np.zeros((3, 4, 2)).tolist())),
     "FORCE_PLATFORM:USED stored as a float"),
    (lambda c: c.add_parameter("EVENT", "TIMES", np.zeros((2, 0)).tolist()), None),  # an empty dimension
    (lambda c: c.add_parameter("EXTRA", "EMPTY", []), None),
    (lambda c: (c.add_parameter("SUBJECTS", "NAMES", ["a", "b"]), c.add_parameter("SUBJECTS", "USED", [1])), None),
])
def test_valid_c3d_with_unusual_parameters_is_read(tmp_path, edit, quirk):
    import ezc3d

    from inertia.io.c3d import read_c3d

    p = _ezc3d_file(tmp_path, "odd.c3d", edit)
    assert np.shape(ezc3d.c3d(str(p))["data"]["points"]) == (4, 2, 6)  # the reference library reads it
    m = read_c3d(p)
    assert m.labels == ("A", "B") and m.n_frames == 6
    np.testing.assert_allclose(m.positions[:, 0, 0], np.arange(6) / 1000.0)
    assert (quirk is None and m.metadata["quirks"] == []) or any(quirk in q for q in m.metadata["quirks"])


def test_xdf_empty_irregular_and_marker_streams_are_read_and_described(tmp_path):
    pytest.importorskip("pyxdf")
    from inertia.io.xdf import read_xdf
    from tests.io.test_xdf import file_header, footer, samples, stream_header

    data = (b"XDF:" + file_header()
            + stream_header(1, "imu", "IMU", 3, 100, "float32") + footer(1, 0, 0, 0)
            + stream_header(2, "events", "Markers", 1, 0, "string")
            + stream_header(3, "quiet", "Markers", 1, 0, "string") + footer(3, 0, 0, 0)
            + stream_header(4, "battery", "Battery", 1, 0, "double64")
            + samples(2, "string", [1.0, 1.5, 1.5], [["go"], ["stop"], ["beep"]])
            + samples(4, "double64", [1.0, 1.2, 1.7], [[3.9], [3.8], [3.7]]))
    p = tmp_path / "odd.xdf"
    p.write_bytes(data)
    with pytest.warns(InertiaWarning) as rec:
        r = read_xdf(p)
    msgs = " ".join(str(w.message) for w in rec)
    assert "stream 'imu' holds no samples" in msgs and "stream 'quiet' holds no samples" in msgs
    assert r["imu"].n == 0 and r["quiet"].n == 0 and r["events"].n == 2 and r["battery"].n == 3
    assert any("no samples" in q for q in r["imu"].metadata["quirks"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        d = describe_file(p)["streams"]
    assert {k: v["kind"] for k, v in d.items()} == {"imu": "empty", "events": "markers", "quiet": "empty",
                                                   "battery": "irregular"}
    assert d["events"]["n_markers"] == 3 and d["events"]["samples"] == 2 and d["quiet"]["n_markers"] == 0
    assert d["battery"]["n_channels"] == 1 and d["battery"]["duration_s"] == pytest.approx(0.7)
    assert d["events"]["rate_hz"] is None and "rate_note" in d["events"]["metadata"]


def test_inertia_info_describes_every_stream_kind(tmp_path):
    pytest.importorskip("pyxdf")
    pytest.importorskip("ezc3d")
    from inertia.cli import info
    from inertia.cli.main import console
    from tests.io.test_xdf import file_header, footer, samples, stream_header

    p = tmp_path / "odd.xdf"
    p.write_bytes(b"XDF:" + file_header() + stream_header(1, "imu", "IMU", 3, 100, "float32") + footer(1, 0, 0, 0)
                  + stream_header(2, "events", "Markers", 1, 0, "string")
                  + samples(2, "string", [1.0], [["go"]])
                  + stream_header(3, "bat", "Battery", 1, 0, "double64") + samples(3, "double64", [1.0], [[3.0]]))
    c3d = _ezc3d_file(tmp_path, "fp.c3d", lambda c: c.add_parameter("FORCE_PLATFORM", "USED", [1]))
    width = console.width
    console.width = 400  # one line per stream, whatever the terminal
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InertiaWarning)
            with console.capture() as cap:
                info.run(p, json_out=False)
                info.run(c3d, json_out=False)
    finally:
        console.width = width
    out = cap.get()
    assert "[imu]: empty stream, 0 samples, 1 channels, 100 Hz, 0.000 s" in out
    assert "[events]: marker stream, 1 samples, 1 channels, 1 markers, irregular (no rate), 0.000 s" in out
    assert "[bat]: irregular stream, 1 samples, 1 channels, irregular (no rate), 0.000 s" in out
    assert "[stream]: regular stream, 6 samples, 2 channels, 2 markers, 50 Hz, 0.120 s" in out
    assert "note: FORCE_PLATFORM:USED stored as a float" in out and "note: stream 'imu' holds no samples" in out


@pytest.mark.parametrize("compress", [False, True])
def test_scipy_written_mat_files_pass_the_structure_check(compress):
    import scipy.sparse

    from inertia.io._mat import check_mat5_structure

    variables = {"empty": np.zeros((0, 3)), "cell": np.array([np.arange(3), "txt", np.zeros((0,))], dtype=object),
                 "st": {"a": 1, "b": np.zeros((2, 0)), "c": "x", "d": {"e": {"f": np.ones(2)}}}, "es": {},
                 "sa": np.array([(1, 2), (3, 4)], dtype=[("a", object), ("b", object)]),
                 "sp": scipy.sparse.csc_matrix(np.eye(3)), "z": np.array([1 + 2j, 3j]), "b": np.array([True]),
                 "i8": np.arange(3, dtype=np.int8), "u64": np.arange(3, dtype=np.uint64), "s": "", "u": "héllo ☃"}
    b = io.BytesIO()
    scipy.io.savemat(b, variables, do_compression=compress)
    assert check_mat5_structure(b.getvalue()) is None
    assert set(scipy.io.loadmat(io.BytesIO(b.getvalue()))) >= set(variables)


def test_broad_with_extra_scipy_variables_is_read(tmp_path):
    from inertia.io.broad import read_broad_trial
    from tests.io.test_broad import _fields

    d = _fields()
    d.update(notes=np.array(["a", "bb"], dtype=object), calib={"R": np.eye(3), "name": "lab"}, empty=np.zeros((0,)))
    p = tmp_path / "06_undisturbed_extra.mat"
    scipy.io.savemat(p, d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)  # the reference NaN of _fields is noted
        s = read_broad_trial(p)
    assert s.n == 50 and np.allclose(s["imu.gyr"], d["imu_gyr"])
    assert Path(s.metadata["source"]) == p
