"""Seed files of the fuzz campaign: one small, valid file per format, built by code (no data files committed).

Each :class:`FormatSpec` says how to build its seed (``{relative path: bytes}``: the file to damage plus the
sibling files its reader looks for), how to read it, whether text mutations apply, and which format-aware
mutations it has (see :mod:`fuzz.mutations`). The builders follow the fixtures of ``tests/io``.
"""

from __future__ import annotations

import io
import struct
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import numpy as np

__all__ = ["SPECS", "FormatSpec", "register"]

Files = dict[str, bytes]


@dataclass(frozen=True)
class FormatSpec:
    """One format of the campaign.

    Attributes
    ----------
    name : the format name of the report (``"bvh"``, ``"npz"``, ...).
    main : relative path of the file the mutations damage (its name carries the format's extension).
    build : ``() -> {relative path: bytes}``, the valid seed (``main`` plus sibling files).
    read : ``(path of main) -> result``, the call under test.
    text : line- and field-level mutations apply (a text format).
    extra : format-aware mutations, names of :data:`fuzz.mutations.EXTRA`.
    """

    name: str
    main: str
    build: Callable[[], Files]
    read: Callable[[Path], Any]
    text: bool = False
    extra: tuple[str, ...] = field(default_factory=tuple)


SPECS: dict[str, FormatSpec] = {}


def register(spec: FormatSpec) -> FormatSpec:
    """Add ``spec`` to :data:`SPECS` (a plugin module's formats, e.g. the self-test's fake readers)."""
    SPECS[spec.name] = spec
    return spec


def open_any(path: Path) -> Any:
    """``inertia.io.open.open_recording`` with every optional reader registered (BVH registers in inertia.body)."""
    import inertia.body  # noqa: F401  (registers the .bvh reader)
    from inertia.io.open import open_recording

    return open_recording(path)


def _through_file(suffix: str, write: Callable[[Path], Any]) -> bytes:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"seed{suffix}"
        write(p)
        return p.read_bytes()


def _savemat(content: dict[str, Any]) -> bytes:
    import scipy.io

    buf = io.BytesIO()
    scipy.io.savemat(buf, content)
    return buf.getvalue()


# ---- MATLAB: BROAD, qmt -------------------------------------------------------------------------------------
def broad_fields(n: int = 50) -> dict[str, Any]:
    """The variables of a BROAD trial file (n samples at 285.7 Hz)."""
    from inertia.io.broad import BROAD_RATE_HZ

    rng = np.random.default_rng(0)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    mov = np.zeros((n, 1), np.uint8)
    mov[10:40] = 1
    return {"imu_gyr": rng.normal(0, 0.5, (n, 3)), "imu_acc": rng.normal(0, 1, (n, 3)) + [0, 0, 9.81],
            "imu_mag": rng.normal(0, 1, (n, 3)) + [10, 20, -40], "opt_quat": q, "opt_pos": rng.normal(size=(n, 3)),
            "movement": mov, "sampling_rate": np.array([[BROAD_RATE_HZ]]), "info": np.array(["synthetic trial"])}


def qmt_content(n: int = 20) -> dict[str, Any]:
    """The variables of qmt's ``full_body_example_data.mat`` (16 segment structs and ``t``)."""
    from inertia.io.qmt import SEGMENTS

    rng = np.random.default_rng(1)
    d: dict[str, Any] = {"t": 40.0 + np.arange(n) / 100.0}
    for k, seg in enumerate(SEGMENTS):
        q = rng.normal(size=(n, 4))
        d[seg] = {"acc": np.full((n, 3), float(k)), "gyr": rng.normal(size=(n, 3)),
                  "quat": q / np.linalg.norm(q, axis=1, keepdims=True)}
    return d


# ---- text formats --------------------------------------------------------------------------------------------
REPOIMU_HEADER = ("Time (s);Vicon Orientation;;;;IMU Acceleration;;;IMU Gyroscope;;;IMU Magnetometer;;;\n"
                  ";W;X;Y;Z;X;Y;Z;X;Y;Z;X;Y;Z;\n")


def _repoimu() -> Files:
    rows = []
    for i in range(20):
        vals = [round(0.08 + i * 0.01, 2), 1, 0, 0, 0, 0.1 * i, 0.2, 9.8, 0.01, -0.02, 0.03 * i, -0.3, 0.2, -0.9]
        rows.append(";".join(f"{v:g}" for v in vals))
    return {"TStick_Test02_Trial1.csv": (REPOIMU_HEADER + "\n".join(rows) + "\n").encode()}


