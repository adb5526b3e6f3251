"""``inertia body``'s outputs (issue 12, items 5 and 11): every output is checked before the BVH is read, and
written atomically through the library's writers (``save_figure``, ``animate``, ``write_bvh``, ``SensorStream.save``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from inertia.body.motion import example_motion
from inertia.cli import main as cli_main

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def bvh(tmp_path: Path) -> Path:
    return example_motion(n_frames=12, rate=30.0).to_bvh(tmp_path / "walk.bvh")


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main(list(args))
    out, err = capsys.readouterr()
    return int(exit_info.value.code or 0), out + err


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


@pytest.fixture
def bvh_reads(monkeypatch) -> list[str]:
    """The BVH files the commands read."""
    from inertia.body.motion import Motion

    seen: list[str] = []
    real = Motion.from_bvh.__func__

    def spy(cls, path, *a, **kw):
        seen.append(str(path))
        return real(cls, path, *a, **kw)

    monkeypatch.setattr(Motion, "from_bvh", classmethod(spy))
    return seen


@pytest.mark.parametrize(("command", "out", "words"), [
    ("show", "nodir/p.png", ["--out", "nodir", "does not exist"]),
    ("show", "p.xyz", ["--out 'p.xyz': cannot save a figure as 'p.xyz'", "cannot draw a .xyz figure", "png"]),
    ("show", "pose", ["--out 'pose': cannot save a figure as 'pose'", "no suffix"]),
    ("show", ".", ["is a folder"]),
    ("animate", "nodir/a.gif", ["--out", "does not exist"]),
    ("animate", "a.avi", ["--out 'a.avi'", ".gif or .mp4"]),
    ("export", "nodir/x.bvh", ["--out", "does not exist"]),
    ("export", "x.txt", ["must end in .bvh"]),
    ("synth", "nodir/s.npz", ["--out", "does not exist"]),
    ("synth", "s.csv", ["must end in .npz or .parquet"]),
])
def test_a_bad_output_is_refused_before_the_bvh_is_read(tmp_path, capsys, monkeypatch, bvh, bvh_reads, command, out,
                                                        words):
    monkeypatch.chdir(tmp_path)
    before = _names(tmp_path)
    code, text = _main(capsys, "body", command, str(bvh), "--out", out)
    assert code == 1, text
    for w in words:
        assert w in text, text
    assert "Traceback" not in text
    assert bvh_reads == []  # refused before any work
    assert _names(tmp_path) == before


@pytest.mark.parametrize(("args", "words"), [
    (["show", "--frame", "-1"], ["--frame", "greater than or equal to 0"]),
    (["animate", "--stride", "0", "--out", "a.gif"], ["--stride", "greater than or equal to 1"]),
])
def test_bad_numbers_are_refused_before_the_bvh_is_read(tmp_path, capsys, monkeypatch, bvh, bvh_reads, args, words):
    monkeypatch.chdir(tmp_path)
    code, text = _main(capsys, "body", args[0], str(bvh), *args[1:])
    assert code != 0 and "Traceback" not in text
    for w in words:
        assert w in text, text
    assert bvh_reads == [] and _names(tmp_path) == ["walk.bvh"]


@pytest.mark.parametrize(("name", "magic"), [("p.png", PNG), ("p.svg", b"<?xml"), ("p.pdf", b"%PDF"),
                                             ("P.PNG", PNG)])
def test_show_writes_each_figure_format(tmp_path, capsys, bvh, name, magic):
    code, text = _main(capsys, "body", "show", str(bvh), "--frame", "3", "--out", str(tmp_path / name))
    assert code == 0, text
    assert (tmp_path / name).read_bytes().startswith(magic)
    assert f"wrote {tmp_path / name}" in text
    assert _names(tmp_path) == sorted(["walk.bvh", name])


def test_show_goes_through_save_figure(tmp_path, capsys, monkeypatch, bvh):
    from inertia.body import plot

    calls: list[Path] = []
    real = plot.save_figure
    monkeypatch.setattr(plot, "save_figure", lambda fig, path, **kw: calls.append(Path(path)) or real(fig, path, **kw))
    code, text = _main(capsys, "body", "show", str(bvh), "--out", str(tmp_path / "p.png"))
    assert code == 0, text
    assert calls == [tmp_path / "p.png"]


def test_a_failed_figure_keeps_the_old_file_and_leaves_no_temporary(tmp_path, capsys, monkeypatch, bvh):
    out = tmp_path / "p.png"
    out.write_bytes(b"the previous figure")

    def broken(self, fname, **kw):
        with open(fname, "wb") as fh:
            fh.write(PNG + b"half an image")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", broken)
    code, text = _main(capsys, "body", "show", str(bvh), "--out", str(out))
    assert code != 0 and "Traceback" not in text
    assert out.read_bytes() == b"the previous figure"
    assert _names(tmp_path) == ["p.png", "walk.bvh"]


def test_animate_export_and_synth_write_complete_files(tmp_path, capsys, bvh):
    gif, back, imu = tmp_path / "a.gif", tmp_path / "x.bvh", tmp_path / "s.npz"
    assert _main(capsys, "body", "animate", str(bvh), "--out", str(gif), "--stride", "4")[0] == 0
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert _main(capsys, "body", "export", str(bvh), "--out", str(back))[0] == 0
    assert back.read_text().startswith("HIERARCHY")
    assert _main(capsys, "body", "synth", str(bvh), "--out", str(imu), "--noise", "ideal", "--rate", "60")[0] == 0
    from inertia import SensorStream

    assert SensorStream.load(imu).rate == 60.0
    assert _names(tmp_path) == ["a.gif", "s.npz", "walk.bvh", "x.bvh"]
    assert np.isfinite(SensorStream.load(imu)["pelvis.acc"]).all()


@pytest.mark.parametrize(("kw", "words"), [
    ({"stride": 0}, ["stride must be a whole number >= 1", "got 0"]),
    ({"stride": -2}, ["stride must be", "got -2"]),
    ({"stride": 1.5}, ["stride must be", "got 1.5"]),
    ({"rate": 0.0}, ["rate must be a positive number of Hz"]),
    ({"rate": float("nan")}, ["rate must be a positive number of Hz"]),
    ({"fps": -1.0}, ["fps must be a positive number of Hz"]),
])
def test_animate_refuses_numbers_it_would_divide_by(tmp_path, kw, words):
    """(Before, ``stride=0`` or ``rate=0`` ended in a ZeroDivisionError.)"""
    from inertia.body.plot import animate
    from inertia.core.errors import ValidationError

    m = example_motion(4)
    args = {"rate": m.rate, **kw}
    with pytest.raises(ValidationError) as ei:
        animate(m.skeleton, m.positions, tmp_path / "a.gif", **args)
    for w in words:
        assert w in str(ei.value), str(ei.value)
    assert _names(tmp_path) == []


def test_the_output_checks_accept_what_the_writers_write(tmp_path):
    from inertia.body.plot import check_animation_path, check_figure_path
    from inertia.core.errors import ValidationError

    for name in ("f.png", "f.SVG", "f.pdf", "f.jpg"):
        assert check_figure_path(tmp_path / name) == tmp_path / name
    assert check_animation_path(tmp_path / "a.GIF") == tmp_path / "a.GIF"
    for bad, words in ((tmp_path / "f.mp4", "cannot save a figure as 'f.mp4'"), (tmp_path / "f", "as 'f'"),
                       (tmp_path / "no" / "f.png", "does not exist")):
        with pytest.raises(ValidationError, match=words):
            check_figure_path(bad)
    for bad, words in ((tmp_path / "a.png", ".gif or .mp4"), (tmp_path / "no" / "a.gif", "does not exist")):
        with pytest.raises(ValidationError, match=words):
            check_animation_path(bad)
