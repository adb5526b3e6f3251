"""``open_recording`` reads the same whatever was imported before: the format table is complete at import of
``inertia.io.open`` (a BVH file is read by ``io`` itself, never registered by importing ``inertia.body``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from inertia.core.errors import FileFormatError, InertiaWarning
from inertia.io.bvh import frame_rate, parse_bvh
from inertia.io.open import FORMATS, describe_file, detect_format, open_recording
from tests.io.test_bvh import SIX_CH, THREE_CH

SRC = str(Path(__file__).resolve().parents[2] / "src")

_PROBE = """
import json, sys, warnings
warnings.simplefilter("ignore")
if sys.argv[2] == "body-first":
    import inertia.body  # noqa: F401
from inertia.io.open import describe_file, open_recording
try:
    streams = open_recording(sys.argv[1])
    out = {"streams": {k: sorted(s.channel_names) for k, s in streams.items()}, "info": describe_file(sys.argv[1])}
except Exception as exc:
    out = {"error": type(exc).__name__, "message": str(exc)}
out["body_imported"] = any(m == "inertia.body" or m.startswith("inertia.body.") for m in sys.modules)
print(json.dumps(out, default=str))
"""


def _probe(path: Path, order: str) -> dict:
    env = {**os.environ, "PYTHONPATH": SRC}
    res = subprocess.run([sys.executable, "-c", _PROBE, str(path), order], capture_output=True, text=True,
                         env=env, timeout=120, check=True)
    return json.loads(res.stdout)


@pytest.mark.parametrize(("name", "text"), [
    ("three.bvh", THREE_CH),
    ("six.BVH", SIX_CH),
    ("no_suffix_motion.txt", THREE_CH),  # found by its HIERARCHY head, not its name
])
def test_a_fresh_process_reads_bvh_without_importing_body(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    fresh, after_body = _probe(p, "fresh"), _probe(p, "body-first")
    assert "error" not in fresh, fresh
    assert fresh["body_imported"] is False
    assert fresh["info"]["format"] == "bvh"
    joints = parse_bvh(text).joints
    assert set(fresh["streams"]["stream"]) >= {f"{j}.rot" for j in joints}
    assert {k: v for k, v in fresh.items() if k != "body_imported"} == \
        {k: v for k, v in after_body.items() if k != "body_imported"}


def test_an_unknown_file_lists_the_same_formats_in_any_process(tmp_path):
    p = tmp_path / "mystery.bin"
    p.write_bytes(b"\x00\x01 not a recording")
    fresh, after_body = _probe(p, "fresh"), _probe(p, "body-first")
    assert fresh["error"] == after_body["error"] == "FileFormatError"
    assert fresh["message"] == after_body["message"]
    assert "known formats: .npz, .parquet, broad," in fresh["message"] and ", bvh," in fresh["message"]


def test_the_table_is_declared_not_registered():
    import inertia.io.open as io_open

    assert ("bvh", "bvh", "read_bvh") in FORMATS
    assert not hasattr(io_open, "register_reader")


def test_a_damaged_bvh_gets_the_readers_error_with_its_line(tmp_path):
    p = tmp_path / "bad.bvh"
    p.write_text(THREE_CH.replace("0 90 0 0 0 0 0 0 0 0 0 0 0 0 0", "0 90 0 0 0"))
    with pytest.raises(FileFormatError, match="frame 1 has 5 values, expected 15") as ei:
        open_recording(p)
    assert ei.value.line == THREE_CH.splitlines().index("0 90 0 0 0 0 0 0 0 0 0 0 0 0 0") + 1
    assert detect_format(p)[0] == "bvh"  # the suffix claims it; reading says what is wrong
    with pytest.raises(FileFormatError, match="truncated hierarchy|expected"):
        q = tmp_path / "cut.bvh"
        q.write_text(THREE_CH[:40])
        describe_file(q)


def test_the_bvh_stream_is_si_in_the_files_axes(tmp_path):
    p = tmp_path / "three.bvh"
    p.write_text(THREE_CH)
    with pytest.warns(InertiaWarning, match=r"three.bvh: NaN \(missing\) samples kept in 1 channel\(s\): Head.rot 1"):
        s = open_recording(p)["stream"]
    assert s.rate == 30.0 and s.n == 3 and s.time[1] == pytest.approx(1 / 30)
    hips_rot, hips_pos = s.channels["Hips.rot"], s.channels["Hips.pos"]
    assert (hips_rot.unit, hips_rot.kind, hips_rot.components, hips_rot.frame) == ("rad", "angle", ("z", "x", "y"),
                                                                                    "world")
    assert (hips_pos.unit, hips_pos.kind, hips_pos.frame) == ("m", "pos", "world")
    np.testing.assert_allclose(hips_pos.data[2], [0.02, 0.91, 0.0])  # cm -> m, axes as in the file (Y up)
    np.testing.assert_allclose(s["Hips.rot"][2], np.radians([20, 0, 0]))
    np.testing.assert_allclose(s["Spine.rot"][2], np.radians([10, 0, 0]))
    np.testing.assert_allclose(s["LeftUpLeg.rot"][2], np.radians([0, 0, 60]))
    assert s.channels["Spine.rot"].frame == "segment" and "Spine.pos" not in s.channels
    assert np.isnan(s["Head.rot"][2, 1]) and not np.isnan(s["Head.rot"][:2]).any()
    assert s.metadata["joints"] == ["Hips", "Spine", "Head", "LeftUpLeg"] and s.metadata["parents"] == [-1, 0, 1, 0]
    assert any("rounded 1/30" in q for q in s.metadata["quirks"])
    info = describe_file(p)
    assert info["format"] == "bvh" and info["streams"]["stream"]["n_channels"] == 5


def test_joint_names_that_cannot_be_channel_names(tmp_path):
    text = (SIX_CH.replace("ROOT joint_Root", "ROOT mixamorig:Root").replace("JOINT Hips", "JOINT mixamorig_Root"))
    p = tmp_path / "mixamo.bvh"
    p.write_text(text)
    s = open_recording(p)["stream"]
    assert sorted(s.channel_names) == ["mixamorig_Root.pos", "mixamorig_Root.rot", "mixamorig_Root_1.pos",
                                       "mixamorig_Root_1.rot"]
    assert s.metadata["joints"] == ["mixamorig:Root", "mixamorig_Root"]
    np.testing.assert_allclose(s["mixamorig_Root_1.pos"][1], [0.015, 0.93, -0.04])


@pytest.mark.parametrize(("frame_time", "rate", "noted"), [
    (0.0333333, 30.0, True), (1 / 30, 30.0, False), (0.01, 100.0, False), (0.008333, 120.0, True),
    (0.03, 1 / 0.03, False), (0.0417, 1 / 0.0417, False),
])
def test_frame_rate_rounds_a_rounded_frame_time_only(frame_time, rate, noted):
    r, note = frame_rate(frame_time)
    assert r == pytest.approx(rate, rel=1e-12) and (note is not None) == noted
    if noted:
        assert f"rate set to {round(rate)} Hz" in note
