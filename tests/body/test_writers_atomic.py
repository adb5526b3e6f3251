"""The body model's writers (BVH, figures, animations) write atomically (issue 12 item 11): a complete new file or
the old one, never a partial file or a leftover temporary; a bad output location is refused before the work."""

from __future__ import annotations

import errno
from pathlib import Path

import numpy as np
import pytest

from inertia.body.bvh_motion import write_bvh
from inertia.body.motion import example_motion
from inertia.body.plot import animate, plot_pose, render_demo, save_figure
from inertia.core import atomic
from inertia.core.errors import ValidationError
from inertia.io.bvh import read_bvh

PNG = b"\x89PNG\r\n\x1a\n"


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def _enospc(*_a, **_k):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.fixture
def motion():
    return example_motion(8)


def test_bvh_written_whole_and_refused_early(tmp_path, motion):
    p = write_bvh(motion, tmp_path / "m.bvh")
    assert read_bvh(p).n_frames == 8 and _names(tmp_path) == ["m.bvh"]
    with pytest.raises(ValidationError, match="does not exist"):
        write_bvh(motion, tmp_path / "nodir" / "m.bvh")
    with pytest.raises(ValidationError, match="is a folder"):
        motion.to_bvh(tmp_path)


def test_failed_writes_keep_the_old_file(tmp_path, motion, monkeypatch):
    bvh = write_bvh(motion, tmp_path / "m.bvh")
    png = save_figure(plot_pose(motion.skeleton, motion.positions[0]), tmp_path / "f.png")
    gif = animate(motion.skeleton, motion.positions, tmp_path / "a.gif", rate=motion.rate, stride=4)
    before = {p: p.read_bytes() for p in (bvh, png, gif)}
    monkeypatch.setattr(atomic.os, "fsync", _enospc)  # the disk fills as the new content is flushed
    with pytest.raises(OSError, match="no space left"):
        write_bvh(example_motion(5), bvh)
    monkeypatch.undo()

    def half_then_fail(self, fname, **kwargs):
        Path(fname).write_bytes(b"half an image")
        raise RuntimeError("renderer crashed")

    monkeypatch.setattr("matplotlib.figure.Figure.savefig", half_then_fail)
    with pytest.raises(RuntimeError, match="renderer crashed"):
        save_figure(plot_pose(motion.skeleton, motion.positions[3]), png)
    monkeypatch.undo()
    monkeypatch.setattr("matplotlib.animation.PillowWriter.grab_frame", _enospc)
    with pytest.raises(OSError):
        animate(motion.skeleton, motion.positions[::-1], gif, rate=motion.rate, stride=4)
    assert {p: p.read_bytes() for p in before} == before
    assert _names(tmp_path) == ["a.gif", "f.png", "m.bvh"]


def test_figures_keep_their_format_through_the_temporary_name(tmp_path, motion):
    fig = plot_pose(motion.skeleton, motion.positions[0])
    assert save_figure(fig, tmp_path / "f.png").read_bytes().startswith(PNG)
    assert b"<svg" in save_figure(fig, tmp_path / "f.svg").read_bytes()[:500]
    assert save_figure(fig, tmp_path / "f.pdf").read_bytes().startswith(b"%PDF")
    gif = animate(motion.skeleton, motion.positions, tmp_path / "a.gif", rate=motion.rate, stride=2)
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with pytest.raises(ValidationError, match="cannot save a figure as 'f.xyz'"):
        save_figure(fig, tmp_path / "f.xyz")
    with pytest.raises(ValidationError, match="does not exist"):
        save_figure(fig, tmp_path / "nodir" / "f.png")
    with pytest.raises(ValidationError, match="does not exist"):
        animate(motion.skeleton, motion.positions, tmp_path / "nodir" / "a.gif", rate=motion.rate)
    assert _names(tmp_path) == ["a.gif", "f.pdf", "f.png", "f.svg"]


def test_render_demo_leaves_only_complete_files(tmp_path):
    paths = render_demo(tmp_path / "demo")
    assert paths["pose"].read_bytes().startswith(PNG) and paths["compare"].read_bytes().startswith(PNG)
    assert paths["animation"].read_bytes()[:3] == b"GIF"
    assert not [p for p in (tmp_path / "demo").iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]
    assert np.isfinite(example_motion(3).positions).all()
