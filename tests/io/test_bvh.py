"""BVH reader: hierarchy, channel matrix, End Site, errors with file/line/field, fuzzing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inertia.core.errors import FileFormatError, InertiaError
from inertia.io.bvh import can_read, parse_bvh, read_bvh

# an ordinary BVH: 6 channels at the root, 3 rotations elsewhere, one leaf without End Site is NOT here
THREE_CH = """HIERARCHY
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
Frames: 3
Frame Time: 0.0333333
0 90 0 0 0 0 0 0 0 0 0 0 0 0 0
1 90 0 10 0 0 5 0 0 0 0 0 0 0 30
2 91 0 20 0 0 10 0 0 0 nan 0 0 0 60
"""

# a Bandai-like file: 6 channels everywhere, values on lines split oddly in the hierarchy
SIX_CH = """HIERARCHY
ROOT joint_Root
{ OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Hips
  {
    OFFSET 1 93 -4
    CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
    End Site
    { OFFSET 0 0 0 }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 0 0 0 0 0 1 93 -4 90 0 0
0 0 0 0 0 0 1.5 93 -4 90 0 10
"""


def _write(tmp_path: Path, text: str, name: str = "x.bvh") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_three_channel_file(tmp_path):
    d = read_bvh(_write(tmp_path, THREE_CH))
    assert d.joints == ("Hips", "Spine", "Head", "LeftUpLeg")
    assert d.parents.tolist() == [-1, 0, 1, 0]
    assert d.channels[0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    assert d.channels[1] == ("Zrotation", "Xrotation", "Yrotation")
    assert d.n_channels == 15 and d.frames.shape == (3, 15)
    assert d.channel_start.tolist() == [0, 6, 9, 12]
    np.testing.assert_allclose(d.offsets[2], [0, 20, 0])
    assert set(d.end_sites) == {2, 3}
    np.testing.assert_allclose(d.end_sites[3], [0, -40, 0])
    assert d.frame_time == pytest.approx(0.0333333)
    assert np.isnan(d.frames[2, 10])  # NaN stays NaN
    np.testing.assert_allclose(d.joint_channels("LeftUpLeg")[1], [0, 0, 30])
    assert d.channel_labels[3] == "Hips.Zrotation"
    assert d.metadata["format"] == "bvh" and d.metadata["leaves_without_end_site"] == []


def test_six_channel_file_and_tokens_across_lines(tmp_path):
    d = read_bvh(_write(tmp_path, SIX_CH))
    assert d.joints == ("joint_Root", "Hips")
    assert d.frames.shape == (2, 12)
    np.testing.assert_allclose(d.end_sites[1], [0, 0, 0])


def test_missing_end_site_is_a_documented_fallback(tmp_path):
    text = THREE_CH.replace("      End Site\n      {\n        OFFSET 0 5 0\n      }\n", "")
    d = read_bvh(_write(tmp_path, text))
    assert d.metadata["leaves_without_end_site"] == ["Head"]
    assert 2 not in d.end_sites


def test_can_read(tmp_path):
    assert can_read(_write(tmp_path, THREE_CH))
    assert can_read(_write(tmp_path, THREE_CH, "noext"))
    assert not can_read(_write(tmp_path, "time,acc\n", "a.csv"))
    assert not can_read(tmp_path / "missing.csv")


@pytest.mark.parametrize(
    ("mutate", "line", "field", "match"),
    [
        # frame line with one value missing -> channel count vs frame line mismatch
        (lambda t: t.replace("1 90 0 10 0 0 5 0 0 0 0 0 0 0 30", "1 90 0 10 0 0 5 0 0 0 0 0 0 30"), 34,
         "frame 2", "has 14 values, expected 15"),
        (lambda t: t.replace("1 90 0 10 0 0 5 0 0 0 0 0 0 0 30", "1 90 0 10 0 0 5 0 0 0 0 0 0 0 30 7"), 34,
         "frame 2", "has 16 values"),
        (lambda t: t.replace("0 0 0 30", "0 0 abc 30"), 34, "LeftUpLeg.Xrotation", "non-numeric value 'abc'"),
        (lambda t: t.replace("Frames: 3", "Frames: 5"), 31, "Frames", "Frames: 5 but only 3 line"),
        (lambda t: t.replace("Frames: 3", "Frames: 2"), 35, "Frames", "more frame lines"),
        (lambda t: t.replace("Frames: 3", "Frames: three"), 31, "Frames", "must be an integer"),
        (lambda t: t.replace("Frame Time: 0.0333333", "Frame Time: 0"), 32, "Frame Time", "positive"),
        (lambda t: t.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
                             "CHANNELS 2 Zrotation Xrotation Yrotation\n    JOINT Head"), 9, "CHANNELS",
         "declares 2 channels but lists more"),
        (lambda t: t.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
                             "CHANNELS 3 Zrotation Xrotation\n    JOINT Head"), 10, "CHANNELS",
         "'JOINT' is not a channel name"),
        (lambda t: t.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrot Yrotation\n    End"), 23,
         "CHANNELS", "'Xrot' is not a channel name"),
        (lambda t: t.replace("OFFSET 0 20 0", "OFFSET 0 x 0"), 12, "Head.OFFSET", "expected a number"),
        (lambda t: t.replace("JOINT LeftUpLeg", "JOINT Spine"), 20, None, "duplicate joint name 'Spine'"),
        (lambda t: t.split("MOTION")[0], 29, None, "no 'MOTION' section"),
        (lambda t: t[: t.index("  JOINT LeftUpLeg")], 19, None, "unexpected end of hierarchy"),
        (lambda t: t.replace("HIERARCHY", "HIERARCHIE"), 1, None, "expected 'HIERARCHY'"),
        (lambda t: "", 1, None, "empty file"),
    ],
)
def test_malformed_files_name_file_line_field(tmp_path, mutate, line, field, match):
    p = _write(tmp_path, mutate(THREE_CH))
    with pytest.raises(FileFormatError, match=match) as ei:
        read_bvh(p)
    err = ei.value
    assert err.path == str(p)
    assert err.line == line, str(err)
    assert err.field == field, str(err)


def test_truncated_frame_block_mid_line(tmp_path):
    text = THREE_CH[: THREE_CH.rindex(" nan")]  # the last frame line is cut short
    with pytest.raises(FileFormatError, match="frame 3 has 10 values") as ei:
        read_bvh(_write(tmp_path, text))
    assert ei.value.line == 35


def test_missing_file():
    with pytest.raises(FileFormatError, match="cannot read"):
        read_bvh("/nonexistent/dir/x.bvh")


def test_zero_frames():
    d = parse_bvh(THREE_CH.split("Frames:")[0] + "Frames: 0\nFrame Time: 0.01\n")
    assert d.frames.shape == (0, 15)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    kind=st.sampled_from(["truncate", "flip", "drop", "insert", "token"]),
    pos=st.floats(0, 1),
    byte=st.integers(0, 255),
    token=st.sampled_from(["abc", "nan", "{", "}", "JOINT", "1e999", "-", "CHANNELS", "End", ""]),
)
def test_fuzz_only_file_format_errors(kind, pos, byte, token):
    raw = SIX_CH.encode() if byte % 2 else THREE_CH.encode()
    k = int(pos * (len(raw) - 1))
    if kind == "truncate":
        raw = raw[:k]
    elif kind == "flip":
        raw = raw[:k] + bytes([byte]) + raw[k + 1 :]
    elif kind == "drop":
        toks = raw.split(b" ")
        i = int(pos * (len(toks) - 1))
        raw = b" ".join(toks[:i] + toks[i + 1 :])
    elif kind == "insert":
        raw = raw[:k] + b" 12.5 " + raw[k:]
    else:
        toks = raw.split(b" ")
        i = int(pos * (len(toks) - 1))
        toks[i] = token.encode()
        raw = b" ".join(toks)
    try:
        d = parse_bvh(raw.decode("latin-1"), path="fuzz.bvh")
    except InertiaError:
        return
    assert d.frames.shape == (d.frames.shape[0], d.n_channels)
    assert len(d.parents) == len(d.joints) == len(d.channels) == d.offsets.shape[0]
