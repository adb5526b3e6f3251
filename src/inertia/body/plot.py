"""Stick figures with matplotlib: one pose, or two juxtaposed (ground truth red, estimate green, as thesis
fig. 5.9), and short animations to GIF (Pillow) or MP4 (only when ``ffmpeg`` is on the PATH).

Positions are m, world Z up, shape ``(n_segments, 3)`` for one pose or ``(n_frames, n_segments, 3)``. A bone is
drawn from each segment's origin to its parent's; the skeleton root is skipped when it is a ground-projection
helper rather than a body part (its body-model name is ``"root"``, e.g. Bandai's ``joint_Root``). Leaf segments
with a known end point (``Skeleton.end_offsets``) get that last bone when orientations are given.

The library never shows windows and touches no pyplot state: figures are ``matplotlib.figure.Figure`` objects
(returned, or saved to files), so this works headless and in any session; pass ``ax=`` to draw into your own axes.
Every file written here (:func:`save_figure`, :func:`animate`, :func:`render_demo`) is written atomically through
:mod:`inertia.core.atomic`: a complete file or the previous one, never a partial image.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.body.skeleton import Skeleton
from inertia.core.atomic import atomic_path, check_writable
from inertia.core.errors import ValidationError

__all__ = ["GIF_MAX_FPS", "TRUTH_COLOR", "ESTIMATE_COLOR", "animate", "check_animation_path", "check_figure_path",
           "gif_durations_ms", "plot_pose", "plot_poses", "render_demo", "save_figure"]

TRUTH_COLOR = "red"
ESTIMATE_COLOR = "green"


def _bones(skeleton: Skeleton, draw_root: bool) -> list[tuple[int, int]]:
    skip_root = not draw_root and skeleton.aliases.get("root") == skeleton.names[0]
    return [(int(skeleton.parents[i]), i) for i in range(1, skeleton.n_segments)
            if not (skip_root and skeleton.parents[i] == 0)]


def _pose(skeleton: Skeleton, positions: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(positions, dtype=np.float64)
    if p.shape != (skeleton.n_segments, 3):
        raise ValidationError(f"a pose must have shape ({skeleton.n_segments}, 3) in m, got {p.shape}")
    return p


def _axes3d(ax: Any = None, figsize: tuple[float, float] = (5, 5)) -> tuple[Any, Any]:
    # a pyplot-free Figure: no global state, no GUI backend, works in any session
    from matplotlib.figure import Figure

    if ax is None:
        fig = Figure(figsize=figsize)
        ax = fig.add_subplot(projection="3d")
        ax.view_init(elev=12, azim=-65)
    return ax.figure, ax


def _set_equal(ax: Any, pts: NDArray[np.float64]) -> None:
    pts = pts[np.all(np.isfinite(pts), axis=-1)]
    if pts.size == 0:
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 0.1) * 1.1
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def _draw(ax: Any, skeleton: Skeleton, p: NDArray[np.float64], color: str, label: str | None, lw: float,
          draw_root: bool) -> list[Any]:
    artists = []
    for k, (a, b) in enumerate(_bones(skeleton, draw_root)):
        (ln,) = ax.plot(*np.stack([p[a], p[b]]).T, color=color, lw=lw, solid_capstyle="round",
                        label=label if k == 0 else None)
        artists.append(ln)
    keep = [i for i in range(skeleton.n_segments)
            if draw_root or not (i == 0 and skeleton.aliases.get("root") == skeleton.names[0])]
    artists.append(ax.scatter(*p[keep].T, color=color, s=8))
    return artists


def _drawn(skeleton: Skeleton, p: NDArray[np.float64], draw_root: bool) -> NDArray[np.float64]:
    """The points that are drawn (without the hidden root): the axes are fitted to these."""
    if draw_root or skeleton.aliases.get("root") != skeleton.names[0]:
        return p
    return p[..., 1:, :]


def plot_pose(
    skeleton: Skeleton,
    positions: ArrayLike,
    *,
    ax: Any = None,
    color: str = TRUTH_COLOR,
    label: str | None = None,
    linewidth: float = 2.5,
    draw_root: bool = False,
    title: str | None = None,
) -> Any:
    """Draw one pose (``(n_segments, 3)`` m) as a 3-D stick figure; returns the figure."""
    p = _pose(skeleton, positions)
    fig, ax = _axes3d(ax)
    _draw(ax, skeleton, p, color, label, linewidth, draw_root)
    _set_equal(ax, _drawn(skeleton, p, draw_root))
    if title:
        ax.set_title(title)
    if label:
        ax.legend(loc="upper left")
    return fig


def plot_poses(
    skeleton: Skeleton,
    truth: ArrayLike,
    estimate: ArrayLike,
    *,
    ax: Any = None,
    side_by_side: float | None = None,
    labels: tuple[str, str] = ("ground truth", "estimate"),
    draw_root: bool = False,
    title: str | None = None,
) -> Any:
    """Two poses juxtaposed as in thesis fig. 5.9: ground truth red, estimate green, overlaid (default) or shifted
    by ``side_by_side`` m along world y. Returns the figure."""
    t = _pose(skeleton, truth)
    e = _pose(skeleton, estimate)
    if side_by_side:
        e = e + np.array([0.0, float(side_by_side), 0.0])
    fig, ax = _axes3d(ax)
    _draw(ax, skeleton, t, TRUTH_COLOR, labels[0], 2.5, draw_root)
    _draw(ax, skeleton, e, ESTIMATE_COLOR, labels[1], 2.0, draw_root)
    _set_equal(ax, np.concatenate([_drawn(skeleton, t, draw_root), _drawn(skeleton, e, draw_root)]))
    ax.legend(loc="upper left")
    if title:
        ax.set_title(title)
    return fig


def check_figure_path(path: str | PathLike[str], *, fig: Any = None) -> Path:
    """``path`` as a Path if a figure can be saved there: call it before drawing (:func:`save_figure` does too).

    The folder must exist and be writable and the suffix name a format matplotlib writes (``.png``, ``.svg``,
    ``.pdf`` ...; those of ``fig``'s canvas when given). Raises :class:`ValidationError` saying what to change."""
    from matplotlib.backend_bases import FigureCanvasBase

    path = check_writable(path, what="figure")
    supported = (FigureCanvasBase if fig is None else fig.canvas).get_supported_filetypes()
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in supported:
        why = f"matplotlib cannot draw a .{fmt} figure" if fmt else "no suffix names its format"
        raise ValidationError(f"cannot save a figure as {path.name!r}: {why}; use one of "
                              f"{', '.join(sorted(supported))}")
    return path


def save_figure(fig: Any, path: str | PathLike[str], *, dpi: float = 100, **kwargs: Any) -> Path:
    """Save a matplotlib ``fig`` to ``path`` atomically; the format is the suffix's (``.png``, ``.svg``, ``.pdf``).

    ``dpi`` (dots per inch) and ``kwargs`` go to ``Figure.savefig``. Raises :class:`ValidationError` for a missing
    or unwritable folder or a suffix matplotlib cannot write (see :func:`check_figure_path`). Returns the path."""
    path = check_figure_path(path, fig=fig)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lower().lstrip("."), dpi=dpi, **kwargs)
    return path


