"""The whole Bandai-Namco copy of the data home: FK round trip < 1 mm on every file, export re-imports identically,
the labels, and the facts the body model relies on (one hierarchy, constant bone lengths, bones along local x)."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.body import Motion
from inertia.body.naming import BODY_SEGMENTS
from inertia.core import rotations as rot
from inertia.datasets.bandai import read_bandai_motion
from inertia.io.bvh import read_bvh
from tests.body.test_reference import bvh_joint_positions
from tests.conftest import dataset_dir

pytestmark = [pytest.mark.realdata]


def _files():
    d = dataset_dir("bandai-namco-motion")
    files = sorted(d.glob("Bandai-Namco-Research-Motiondataset-*/data/*.bvh"))
    assert files, f"no BVH under {d}"
    return files


def test_one_walk_file_quickly():
    f = next(p for p in _files() if p.name == "dataset-1_walk_normal_001.bvh")
    m = read_bandai_motion(f)
    assert m.n_segments == 22 and m.rate == 30.0
    assert m.labels["content"] == "walk" and m.labels["style"] == "normal" and m.labels["take"] == 1
    assert set(BODY_SEGMENTS) <= set(m.skeleton.aliases)
    ref, _ = bvh_joint_positions(read_bvh(f))
    np.testing.assert_allclose(m.positions, ref, atol=1e-9)
    # Z up: the head is above the pelvis above the feet in every frame
    z = m.positions[..., 2]
    assert np.all(z[:, m.segment_index("head")] > z[:, m.segment_index("pelvis")])
    assert np.all(z[:, m.segment_index("pelvis")] > z[:, m.segment_index("foot_left")])


@pytest.mark.slow
def test_fk_round_trip_every_file():
    """BVH -> (orientations, pelvis position) -> g^FK with the skeleton's constant offsets reproduces the BVH's
    joint positions (independent scipy reference) to < 1 mm on every file; the exact FK (per-frame translation
    channels) to rounding. Also: one hierarchy, constant bone lengths, labels on every file."""
    files = _files()
    first = None
    n_frames = 0
    worst_pose = worst_exact = 0.0
    for f in files:
        d = read_bvh(f)
        m = read_bandai_motion(f)
        if first is None:
            first = d
        assert d.joints == first.joints and d.parents.tolist() == first.parents.tolist(), f.name
        # bone lengths (offsets below Hips) identical across files to 1e-4 cm; directions to 0.05 cm
        np.testing.assert_allclose(np.linalg.norm(d.offsets[2:], axis=1), np.linalg.norm(first.offsets[2:], axis=1),
                                   atol=1e-4, err_msg=f.name)
        np.testing.assert_allclose(d.offsets[2:], first.offsets[2:], atol=0.05, err_msg=f.name)
        ref, _ = bvh_joint_positions(d)
        worst_exact = max(worst_exact, float(np.abs(m.positions - ref).max()))
        pose = m.pose_positions("pelvis") + ref[:, 1:2]  # pelvis-anchored constant-offset FK, placed at the pelvis
        worst_pose = max(worst_pose, float(np.linalg.norm(pose[:, 1:] - ref[:, 1:], axis=2).max()))
        lab = m.labels
        assert {"dataset", "content", "style", "take", "content_id", "style_id"} <= set(lab), f.name
        assert f.stem == f"{lab['dataset']}_{lab['content']}_{lab['style']}_{lab['take']:03d}"
        n_frames += m.n_frames
    print(f"\n{len(files)} files, {n_frames} frames: exact FK max error {worst_exact:.3g} m, "
          f"pose (constant offsets, pelvis-anchored) FK max error {worst_pose:.3g} m")
    assert len(files) == 524 and n_frames == 87531
    assert worst_exact < 1e-9
    assert worst_pose < 1e-3, worst_pose


@pytest.mark.slow
def test_export_reimports_identically(tmp_path):
    """Every 4th file plus the first of each content (all 26 contents): written back and re-read, identical to
    1e-8 m / 1e-8 rad, with the source's channel layout."""
    every = _files()
    firsts = {}
    for f in every:
        firsts.setdefault(f.stem.rsplit("_", 2)[0], f)
    files = sorted(set(every[::4]) | set(firsts.values()))
    contents = set()
    for f in files:
        m = read_bandai_motion(f)
        contents.add((m.labels["dataset"], m.labels["content"]))
        out = m.to_bvh(tmp_path / "out.bvh")
        m2 = Motion.from_bvh(out)
        assert m2.skeleton.names == m.skeleton.names
        assert read_bvh(out).channels == read_bvh(f).channels
        np.testing.assert_allclose(m2.skeleton.offsets, m.skeleton.offsets, atol=1e-9, err_msg=f.name)
        np.testing.assert_allclose(m2.positions, m.positions, atol=1e-8, err_msg=f.name)
        assert rot.angle_between(m2.orientations, m.orientations).max() < 1e-8, f.name
    assert len(contents) == 26, sorted(contents)


@pytest.mark.slow
def test_rotation_order_zxy_keeps_the_feet_still():
    """The channels compose as Z, X, Y (R = Rz Rx Ry): the lower toe's horizontal speed in the dataset-1 walking
    files is smallest with that order, by a wide margin (see benchmarks/kinematics.py --facts for all files)."""
    files = [f for f in _files() if f.name.startswith("dataset-1_walk_")]
    assert len(files) >= 10
    med = {}
    for order in ("ZXY", "ZYX", "XZY", "XYZ", "YXZ", "YZX"):
        speeds = []
        for f in files:
            d = read_bvh(f)
            p, _ = bvh_joint_positions(d, order=order)
            toes = p[:, [d.joints.index("Toes_L"), d.joints.index("Toes_R")]]
            v = np.linalg.norm(np.diff(toes[:, :, :2], axis=0), axis=2) * d.rate
            low = np.argmin(toes[1:, :, 2], axis=1)
            speeds.append(v[np.arange(len(v)), low])
        med[order] = float(np.median(np.concatenate(speeds)))
    assert med["ZXY"] < 0.03, med  # m/s
    assert all(med[o] > 4 * med["ZXY"] for o in med if o != "ZXY"), med
