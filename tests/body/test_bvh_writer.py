"""BVH export: what is written re-imports identically."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inertia.body import Motion, example_motion
from inertia.body.bvh_motion import bvh_text, write_bvh
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.io.bvh import parse_bvh, read_bvh
from tests.io.test_bvh import SIX_CH, THREE_CH


def _same(a: Motion, b: Motion, tol: float = 1e-9) -> None:
    assert a.skeleton.names == b.skeleton.names
    assert a.skeleton.parents.tolist() == b.skeleton.parents.tolist()
    np.testing.assert_allclose(a.skeleton.offsets, b.skeleton.offsets, atol=tol)
    np.testing.assert_allclose(a.skeleton.end_offsets, b.skeleton.end_offsets, atol=tol)
    assert a.rate == pytest.approx(b.rate, rel=1e-9)
    np.testing.assert_allclose(a.positions, b.positions, atol=tol)
    assert rot.angle_between(a.orientations, b.orientations).max() < tol


def test_example_motion_round_trip(tmp_path):
    m = example_motion(40)
    p = write_bvh(m, tmp_path / "ex.bvh")
    m2 = Motion.from_bvh(p)
    _same(m, m2)
    # the default layout: root 6 channels, others 3, ZXY
    d = read_bvh(p)
    assert d.channels[0] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    assert all(c == ("Zrotation", "Xrotation", "Yrotation") for c in d.channels[1:])
    # forced other Euler order: same motion
    m3 = Motion.from_bvh(write_bvh(m, tmp_path / "xyz.bvh", rotation_order="XYZ"))
    _same(m, m3)
    assert read_bvh(tmp_path / "xyz.bvh").channels[1] == ("Xrotation", "Yrotation", "Zrotation")


def test_source_layout_is_kept(tmp_path):
    src = tmp_path / "six.bvh"
    src.write_text(SIX_CH)
    m = Motion.from_bvh(src)
    m2 = Motion.from_bvh(write_bvh(m, tmp_path / "six_out.bvh"))
    _same(m, m2)
    assert read_bvh(tmp_path / "six_out.bvh").channels == read_bvh(src).channels
    np.testing.assert_allclose(m2.translations, m.translations, atol=1e-9)


def test_moving_joint_gets_position_channels(tmp_path):
    m = example_motion(10)
    tr = np.broadcast_to(m.skeleton.offsets, (10, 15, 3)).copy()
    tr[:, 4, 2] -= np.linspace(0, 0.05, 10)  # a telescoping forearm
    m = replace(m, translations=tr, positions=m.positions)
    m = replace(m, positions=m.forward_kinematics())
    d = parse_bvh(bvh_text(m))
    assert d.channels[4][:3] == ("Xposition", "Yposition", "Zposition") and len(d.channels[3]) == 3
    _same(m, Motion.from_bvh_data(d))


def test_refuses_nan_and_bad_names(tmp_path):
    src = tmp_path / "nan.bvh"
    src.write_text(THREE_CH)
    with pytest.warns(Warning):
        m = Motion.from_bvh(src)
    with pytest.raises(ValidationError, match="NaN"):
        write_bvh(m, tmp_path / "out.bvh")
    ok = m.slice(0, 2)
    _same(ok, Motion.from_bvh(write_bvh(ok, tmp_path / "ok.bvh")))
    ex = example_motion(3)
    bad = replace(ex, skeleton=ex.skeleton.__class__(("left arm",) + ex.skeleton.names[1:], ex.skeleton.parents,
                                                     ex.skeleton.offsets))
    with pytest.raises(ValidationError, match="cannot be a BVH joint name"):
        bvh_text(bad)
    with pytest.raises(ValidationError, match="rotation_order"):
        bvh_text(ex, rotation_order="XXY")
