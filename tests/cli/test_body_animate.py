"""``body animate``: the GIF has the frames it says and plays in real time (GIF delays are 10 ms steps: before,
every frame got ``int(1000 / fps)`` truncated to 10 ms, 60 ms instead of 66.7 ms at 15 frames/s, 11 % fast), a
rate a GIF cannot play is refused naming ``--stride``, and the drawing shows a counted bar on stderr."""

from __future__ import annotations

import math

import pytest
from PIL import Image

from inertia.body.motion import example_motion
from inertia.body.plot import GIF_MAX_FPS, animate, gif_durations_ms
from inertia.core.errors import ValidationError

from ._helpers import flat, run_main


def _gif_frames(path) -> list[int]:
    """The delay (ms) of every frame of the GIF at ``path``, as a player reads it."""
    with Image.open(path) as im:
        out = []
        for i in range(im.n_frames):
            im.seek(i)
            out.append(int(im.info["duration"]))
        return out


@pytest.mark.parametrize("fps", [15.0, 24.0, 30.0, 100 / 3, 12.5, 50.0, 7.0, 29.97, 1.0])
@pytest.mark.parametrize("n", [1, 7, 98, 1000])
def test_delays_are_10_ms_steps_summing_to_the_duration(fps, n):
    d = gif_durations_ms(n, fps)
    assert len(d) == n
    assert all(x % 10 == 0 and x >= 20 for x in d)  # >= 20 ms: browsers slow shorter delays to 100 ms
    assert abs(sum(d) - 1000 * n / fps) <= 5
    assert max(d) - min(d) <= 10  # alternating neighbours, no jump


@pytest.mark.parametrize(("rate", "stride", "n_frames"), [
    (30.0, 2, 25),   # Bandai's case: 15 frames/s, 66.7 ms
    (24.0, 1, 10),   # 41.7 ms
    (100.0, 3, 20),  # 33.3 ms
    (60.0, 4, 17),   # 66.7 ms, a count that does not divide
])
def test_the_gif_has_every_drawn_frame_and_plays_in_real_time(tmp_path, rate, stride, n_frames):
    m = example_motion(n_frames=n_frames, rate=rate)
    path = animate(m.skeleton, m.positions, tmp_path / "a.gif", rate=rate, stride=stride, dpi=30)
    delays = _gif_frames(path)
    assert len(delays) == math.ceil(n_frames / stride)
    expected_ms = len(delays) * stride / rate * 1000
    assert sum(delays) == pytest.approx(expected_ms, rel=0.01)


@pytest.mark.parametrize(("rate", "stride", "need"), [(120.0, 1, 3), (100.0, 1, 2), (240.0, 2, 5), (60.0, 1, 2)])
def test_a_rate_a_gif_cannot_play_names_the_stride_to_use(tmp_path, rate, stride, need):
    m = example_motion(n_frames=4, rate=rate)
    with pytest.raises(ValidationError) as ei:
        animate(m.skeleton, m.positions, tmp_path / "a.gif", rate=rate, stride=stride)
    msg = str(ei.value)
    assert f"at most {GIF_MAX_FPS:g} frames per second" in msg
    assert f"stride={need} or more, CLI --stride {need}" in msg
    assert not (tmp_path / "a.gif").exists()
    # the stride it names works
    animate(m.skeleton, m.positions, tmp_path / "a.gif", rate=rate, stride=need, dpi=20)
    assert len(_gif_frames(tmp_path / "a.gif")) == math.ceil(4 / need)


def test_an_fps_a_gif_cannot_play_is_refused(tmp_path):
    m = example_motion(n_frames=4, rate=30.0)
    with pytest.raises(ValidationError, match="got fps=60: pass a lower fps, or write an .mp4"):
        animate(m.skeleton, m.positions, tmp_path / "a.gif", rate=30.0, fps=60.0)


@pytest.mark.parametrize(("n_frames", "stride"), [(9, 1), (10, 3)])
def test_progress_counts_every_frame_then_the_file(tmp_path, n_frames, stride):
    m = example_motion(n_frames=n_frames, rate=30.0)
    calls: list[tuple[int, int]] = []
    path = animate(m.skeleton, m.positions, tmp_path / "a.gif", rate=30.0, stride=stride, dpi=20,
                   progress=lambda done, total: calls.append((done, total)))
    n = math.ceil(n_frames / stride)
    assert [c[0] for c in calls] == list(range(n + 1)) and {c[1] for c in calls} == {n}
    assert len(_gif_frames(path)) == n


@pytest.mark.parametrize(("rate", "stride", "n_frames"), [(30.0, 2, 13), (50.0, 5, 20)])
def test_the_cli_says_what_it_wrote_and_shows_a_bar(tmp_path, capsys, rate, stride, n_frames):
    bvh = example_motion(n_frames=n_frames, rate=rate).to_bvh(tmp_path / "walk.bvh")
    out = tmp_path / "walk.gif"
    code, stdout, stderr = run_main(capsys, "body", "animate", str(bvh), "--out", str(out), "--stride", str(stride))
    assert code == 0, stderr
    n = math.ceil(n_frames / stride)
    assert len(_gif_frames(out)) == n
    assert f"{n} frames (every {stride} of {n_frames} at {rate:g} Hz)" in stdout
    assert f"{rate / stride:g} frames/s" in stdout
    assert "drawing walk.gif" in stderr and f"{n}/{n}" in stderr


def test_the_cli_names_the_stride_for_a_fast_motion(tmp_path, capsys):
    bvh = example_motion(n_frames=6, rate=120.0).to_bvh(tmp_path / "fast.bvh")
    code, stdout, stderr = run_main(capsys, "body", "animate", str(bvh), "--out", str(tmp_path / "f.gif"),
                                    "--stride", "1")
    assert code == 1 and stdout == ""
    assert "CLI --stride 3" in flat(stderr) and stderr.startswith("error: ")
