"""``inertia legagility ...``: analyse a leg-agility session from two thigh IMU recordings, or simulate one."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from inertia.cli.console import check_output, say

HELP = "Leg agility (UPDRS, thesis ch. 4): analyse two thigh IMUs, simulate sessions with ground truth."
app = typer.Typer(help=HELP, no_args_is_help=True, add_completion=False, rich_markup_mode=None)


@app.command()
def analyze(
    left: Annotated[Path | None, typer.Option("--left", help="Left thigh recording (any file open_recording reads, "
                                                              "e.g. a Movella DOT CSV export).")] = None,
    right: Annotated[Path | None, typer.Option("--right", help="Right thigh recording.")] = None,
    left_sensor: Annotated[str | None, typer.Option("--left-sensor", help="Sensor name in --left (a file holding "
                                                                          "several).")] = None,
    right_sensor: Annotated[str | None, typer.Option("--right-sensor", help="Sensor name in --right.")] = None,
    method: Annotated[str, typer.Option("--method", help="Orientation filter: vqf or madgwick.")] = "vqf",
    left_labels: Annotated[Path | None, typer.Option("--left-labels", help="Manual labels overriding the detection: "
                                                     "a JSON list of [t_S, t_P, t_E] in s.")] = None,
    right_labels: Annotated[Path | None, typer.Option("--right-labels", help="Manual labels of the right leg.")] = None,
    report: Annotated[Path | None, typer.Option("--report", help="Self-contained HTML report to write.")] = None,
    json_out: Annotated[Path | None, typer.Option("--json", help="JSON result to write (truth.json's keys).")] = None,
) -> None:
    """Repetitions, variables (eqs. 4.5-4.8), right-left differences and the UPDRS estimate of a session.

    Reads acc (m/s^2) and gyr (rad/s after the reader's conversion; a DOT file holds deg/s) in the sensor
    frame; no axis or sign is assumed. Times are s from the first sample of each file, angles deg, speeds deg/s.
    Bad input (a leg missing, fewer than ten repetitions, a mid-movement start, no movement, a gyroscope in deg/s
    labelled rad/s) is reported.
    """
    from inertia.legagility.analyze import analyze_session
    from inertia.legagility.report import write_report
    from inertia.legagility.session_io import read_thigh

    if left is None and right is None:
        raise typer.BadParameter("give --left and/or --right", param_hint="--left")
    for out in (report, json_out):
        if out is not None:
            check_output(out, "--report" if out is report else "--json")
    streams, names = {}, {}
    for side, path, sensor in (("left", left, left_sensor), ("right", right, right_sensor)):
        if path is not None:
            streams[side], names[side] = read_thigh(path, sensor)
    labels = {side: _labels(p, opt) for side, p, opt in (("left", left_labels, "--left-labels"),
                                                          ("right", right_labels, "--right-labels"))}
    res = analyze_session(streams.get("left"), streams.get("right"), left_sensor=names.get("left"),
                          right_sensor=names.get("right"), method=method, left_labels=labels["left"],
                          right_labels=labels["right"])
    for side in ("left", "right"):
        leg = getattr(res, side)
        if leg is None:
            continue
        score = f"UPDRS {leg.updrs.score} ({leg.updrs.rule})" if leg.updrs else "no UPDRS estimate"
        say(f"{side}: {len(leg.repetitions)} repetitions, Theta {leg.variables.get('Theta_mean_deg', float('nan')):.1f}"
            f" deg, Omega {leg.variables.get('Omega_mean_deg_s', float('nan')):.1f} deg/s, {score}")
        for issue in leg.issues:
            say(f"  {side}: {issue}")
    for issue in res.issues:
        say(f"session: {issue}")
    if json_out is not None:
        res.to_json(json_out)
        say(f"wrote {json_out}")
    if report is not None:
        write_report(report, res)
        say(f"wrote {report}")


def _labels(path: Path | None, option: str) -> list[list[float]] | None:
    import json

    from inertia.core.errors import FileFormatError

    if path is None:
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileFormatError(path, f"{option}: expected a JSON list of [t_S, t_P, t_E] ({exc})") from None
    if not isinstance(data, list) or not all(isinstance(r, list) and len(r) == 3 for r in data):
        raise FileFormatError(path, f"{option}: expected a JSON list of [t_S, t_P, t_E] in s")
    return data


@app.command()
def simulate(
    out: Annotated[Path, typer.Option("--out", help="Folder to write left.csv, right.csv, truth.json, heel.json.")],
    preset: Annotated[str, typer.Option("--preset", help="healthy, pd-updrs1, updrs0 ... updrs4.")] = "healthy",
    seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the whole session.")] = 0,
    noise: Annotated[str, typer.Option("--noise", help="Sensor error model (inertia.sensors.noise presets).")] =
        "bmi270",
) -> None:
    """Simulate a session as a clinic records it: a Movella DOT CSV export per thigh and its ground truth.

    The CSVs hold Acc in m/s^2 and Gyr in deg/s (sensor frame) at the DOT's 60 Hz (SampleTimeFine steps 16667 us);
    truth.json has analyze --json's keys, times in s from the first sample of each file.
    """
    from inertia.legagility.session_io import write_session
    from inertia.legagility.simulate import simulate_session

    paths = write_session(simulate_session(preset, seed, noise=noise), out)
    say("wrote " + ", ".join(str(p) for p in paths.values()))
