"""``inertia body ...``: look at a mocap file, export it, and synthesise virtual sensors from it.

What every command reads: a BVH file, in its own units (Bandai: centimetres, Euler angles in degrees, Y up),
converted once at load to the body model's metres, world Z up (``(x, y, z) -> (x, -z, y)``), segment-to-world
quaternions ``[w, x, y, z]``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from inertia.cli.console import STREAM_SUFFIXES, check_output, counted, positive_hz, say
from inertia.core.errors import ValidationError

app = typer.Typer(help="Body model: stick figures, BVH export, virtual sensors from motion capture.",
                  no_args_is_help=True, add_completion=False, rich_markup_mode=None)

BvhFile = Annotated[Path, typer.Argument(help="A BVH motion file (e.g. a Bandai-Namco motion): its units (cm, "
                                              "degrees) and Y-up world are converted at load to metres, Z up.")]


@app.command()
def show(
    file: BvhFile,
    out: Annotated[Path, typer.Option("--out", help="Figure to write (.png, .svg, .pdf ...).")] = Path("pose.png"),
    frame: Annotated[int, typer.Option("--frame", min=0, help="Frame index (0-based; time = FRAME / rate).")] = 0,
) -> None:
    """Draw one frame of FILE as a stick figure.

    Reads the BVH (converted to metres, world Z up). Writes one figure: axes in metres, world Z up (ENU-like:
    x and y horizontal), bones from each joint to its parent.
    """
    from inertia.body.motion import Motion
    from inertia.body.plot import check_figure_path, plot_pose, save_figure

    _check_out(out, check_figure_path)
    m = Motion.from_bvh(file)
    if frame >= m.n_frames:
        raise typer.BadParameter(f"--frame must be in 0..{m.n_frames - 1}", param_hint="--frame")
    fig = plot_pose(m.skeleton, m.positions[frame], title=f"{file.name}, frame {frame}")
    save_figure(fig, out, dpi=100)
    say(f"wrote {out}")


def _check_out(out: Path, check: Callable[[Path], Path]) -> None:
    """:func:`check_output`, then the writer's own check of ``out`` (format, tools), its message naming --out."""
    check_output(out)
    try:
        check(out)
    except ValidationError as exc:
        raise ValidationError(f"--out {str(out)!r}: {exc}") from None


@app.command()
def animate(
    file: BvhFile,
    out: Annotated[Path, typer.Option("--out", help="GIF (or MP4 when ffmpeg is present) to write.")] = Path(
        "motion.gif"),
    stride: Annotated[int, typer.Option("--stride", min=1, help="Draw every STRIDE-th frame (a GIF plays at most "
                                                                "50 frames/s).")] = 2,
) -> None:
    """Animate FILE as a stick figure, in real time.

    Reads the BVH (converted to metres, world Z up). Writes a GIF (or MP4) of every STRIDE-th frame at
    rate / STRIDE frames per second, so that it plays as long as the motion lasts (GIF delays are 10 ms steps:
    they alternate, e.g. 60/70 ms at 15 frames/s, and sum to the duration); axes in metres, Z up, following the
    pelvis; the title gives the time in seconds.
    """
    from inertia.body.motion import Motion
    from inertia.body.plot import animate as animate_motion
    from inertia.body.plot import check_animation_path

    _check_out(out, check_animation_path)
    m = Motion.from_bvh(file)
    n = len(range(0, m.n_frames, stride))
    with counted(f"drawing {out.name}") as progress:
        path = animate_motion(m.skeleton, m.positions, out, rate=m.rate, stride=stride, progress=progress)
    say(f"wrote {path}: {n} frames (every {stride} of {m.n_frames} at {m.rate:g} Hz), {n * stride / m.rate:.2f} s "
        f"at {m.rate / stride:g} frames/s")


@app.command()
def export(
    file: BvhFile,
    out: Annotated[Path, typer.Option("--out", help="BVH file to write.")],
) -> None:
    """Read FILE into the body model and write it back as BVH (a round trip through inertia).

    Reads the BVH (converted to metres, world Z up). Writes a BVH in the usual file convention: centimetres,
    Y up, joint-local Euler angles in degrees in each joint's channel order (a Bandai skeleton keeps its layout),
    Frame Time = 1 / rate s.
    """
    from inertia.body.motion import Motion

    check_output(out, suffixes=(".bvh",))
    m = Motion.from_bvh(file)
    m.to_bvh(out)
    say(f"wrote {out} ({m.n_frames} frames)")


@app.command()
def synth(
    file: BvhFile,
    out: Annotated[Path, typer.Option("--out", help="Stream file to write (.npz or .parquet).")] = Path(
        "virtual_imu.npz"),
    rate: Annotated[float, typer.Option("--rate", callback=positive_hz, help="Output rate (Hz).")] = 100.0,
    noise: Annotated[str, typer.Option("--noise", help="Error model: ideal, mpu9250, bmi160, bmi270, lsm6dso, "
                                                       "broad-aktos.")] = "mpu9250",
    seed: Annotated[int, typer.Option("--seed", help="Random seed of the error model.")] = 0,
) -> None:
    """Virtual IMUs (acc, gyr, mag, baro + true orientation) at the five sensor sites of thesis fig. 5.2.

    Reads the BVH (converted to metres, world Z up). Writes one stream at RATE Hz, time in s, with five sensors
    (pelvis, wrist_left/right, ankle_left/right), each: acc (specific force, m/s^2), gyr (rad/s) and mag (uT) in
    the sensor frame (= the segment's axes), baro (Pa), and the noise-free truth quat ([w, x, y, z],
    sensor-to-world) and pos (m, world). The world is Z up with north along +Y (ENU-aligned), so a 9D estimate
    compares with the truth without a heading alignment.
    """
    from inertia.body.motion import Motion
    from inertia.sensors.placement import thesis_sites
    from inertia.sensors.synthesize import virtual_imu

    check_output(out, suffixes=STREAM_SUFFIXES)
    m = Motion.from_bvh(file)
    s = virtual_imu(m, thesis_sites(m), rate, noise=noise, seed=seed)
    s.save(out)
    say(f"wrote {out}: {s!r}")