def _movella_dot() -> Files:
    pre = ("sep=,\nDeviceTag:,Femur\nFirmwareVersion:,3.0.0\nAppVersion:,2023.6.0\nSyncStatus:,Synced\n"
           "OutputRate:,60Hz\nFilterProfile:,General\n"
           "Measurement Mode:,Inertial data Mode - Rate Quantities(with mag)\n"
           "StartTime: ,2024-12-09_17:42:07_985 CET\n\u00a9 Movella Technologies B. V. 2005-2024\n\n"
           "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z,Mag_X,Mag_Y,Mag_Z\n")
    rng = np.random.default_rng(0)
    n = 50
    stf = (2**32 - 10 * 16667 + np.arange(n) * 16667) % 2**32
    vals = np.column_stack([rng.normal(0, 0.1, (n, 3)) + [0, 0, 9.81], rng.normal(0, 5.0, (n, 3)),
                            rng.normal(0, 0.5, (n, 3))])
    lines = [f"{i + 1},{stf[i]}," + ",".join(f"{v:.6f}" for v in vals[i]) for i in range(n)]
    return {"knee/femur.csv": (pre + "\n".join(lines) + "\n").encode()}


def _dsads() -> Files:
    rng = np.random.default_rng(0)
    m = rng.normal(size=(125, 45)).round(6)
    for k in range(5):
        m[:, 9 * k + 2] += 9.81
        m[:, 9 * k + 6: 9 * k + 9] *= 0.5
    text = "\n".join(",".join(f"{v:.6g}" for v in row) for row in m) + "\n"
    return {"data/a09/p3/s02.txt": text.encode()}


def _hapt() -> Files:
    from inertia.io.hapt import ACTIVITY_NAMES

    rng = np.random.default_rng(3)

    def table(m: np.ndarray) -> bytes:
        return ("\n".join(" ".join(repr(float(v)) for v in row) for row in m) + "\n").encode()

    return {"RawData/acc_exp01_user01.txt": table(rng.normal(0, 0.01, (200, 3)) + [0.0, 0.0, 1.0]),
            "RawData/gyro_exp01_user01.txt": table(rng.normal(0, 0.1, (200, 3))),
            "RawData/labels.txt": b"1 1 5 11 60\n1 1 7 61 90\n1 1 4 91 150\n2 1 1 1 100\n",
            "activity_labels.txt": "".join(f"{k} {v}\n" for k, v in ACTIVITY_NAMES.items()).encode()}


OPPORTUNITY_COLUMNS = (
    ["MILLISEC"]
    + [f"Accelerometer RKN^ acc{a}; value = round(original_value), unit = milli g" for a in "XYZ"]
    + [f"InertialMeasurementUnit BACK acc{a}; value = round(original_value / 9.8 * 1000), unit = milli g"
       for a in "XYZ"]
    + [f"InertialMeasurementUnit BACK gyro{a}; value = round(original_value * 1000), unit = unknown" for a in "XYZ"]
    + [f"InertialMeasurementUnit BACK Quaternion{k}; value = round(original_value * 1000), unit = none"
       for k in range(1, 5)]
    + [f"LOCATION TAG1 {a}; value = round(original_value), unit = millimetres" for a in "XYZ"]
)


def _opportunity() -> Files:
    cols = OPPORTUNITY_COLUMNS
    lines = ["Data columns:", ""] + [f"Column: {i} {c}" for i, c in enumerate(cols, start=1)]
    lines += ["", "Label columns: ", "", f"Column: {len(cols) + 1} Locomotion", f"Column: {len(cols) + 2} HL_Activity"]
    legend = ("Unique index   -   Track name   -   Label name\r\n\r\n1   -   Locomotion   -   Stand\r\n"
              "2   -   Locomotion   -   Walk\r\n101   -   HL_Activity   -   Relaxing\r\n")
    rng = np.random.default_rng(0)
    n = 60
    m = rng.integers(-2000, 2000, (n, len(cols) + 2)).astype(float)
    m[:, 0] = np.round(np.arange(n) * 1000 / 30) + 1000
    m[:, -2:] = 0
    m[10:20, -2] = 1
    m[5:50, -1] = 101
    m[3:6, 1:4] = np.nan
    dat = "\n".join(" ".join("NaN" if np.isnan(v) else str(int(v)) for v in row) for row in m) + "\n"
    return {"S2-ADL3.dat": dat.encode(), "column_names.txt": "\r\n".join(lines).encode(),
            "label_legend.txt": legend.encode()}


