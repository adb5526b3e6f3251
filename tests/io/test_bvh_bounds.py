"""BVH reader, issue 12 item 3: deep/wide hierarchies in linear time and memory, bounded headers, and every
malformed-structure class named by file, line and field (several instances of each class)."""

from __future__ import annotations

import time
import tracemalloc

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from inertia.core.errors import FileFormatError
from inertia.io.bvh import parse_bvh, read_bvh
from tests.io.test_bvh import THREE_CH

ROOT6 = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
ROT3 = "CHANNELS 3 Zrotation Xrotation Yrotation"


def deep_bvh(n: int, frames: list[list[float]]) -> str:
    """A chain ``j0 -> j1 -> ... -> j{n-1}``, each bone 1 cm along +y, one End Site at the tip."""
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", ROOT6]
    for i in range(1, n):
        lines += [f"JOINT j{i}", "{", "OFFSET 0 1 0", ROT3]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    lines += ["MOTION", f"Frames: {len(frames)}", "Frame Time: 0.01"]
    lines += [" ".join(repr(float(v)) for v in f) for f in frames]
    return "\n".join(lines) + "\n"


def wide_bvh(n: int, n_frames: int = 2) -> str:
    """A root with ``n - 1`` leaf children ``j1 .. j{n-1}``, child ``i`` at offset ``(i, 0, 0)`` cm."""
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", ROOT6]
    for i in range(1, n):
        lines += [f"JOINT j{i}", "{", f"OFFSET {i} 0 0", ROT3, "End Site", "{", "OFFSET 0 1 0", "}", "}"]
    lines += ["}", "MOTION", f"Frames: {n_frames}", "Frame Time: 0.01"]
    n_ch = 6 + 3 * (n - 1)
    lines += [" ".join(["0"] * n_ch)] * n_frames
    return "\n".join(lines) + "\n"


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def test_deep_hierarchy_parses_and_forward_kinematics_matches_scipy():
    from inertia.body.motion import Motion

    n = 5000
    rng = np.random.default_rng(12)
    angles = rng.uniform(-3, 3, size=(n - 1) * 3)
    frames = [[0.0] * (6 + 3 * (n - 1)), [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, *angles]]
    d, seconds = _timed(lambda: parse_bvh(deep_bvh(n, frames)))
    assert d.n_joints == n and d.parents[-1] == n - 2 and d.frames.shape == (2, 6 + 3 * (n - 1))
    assert d.metadata["leaves_without_end_site"] == [] and list(d.end_sites) == [n - 1]
    assert seconds < 10, seconds
    m, seconds = _timed(lambda: Motion.from_bvh_data(d))
    assert seconds < 15, seconds
    # rest pose: joint k is k cm up (Z up in the project's world)
    np.testing.assert_allclose(m.positions[0, :, 2], np.arange(n) * 0.01, atol=1e-9)
    # frame 1 against an independent chain of scipy rotations, in the file's Y-up centimetres
    rg = Rotation.identity()
    p = np.array([1.0, 2.0, 3.0])
    ref = [p]
    for k in range(1, n):
        p = p + rg.apply([0.0, 1.0, 0.0])
        rg = rg * Rotation.from_euler("ZXY", angles[3 * (k - 1) : 3 * k], degrees=True)
        ref.append(p)
    ref_zup = np.array(ref) @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]).T * 0.01
    np.testing.assert_allclose(m.positions[1], ref_zup, atol=1e-9)
    np.testing.assert_allclose(m.forward_kinematics(exact=False)[1], ref_zup, atol=1e-9)


def test_wide_hierarchy_parses_in_linear_time():
    from inertia.body.motion import Motion

    n = 20000
    d, seconds = _timed(lambda: parse_bvh(wide_bvh(n)))
    assert d.n_joints == n and set(d.parents[1:].tolist()) == {0} and len(d.end_sites) == n - 1
    assert seconds < 10, seconds
    m, seconds = _timed(lambda: Motion.from_bvh_data(d))
    assert seconds < 15, seconds
    np.testing.assert_allclose(m.positions[1, 1:, 0], np.arange(1, n) * 0.01, atol=1e-9)
    assert m.skeleton.children(0) == tuple(range(1, n)) and m.skeleton.is_leaf(n - 1)
    assert m.skeleton.index(f"j{n - 1}") == n - 1
    np.testing.assert_allclose(m.skeleton.rest_positions()[1:, 0], np.arange(1, n) * 0.01)


