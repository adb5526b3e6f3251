"""Motion.from_bvh on small synthetic files: unit/axis conversion, channel order, labels, bad input."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inertia.body import Motion, example_motion
from inertia.core import rotations as rot
from inertia.core.errors import InertiaWarning, ValidationError
from inertia.io.bvh import read_bvh
from tests.body.test_reference import bvh_joint_positions
from tests.io.test_bvh import SIX_CH, THREE_CH


def _write(tmp_path: Path, text: str, name: str = "x.bvh") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_units_and_axes(tmp_path):
    text = THREE_CH.replace(" nan ", " 0 ")
    m = Motion.from_bvh(_write(tmp_path, text))
    assert m.n_frames == 3 and m.n_segments == 4 and m.rate == 30.0
    np.testing.assert_allclose(m.time, [0, 1 / 30, 2 / 30])
    # frame 0: all rotations 0, root at (0, 90, 0) cm Y-up -> (0, 0, 0.9) m Z-up; Spine 10 cm up -> +0.1 m in z
    np.testing.assert_allclose(m.positions[0, 0], [0, 0, 0.9], atol=1e-12)
    np.testing.assert_allclose(m.positions[0, 1], [0, 0, 1.0], atol=1e-12)
    np.testing.assert_allclose(m.positions[0, 3], [0.08, 0, 0.9], atol=1e-12)
    np.testing.assert_allclose(m.skeleton.offsets[1], [0, 0, 0.1])
    np.testing.assert_allclose(m.skeleton.end_offsets[3], [0, 0, -0.4])
    np.testing.assert_allclose(rot.angle_between(m.orientations[0], rot.identity(4)), 0, atol=1e-12)
    # BVH z (toward the viewer) becomes world -y: root moves along BVH x only here
    np.testing.assert_allclose(m.positions[2, 0], [0.02, 0, 0.91], atol=1e-12)
    # frame 1: root Zrotation 10 deg (about BVH z = world -y)
    q = m.orientations[1, 0]
    np.testing.assert_allclose(rot.angle_between(q, rot.from_axis_angle([0, -1, 0], np.deg2rad(10))), 0,
                               atol=1e-12)
    np.testing.assert_allclose(m.positions, bvh_joint_positions(read_bvh(_write(tmp_path, text)))[0], atol=1e-12)
    assert m.translations is None  # only the root has position channels
    assert m.labels == {}
    assert m.segment_index("LeftUpLeg") == 3 and m.segment_index("thigh_left") == 3
    assert m.skeleton.aliases["pelvis"] == "Hips"


def test_channel_order_is_file_order(tmp_path, rng):
    """Random angles in three files with different channel orders match the scipy reference in each order."""
    base = THREE_CH.replace(" nan ", " 0 ")
    lines = base.splitlines()
    head = lines[: lines.index("MOTION") + 3]
    ang = rng.uniform(-90, 90, (3, 15))
    ang[:, :3] = rng.uniform(-50, 50, (3, 3))
    for order in ("Zrotation Xrotation Yrotation", "Xrotation Yrotation Zrotation", "Yrotation Zrotation Xrotation"):
        h = "\n".join(head).replace("Zrotation Xrotation Yrotation", order)
        text = h + "\n" + "\n".join(" ".join(f"{v:.6f}" for v in row) for row in ang) + "\n"
        p = _write(tmp_path, text, f"{order[0]}.bvh")
        m = Motion.from_bvh(p)
        ref = bvh_joint_positions(read_bvh(p))[0]
        np.testing.assert_allclose(m.positions, ref, atol=1e-12)


def test_six_channel_joints_use_position_channels(tmp_path):
    m = Motion.from_bvh(_write(tmp_path, SIX_CH))
    assert m.translations is not None
    # Hips moves 0.5 cm along BVH x between frames via its position channel
    np.testing.assert_allclose(m.positions[1, 1] - m.positions[0, 1], [0.005, 0, 0], atol=1e-12)
    np.testing.assert_allclose(m.forward_kinematics(), m.positions, atol=1e-15)
    assert "End Site offset 0" in " ".join(m.metadata["quirks"])


def test_nan_frames_warn_and_stay_nan(tmp_path):
    with pytest.warns(InertiaWarning, match="1 of 3 frames hold NaN"):
        m = Motion.from_bvh(_write(tmp_path, THREE_CH))
    assert m.valid().tolist() == [True, True, False]
    # the NaN sits in Head's Xrotation: Head's own orientation is NaN, its position (set by Spine) is not
    assert np.isnan(m.orientations[2, 2]).all()
    assert np.isfinite(m.positions[2, :]).all()
    assert np.isfinite(m.orientations[2, [0, 1, 3]]).all()


def test_missing_end_site_fallback(tmp_path):
    text = THREE_CH.replace(" nan ", " 0 ").replace("      End Site\n      {\n        OFFSET 0 5 0\n      }\n", "")
    m = Motion.from_bvh(_write(tmp_path, text))
    assert np.isnan(m.skeleton.end_offsets[2]).all()
    assert "without End Site ['Head']" in " ".join(m.metadata["quirks"])


def test_motion_validation_and_access():
    m = example_motion(10)
    assert m.position("hand_left").shape == (10, 3) and m.orientation("pelvis").shape == (10, 4)
    s = m.slice(2, 5)
    assert s.n_frames == 3 and s.time[0] == pytest.approx(2 / 30)
    assert m.duration == pytest.approx(10 / 30)
    with pytest.raises(ValidationError, match="orientations"):
        Motion(m.skeleton, 30.0, np.zeros((3, 2, 4)), np.zeros((3, 2, 3)))
    with pytest.raises(ValidationError, match="rate"):
        Motion(m.skeleton, 0.0, m.orientations, m.positions)
    with pytest.raises(ValidationError, match="increasing"):
        Motion(m.skeleton, 30.0, m.orientations, m.positions, time=np.zeros(10))
    np.testing.assert_allclose(m.forward_kinematics(), m.positions, atol=1e-12)
    np.testing.assert_allclose(m.pose_positions()[:, 0], 0)
    np.testing.assert_allclose(rot.angle_between(
        m.local_rotations()[:, 1], rot.relative(m.orientations[:, 1], m.orientations[:, 0])), 0, atol=1e-12)


def test_example_motion_is_a_plausible_body():
    m = example_motion(30)
    z = m.positions[..., 2]
    assert 1.4 < z[:, m.segment_index("head")].min() and z.min() > 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m.pose_shape()


def test_to_stream_and_save_load(tmp_path):
    from inertia.body.motion import read_bvh_streams

    m = example_motion(12)
    s = m.to_stream()
    assert s.rate == 30.0 and s.channels["hand_left.pos"].unit == "m" and s.channels["pelvis.quat"].kind == "quat"
    np.testing.assert_allclose(s.channels["hand_left.pos"].data, m.position("hand_left"))
    m2 = Motion.load(m.save(tmp_path / "m.npz"))
    np.testing.assert_allclose(m2.positions, m.positions)
    np.testing.assert_allclose(m2.orientations, m.orientations)
    assert m2.labels == m.labels and m2.skeleton.aliases == m.skeleton.aliases
    src = tmp_path / "six.bvh"
    src.write_text(SIX_CH)
    st = read_bvh_streams(src)["motion"]
    assert "Hips.pos" in st.channels and st.metadata["format"] == "bvh"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pos=st.floats(0, 1), token=st.sampled_from(["nan", "1e999", "-1e308", "0", "360000", "-0"]))
def test_fuzz_values_into_motion(pos, token):
    """Any value a BVH parses to gives a Motion (NaN/inf kept as NaN downstream, warned) or an InertiaError."""
    from inertia.core.errors import InertiaError
    from inertia.io.bvh import parse_bvh

    toks = THREE_CH.replace(" nan ", " 0 ").split(" ")
    i = int(pos * (len(toks) - 1))
    toks[i] = token + ("\n" if toks[i].endswith("\n") else "")
    try:
        d = parse_bvh(" ".join(toks))
    except InertiaError:
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        warnings.simplefilter("ignore", RuntimeWarning)  # overflow of absurd values such as 1e308 (stays inf/NaN)
        try:
            m = Motion.from_bvh_data(d)
        except InertiaError:
            return
    assert m.positions.shape == (d.n_frames, d.n_joints, 3)


def test_labels_are_the_callers(tmp_path):
    """The body model reads no dataset's naming: labels are attached as given (Bandai's: inertia.datasets.bandai)."""
    p = _write(tmp_path, THREE_CH.replace(" nan ", " 0 "), "dataset-1_walk_normal_001.bvh")
    p.with_suffix(".json").write_text(json.dumps({"content": 1, "style": 1}))
    assert Motion.from_bvh(p).labels == {}
    assert Motion.from_bvh(p, labels={"task": "walk"}).labels == {"task": "walk"}


def test_nan_position_channel_is_not_filled(tmp_path):
    text = SIX_CH.replace("1.5 93 -4 90 0 10", "nan 93 -4 90 0 10")
    with pytest.warns(InertiaWarning, match="1 of 2 frames"):
        m = Motion.from_bvh(_write(tmp_path, text))
    assert np.isnan(m.positions[1, 1]).all() and np.isfinite(m.positions[0]).all()
    assert m.valid().tolist() == [True, False]