def check_animation_path(path: str | PathLike[str]) -> Path:
    """``path`` as a Path if :func:`animate` can write it: ``.gif``, or ``.mp4`` with ``ffmpeg`` installed, in a
    writable folder. Call it before the work that gives the positions; raises :class:`ValidationError`."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValidationError(f"animation path must end in .gif or .mp4, got {path.name!r}")
    check_writable(path, what="animation")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValidationError("MP4 needs ffmpeg on the PATH, which is not installed here; write a .gif instead")
    return path


GIF_MAX_FPS = 50.0  # GIF delays are whole 10 ms steps, and browsers slow a delay under 20 ms down to 100 ms


def gif_durations_ms(n_frames: int, fps: float) -> list[int]:
    """Per-frame delays (ms, each a multiple of 10) of ``n_frames`` GIF frames shown at ``fps`` frames per second.

    A GIF stores each delay in whole centiseconds, so a constant ``1000 / fps`` ms cannot be stored for most
    rates (15 fps would be 60 ms, playing 11 % fast). Instead frame ``i`` ends at ``(i + 1) / fps`` s rounded to
    10 ms: the delays alternate between neighbouring multiples of 10 ms (60 and 70 ms at 15 fps) and their sum
    stays within 5 ms of ``n_frames / fps``, however long the animation.
    """
    ends_cs = np.rint(np.arange(1, n_frames + 1) * (100.0 / fps)).astype(np.int64)
    return [int(d) * 10 for d in np.diff(ends_cs, prepend=0)]


def _check_gif_fps(fps: float, *, rate: float, stride: int, fps_given: bool) -> None:
    if fps <= GIF_MAX_FPS:
        return
    if fps_given:
        raise ValidationError(f"a GIF plays at most {GIF_MAX_FPS:g} frames per second, got fps={fps:g}: "
                              "pass a lower fps, or write an .mp4")
    need = int(np.ceil(rate / GIF_MAX_FPS))
    raise ValidationError(f"a GIF plays at most {GIF_MAX_FPS:g} frames per second, but a {rate:g} Hz motion drawn "
                          f"with stride {stride} would play {fps:g}: draw fewer frames "
                          f"(stride={need} or more, CLI --stride {need}), or write an .mp4")


def _gif_writer(fps: float) -> Any:
    """Pillow's GIF writer, told the format (the atomic temporary name ends in ``.tmp``, not ``.gif``) and the
    delays of :func:`gif_durations_ms` (matplotlib's own writer truncates ``1000 / fps`` to 10 ms)."""
    from matplotlib import animation

    class _GifWriter(animation.PillowWriter):
        def finish(self) -> None:
            if not self._frames:  # drawing failed before the first frame: let that error through
                return
            self._frames[0].save(self.outfile, format="GIF", save_all=True, append_images=self._frames[1:],
                                 duration=gif_durations_ms(len(self._frames), self.fps), loop=0)

    return _GifWriter(fps=fps)


def animate(
    skeleton: Skeleton,
    positions: ArrayLike,
    path: str | PathLike[str],
    *,
    rate: float,
    estimate: ArrayLike | None = None,
    stride: int = 1,
    fps: float | None = None,
    draw_root: bool = False,
    follow: bool = True,
    dpi: float = 72,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Animate ``(n_frames, n_segments, 3)`` positions (m) to ``path``: ``.gif`` with Pillow, ``.mp4`` only when
    ``ffmpeg`` is installed (else :class:`ValidationError` saying so). ``estimate`` adds a green figure over the red
    truth. ``stride`` keeps every k-th frame (``ceil(n_frames / stride)`` frames are written); ``fps`` defaults to
    ``rate / stride`` (real time; a GIF's delays sum to the duration within 5 ms, see :func:`gif_durations_ms`,
    and a GIF plays at most :data:`GIF_MAX_FPS` frames per second). ``follow`` keeps the figure centred on its
    root. ``progress(done, total)`` is called as frames are drawn, and with ``(total, total)`` once the file is
    written. Returns the path written."""
    from matplotlib import animation

    path = Path(path)
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (skeleton.n_segments, 3):
        raise ValidationError(f"positions must have shape (n_frames, {skeleton.n_segments}, 3), got {p.shape}")
    e = None if estimate is None else np.asarray(estimate, dtype=np.float64)
    if e is not None and e.shape != p.shape:
        raise ValidationError(f"estimate must have the shape of positions {p.shape}, got {e.shape}")
    if isinstance(stride, bool) or not isinstance(stride, int | np.integer) or stride < 1:
        raise ValidationError(f"stride must be a whole number >= 1 (every stride-th frame is drawn), got {stride!r}")
    for name, hz in (("rate", rate), ("fps", fps)):
        if hz is not None and not (isinstance(hz, int | float | np.number) and np.isfinite(hz) and hz > 0):
            raise ValidationError(f"{name} must be a positive number of Hz, got {hz!r}")
    check_animation_path(path)
    play_fps = float(fps or rate / stride)
    if path.suffix.lower() == ".mp4":
        writer: Any = animation.FFMpegWriter(fps=play_fps, extra_args=["-f", "mp4"])
    else:
        _check_gif_fps(play_fps, rate=rate, stride=int(stride), fps_given=fps is not None)
        writer = _gif_writer(play_fps)
    frames = range(0, p.shape[0], int(stride))
    fig, ax = _axes3d(figsize=(4, 4))
    allp = p if e is None else np.concatenate([p, e], axis=1)
    # follow the first drawn point (the pelvis when a hidden mocap root sits on the floor far away)
    ci = 0 if _drawn(skeleton, p[:1], draw_root).shape[1] == p.shape[1] else 1
    allp = allp[:, ci:] if e is None else np.concatenate([p[:, ci:], e[:, ci:]], axis=1)
    span = allp - (allp[:, :1] if follow else 0.0)
    span = span.reshape(-1, 3)
    span = span[np.all(np.isfinite(span), axis=1)]
    half = max(float(np.abs(span[:, :2]).max()) if span.size else 1.0, 0.5) * 1.1
    zlo = float(np.nanmin(allp[..., 2])) if np.isfinite(allp[..., 2]).any() else 0.0
    zhi = float(np.nanmax(allp[..., 2])) if np.isfinite(allp[..., 2]).any() else 2.0

    def draw(k: int) -> list[Any]:
        ax.cla()
        ax.view_init(elev=12, azim=-65)
        arts = _draw(ax, skeleton, p[k], TRUTH_COLOR, None, 2.5, draw_root)
        if e is not None:
            arts += _draw(ax, skeleton, e[k], ESTIMATE_COLOR, None, 2.0, draw_root)
        c = p[k, ci] if follow else np.zeros(3)
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ax.set_zlim(zlo, max(zhi, zlo + 2 * half))
        ax.set_box_aspect((1, 1, max(zhi - zlo, 2 * half) / (2 * half)))
        ax.set_title(f"t = {k / rate:.2f} s", fontsize=9)
        return arts

    anim = animation.FuncAnimation(fig, draw, frames=list(frames), blit=False)
    n = len(frames)
    # matplotlib calls back with the index of the frame about to be grabbed: that many are done
    step = None if progress is None else (lambda i, _total: progress(i, n))
    with atomic_path(path) as tmp:
        anim.save(str(tmp), writer=writer, dpi=dpi, progress_callback=step)
    if progress is not None:
        progress(n, n)
    return path


def render_demo(out_dir: str | PathLike[str]) -> dict[str, Path]:
    """Draw the embedded synthetic humanoid (:func:`inertia.body.motion.example_motion`; no dataset needed):
    ``pose`` (one stick figure), ``compare`` (truth red vs a perturbed "estimate" green, as fig. 5.9) and
    ``animation`` (a 2 s GIF; plus ``animation_mp4`` when ffmpeg is present). Returns ``{name: path}``."""
    from inertia.body import kinematics as kin
    from inertia.body.motion import example_motion
    from inertia.core import rotations as rot

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    m = example_motion(n_frames=60, rate=30.0)
    sk = m.skeleton
    k = 8
    paths: dict[str, Path] = {}
    fig = plot_pose(sk, m.positions[k], title="body model (synthetic walk), frame 8", label="pose")
    paths["pose"] = out / "body_pose.png"
    save_figure(fig, paths["pose"], dpi=100)
    # an "estimate": the same pose with the forearms and shanks rotated by 15 deg about y (a plausible error)
    q = m.orientations[k : k + 1].copy()
    err = rot.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.deg2rad(15.0))
    for name in ("forearm_left", "forearm_right", "shank_left", "shank_right"):
        q[:, sk.index(name)] = rot.multiply(q[:, sk.index(name)], err)
    est = kin.forward_kinematics(sk, q, m.positions[k, 0])[0]
    fig = plot_poses(sk, m.positions[k], est, title="ground truth (red) vs estimate (green)")
    paths["compare"] = out / "body_compare.png"
    save_figure(fig, paths["compare"], dpi=100)
    paths["animation"] = animate(sk, m.positions, out / "body_walk.gif", rate=m.rate, stride=3)
    if shutil.which("ffmpeg") is not None:
        paths["animation_mp4"] = animate(sk, m.positions, out / "body_walk.mp4", rate=m.rate, stride=3)
    return paths