_MEMORY_CHILD = """
import json, resource, sys, warnings
from tests.io.test_bvh_bounds import deep_bvh, wide_bvh
from inertia.io.bvh import parse_bvh
from inertia.body.motion import Motion
warnings.simplefilter("ignore")
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
text = {make}
m = Motion.from_bvh_data(parse_bvh(text))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"mib": (peak - base) / 1024, "n": m.n_segments}}))
"""


@pytest.mark.parametrize(("make", "n"), [("deep_bvh(5000, [[0.0] * 15003] * 2)", 5000), ("wide_bvh(20000)", 20000)])
def test_deep_and_wide_memory_is_bounded(make, n):
    """Peak resident memory of parse + body model in a fresh process (the old dense n x n matrix: 3 GB)."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = _MEMORY_CHILD.format(make=make)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env,
                         cwd=Path(__file__).resolve().parents[2])
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["n"] == n and res["mib"] < 400, res


def test_deep_and_wide_written_back_as_bvh(tmp_path):
    """The BVH writer walks the tree without recursion too, and the file reads back the same."""
    from inertia.body.motion import Motion

    for text, n in ((deep_bvh(3000, [[0.0] * (6 + 3 * 2999)]), 3000), (wide_bvh(5000, 1), 5000)):
        m = Motion.from_bvh_data(parse_bvh(text))
        back = read_bvh(m.to_bvh(tmp_path / "x.bvh"))
        assert back.n_joints == n
        np.testing.assert_array_equal(back.parents, m.skeleton.parents)


@pytest.mark.parametrize("count", ["1000000000000", "10" + "0" * 40, "4"])
def test_frames_count_above_the_lines_present_is_refused_at_once(count):
    text = THREE_CH.replace("Frames: 3", f"Frames: {count}")
    tracemalloc.start()
    try:
        with pytest.raises(FileFormatError, match=f"Frames: {count} but only 3 line") as ei:
            parse_bvh(text, path="big.bvh")
        peak = tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()
    assert peak < 20
    assert (ei.value.line, ei.value.field, ei.value.path) == (31, "Frames", "big.bvh")


@pytest.mark.parametrize(
    ("text", "line", "match"),
    [
        # more frame lines than declared: the first extra line
        (THREE_CH.replace("Frames: 3", "Frames: 1"), 34, "more frame lines than the header's Frames: 1"),
        (THREE_CH + "0 " * 15 + "\n", 36, "more frame lines than the header's Frames: 3"),
        # fewer: blank lines count as lines but not as frames
        (THREE_CH.replace("Frames: 3", "Frames: 4") + "\n", 35, "header says Frames: 4, found 3 frame lines"),
        (THREE_CH.replace("Frames: 3", "Frames: 5") + "\n\n", 35, "header says Frames: 5, found 3 frame lines"),
    ],
)
def test_frame_count_that_disagrees_names_the_line(text, line, match):
    with pytest.raises(FileFormatError, match=match) as ei:
        parse_bvh(text, path="x.bvh")
    assert ei.value.line == line and ei.value.field == "Frames"


@pytest.mark.parametrize("count", ["1000000000000", "7", "-3"])
def test_huge_or_negative_channel_count_is_refused(count):
    text = THREE_CH.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
                            f"CHANNELS {count} Zrotation Xrotation Yrotation\n    JOINT Head")
    with pytest.raises(FileFormatError, match=f"channel count of Spine must be 0..6, found {count}") as ei:
        parse_bvh(text, path="x.bvh")
    assert (ei.value.line, ei.value.field) == (9, "CHANNELS")


def _lines_replaced(old: str, new: str) -> str:
    assert old in THREE_CH
    return THREE_CH.replace(old, new, 1)


@pytest.mark.parametrize(
    ("text", "line", "match"),
    [
        # a missing '{'
        (_lines_replaced("JOINT Spine\n  {\n", "JOINT Spine\n"), 7, "expected '{' opening joint Spine, found 'OFFSET'"),
        (_lines_replaced("End Site\n      {\n", "End Site\n"), 15,
         "expected '{' opening the End Site of Head, found 'OFFSET'"),
        # unbalanced '}': one too many, or one missing
        (_lines_replaced("}\nMOTION", "}\n}\nMOTION"), 30, "unbalanced '}'"),
        (_lines_replaced("    }\n  }\n  JOINT LeftUpLeg", "    }\n  }\n  }\n  JOINT LeftUpLeg"), 21,
         r"unexpected 'JOINT' after the hierarchy \(the '}' at line 20 closed ROOT"),
        (_lines_replaced("  }\n}\nMOTION", "  }\nMOTION"), 29, "unexpected end of hierarchy before MOTION"),
        # an End Site with children or channels
        (_lines_replaced("OFFSET 0 5 0\n", "OFFSET 0 5 0\n JOINT Nose { OFFSET 0 1 0 }\n"), 17,
         "the End Site of Head cannot have children"),
        (_lines_replaced("OFFSET 0 -40 0\n", "OFFSET 0 -40 0\n CHANNELS 1 Zrotation\n"), 27,
         "the End Site of LeftUpLeg cannot have anything but its OFFSET"),
        # duplicate joint names: a sibling, a child named as its ancestor
        (_lines_replaced("JOINT LeftUpLeg", "JOINT Spine"), 20, r"duplicate joint name 'Spine' \(first at line 6\)"),
        (_lines_replaced("JOINT Head", "JOINT Hips"), 10, r"duplicate joint name 'Hips' \(first at line 2\)"),
        # a brace where a joint name belongs
        (_lines_replaced("JOINT Head\n    {", "JOINT {"), 10, "expected a joint name, found '{'"),
    ],
)
def test_structure_errors_name_the_line(text, line, match):
    with pytest.raises(FileFormatError, match=match) as ei:
        parse_bvh(text, path="x.bvh")
    assert ei.value.line == line, str(ei.value)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("0 0 0 0 0 30", "0 0 0 0 0 inf", "LeftUpLeg.Yrotation"),
        ("1 90 0 10", "1 -inf 0 10", "Hips.Yposition"),
        ("0 0 0 0 0 30", "0 0 0 0 0 1e999", "LeftUpLeg.Yrotation"),
    ],
)
def test_infinite_motion_values_are_refused_with_line_and_channel(old, new, field):
    bad = THREE_CH.replace(old, new)
    with pytest.raises(FileFormatError, match=r"infinite value '.*' in frame 2: BVH values must be finite") as ei:
        parse_bvh(bad, path="x.bvh")
    assert (ei.value.line, ei.value.field) == (34, field)
    # the same with a blank line before it (line numbers are lines, not frame indices)
    bad2 = bad.replace("Frame Time: 0.0333333\n", "Frame Time: 0.0333333\n\n")
    with pytest.raises(FileFormatError, match="infinite value") as ei:
        parse_bvh(bad2, path="x.bvh")
    assert ei.value.line == 35


def test_infinite_value_found_on_the_slow_path_too():
    """A file with an inf *and* a later broken line reports the first problem in file order."""
    bad = THREE_CH.replace("0 0 0 0 0 30", "0 0 0 0 0 inf").replace("0 0 nan 0 0 0 60", "0 0 nan 0 0 0")
    with pytest.raises(FileFormatError, match="infinite value 'inf' in frame 2") as ei:
        parse_bvh(bad)
    assert ei.value.line == 34


def test_nan_is_kept_as_a_missing_value():
    d = parse_bvh(THREE_CH.replace("1 90 0 10", "nan 90 0 10"))
    assert np.isnan(d.frames[1, 0]) and np.isnan(d.frames[2, 10]) and np.isfinite(d.frames[0]).all()


@pytest.mark.parametrize(("old", "new", "line", "field"), [
    ("OFFSET 0 20 0", "OFFSET 0 inf 0", 12, "Head.OFFSET"),
    ("OFFSET 8 0 0", "OFFSET nan 0 0", 22, "LeftUpLeg.OFFSET"),
    ("OFFSET 0 -40 0", "OFFSET 0 -1e999 0", 26, "LeftUpLeg/End Site.OFFSET"),
])
def test_non_finite_offsets_are_refused(old, new, line, field):
    with pytest.raises(FileFormatError, match="must be a finite number") as ei:
        parse_bvh(THREE_CH.replace(old, new), path="x.bvh")
    assert (ei.value.line, ei.value.field) == (line, field)


@pytest.mark.parametrize(("value", "field"), [("1,5", "Hips.Xposition"), ("0x10", "Hips.Xposition")])
def test_non_numeric_motion_values(value, field):
    with pytest.raises(FileFormatError, match=f"non-numeric value '{value}' in frame 1") as ei:
        parse_bvh(THREE_CH.replace("0 90 0 0", f"{value} 90 0 0"), path="x.bvh")
    assert (ei.value.line, ei.value.field) == (33, field)