def _ujiindoorloc() -> Files:
    tail = "LONGITUDE,LATITUDE,FLOOR,BUILDINGID,SPACEID,RELATIVEPOSITION,USERID,PHONEID,TIMESTAMP"
    rows = [[100, -45, 100, -104, 0, 100, -7541.2643, 4864920.7782, 2, 1, 106, 2, 2, 23, 1371713733],
            [-80, 100, 100, 100, 100, 100, -7536.6212, 4864934.2232, 0, 0, 1, 1, 11, 13, 1371710683],
            [100, 100, 100, 100, 100, 100, -7400.0, 4864800.5, 4, 2, 0, 0, 0, 0, 1381247836]]
    head = ",".join(f"WAP{i:03d}" for i in range(1, 7)) + "," + tail
    return {"trainingData.csv": (head + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n").encode()}


TABULAR_CSV = ("# logger v1\n# exported today\ntime_ms;ax;ay;az;gx;gy;gz;step\n"
               + "".join(f"{10 * i};{0.01 * i:.2f};0.0;1.0;0;0;90;{i // 10}\n" for i in range(40)))


def tabular_mapping() -> Any:
    """The column mapping the generic-table seed is read with."""
    from inertia.io.tabular import ChannelSpec, ColumnMapping

    return ColumnMapping({"wrist.acc": (("ax", "ay", "az"), "g", "acc"),
                          "wrist.gyr": ChannelSpec(("gx", "gy", "gz"), "deg/s", "gyr"),
                          "wrist.step": ChannelSpec("step", "1", "label", "none")},
                         time_column="time_ms", time_unit="ms", skip_rows=2)


def _read_tabular(path: Path) -> Any:
    from inertia.io.tabular import read_imu_table

    return read_imu_table(path, tabular_mapping())


BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT Head
    {
      OFFSET 0 20 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 5 0
      }
    }
  }
  JOINT LeftUpLeg
  {
    OFFSET 8 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -40 0
    }
  }
}
MOTION
Frames: 4
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0 0 0 0 0 0 0
1 90 0 10 0 0 5 0 0 0 0 0 0 0 30
2 91 0 20 0 0 10 0 0 0 0 0 0 0 60
3 91 0 30 0 0 15 0 0 0 0 0 0 0 90
"""


# ---- binary formats ------------------------------------------------------------------------------------------
def _c3d() -> Files:
    import ezc3d

    rng = np.random.default_rng(0)
    xyz = rng.normal(size=(12, 3, 3)) * 1000.0

    def write(p: Path) -> None:
        c = ezc3d.c3d()
        c["parameters"]["POINT"]["RATE"]["value"] = [100.0]
        c["parameters"]["POINT"]["LABELS"]["value"] = ("LASI", "RASI", "SACR")
        c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
        pts = np.ones((4, 3, 12))
        pts[:3] = np.transpose(xyz, (2, 1, 0))
        c["data"]["points"] = pts
        c.write(str(p))

    return {"trial.c3d": _through_file(".c3d", write)}


_XDF_BOUNDARY = bytes.fromhex("43a546dccbf5410fb30ed5467383cbe4")


def _varlen(n: int) -> bytes:
    return b"\x01" + bytes([n]) if n < 256 else b"\x04" + struct.pack("<I", n)


def _chunk(tag: int, content: bytes) -> bytes:
    body = struct.pack("<H", tag) + content
    return _varlen(len(body)) + body


def _xdf_header(sid: int, name: str, stype: str, nch: int, srate: float | str, fmt: str, units: list[str]) -> bytes:
    chans = "".join(f"<channel><label>{escape(name)}_{i}</label><unit>{u}</unit><type>{stype}</type></channel>"
                    for i, u in enumerate(units))
    xml = (f'<?xml version="1.0"?><info><name>{escape(name)}</name><type>{stype}</type>'
           f"<channel_count>{nch}</channel_count><nominal_srate>{srate}</nominal_srate>"
           f"<channel_format>{fmt}</channel_format><source_id>src{sid}</source_id><created_at>0</created_at>"
           f"<desc><channels>{chans}</channels></desc></info>")
    return _chunk(2, struct.pack("<I", sid) + xml.encode())


def xdf_bytes(n: int = 40, rate: float = 100.0, *, srate: str | None = None, channel_count: int = 6,
              declared_samples: int | None = None, value: tuple[int, int, float] | None = None) -> bytes:
    """An XDF file: a 6-channel float32 IMU stream at ``rate`` (acc in g, gyr in deg/s) and a marker stream.

    The keywords damage it consistently (chunk lengths stay right): ``srate`` is the ``nominal_srate`` text,
    ``channel_count`` the declared channel count, ``declared_samples`` the sample count of the data chunk,
    ``value`` = ``(sample, channel, x)`` overwrites one value.
    """
    t = 10.0 + np.arange(n) / rate
    imu = np.column_stack([np.zeros(n), np.zeros(n), np.ones(n), np.full(n, 90.0), np.zeros(n), np.arange(n)])
    if value is not None:
        imu[value[0], value[1]] = value[2]
    body = struct.pack("<I", 1) + (_varlen(n) if declared_samples is None
                                   else b"\x08" + struct.pack("<Q", declared_samples))
    for k in range(n):
        body += b"\x08" + struct.pack("<d", t[k]) + struct.pack("<6f", *imu[k])
    marks = struct.pack("<I", 2) + _varlen(2)
    for ts, m in ((10.05, b"start"), (10.2, b"stop")):
        marks += b"\x08" + struct.pack("<d", ts) + _varlen(len(m)) + m
    footer = (f'<?xml version="1.0"?><info><first_timestamp>{t[0]}</first_timestamp><last_timestamp>{t[-1]}'
              f"</last_timestamp><sample_count>{n}</sample_count></info>").encode()
    return b"".join([
        b"XDF:", _chunk(1, b'<?xml version="1.0"?><info><version>1.0</version></info>'),
        _xdf_header(1, "IMU", "IMU", channel_count, rate if srate is None else srate, "float32",
                    ["g"] * 3 + ["deg/s"] * 3),
        _xdf_header(2, "Markers", "Markers", 1, 0, "string", [""]),
        _chunk(3, body), _chunk(3, marks), _chunk(5, _XDF_BOUNDARY),
        _chunk(4, struct.pack("<I", 1) + struct.pack("<dd", 10.0, 0.0)),
        _chunk(6, struct.pack("<I", 1) + footer)])


def seed_stream() -> Any:
    """The stream saved as the ``.npz`` / ``.parquet`` seeds: 20 samples at 50 Hz, acc, gyr and a label."""
    from inertia import Channel, SensorStream

    rng = np.random.default_rng(5)
    return SensorStream.regular(50.0, {
        "thigh.acc": Channel(rng.normal(size=(20, 3)) + [0, 0, 9.81], "m/s^2", kind="acc"),
        "thigh.gyr": Channel(rng.normal(size=(20, 3)), "rad/s", kind="gyr"),
        "thigh.step": Channel(np.arange(20) // 5, "1", kind="label"),
    }, metadata={"subject": 3})


def _read_uji(path: Path) -> Any:
    from inertia.io.ujiindoorloc import read_ujiindoorloc

    return read_ujiindoorloc(path)


_TEXT = dict(read=open_any, text=True, extra=("nonfinite", "huge_row", "huge_number", "crlf"))
for _spec in [
    FormatSpec("broad", "01_undisturbed_slow_rotation_A.mat", lambda: {
        "01_undisturbed_slow_rotation_A.mat": _savemat(broad_fields())}, open_any,
        extra=("mat_nonfinite", "mat_bad_rate")),
    FormatSpec("qmt-fullbody", "full_body_example_data.mat", lambda: {
        "full_body_example_data.mat": _savemat(qmt_content())}, open_any, extra=("mat_nonfinite",)),
    FormatSpec("repoimu", "TStick_Test02_Trial1.csv", _repoimu, **_TEXT),
    FormatSpec("movella-dot", "knee/femur.csv", _movella_dot, **_TEXT),
    FormatSpec("dsads", "data/a09/p3/s02.txt", _dsads, **_TEXT),
    FormatSpec("hapt", "RawData/acc_exp01_user01.txt", _hapt, **_TEXT),
    FormatSpec("opportunity", "S2-ADL3.dat", _opportunity, **_TEXT),
    FormatSpec("ujiindoorloc", "trainingData.csv", _ujiindoorloc, read=_read_uji, text=True,
               extra=("nonfinite", "huge_row", "huge_number", "crlf")),
    FormatSpec("c3d", "trial.c3d", _c3d, open_any, extra=("c3d_huge_counts", "c3d_nonfinite")),
    FormatSpec("xdf", "rec.xdf", lambda: {"rec.xdf": xdf_bytes()}, open_any,
               extra=("xdf_huge_channels", "xdf_bad_rate", "xdf_nonfinite", "xdf_huge_count")),
    FormatSpec("npz", "stream.npz", lambda: {"stream.npz": _through_file(".npz", seed_stream().save)}, open_any,
               extra=("npy_renamed", "npz_huge_shape", "npz_bomb", "npz_pickle", "npz_bad_header",
                      "npz_no_channels", "npz_nonfinite")),
    FormatSpec("parquet", "stream.parquet", lambda: {
        "stream.parquet": _through_file(".parquet", seed_stream().save)}, open_any,
        extra=("pq_bad_json", "pq_no_channels", "pq_bad_dtype", "pq_string_time", "pq_huge_shape",
               "pq_nonfinite")),
    FormatSpec("bvh", "walk.bvh", lambda: {"walk.bvh": BVH.encode()}, open_any, text=True,
               extra=("bvh_huge_frames", "bvh_deep", "bvh_wide", "bvh_huge_channels", "nonfinite", "huge_row",
                      "bvh_zero_frame_time", "crlf")),
    FormatSpec("tabular-csv", "log.csv", lambda: {"log.csv": TABULAR_CSV.encode()}, _read_tabular, text=True,
               extra=("nonfinite", "huge_row", "huge_number", "crlf")),
]:
    register(_spec)
