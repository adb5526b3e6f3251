"""``inertia posture``: arm posture recognition (thesis ch. 2) and fingerprinting on real WiFi data."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

HELP = "Arm posture recognition (thesis ch. 2): simulate, train, run, evaluate; UJIIndoorLoc fingerprints."

app = typer.Typer(help=HELP, no_args_is_help=True, add_completion=False, rich_markup_mode=None)


@app.callback()
def _group() -> None:
    """Arm posture recognition (thesis ch. 2)."""


@app.command()
def fingerprint(
    json_out: Annotated[Path, typer.Option("--json", help="Write the result JSON here (errors in m).")],
    dataset: Annotated[str, typer.Option("--dataset", help="Only ujiindoorloc.")] = "ujiindoorloc",
    home: Annotated[Path | None, typer.Option("--home", help="Data home (default: $INERTIA_DATA).")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the cross-validation query subsample.")] = 0,
    quick: Annotated[bool, typer.Option("--quick", help="A small grid (smoke test; not the reported one).")] = False,
) -> None:
    """Train on UJIIndoorLoc's training file, test on its validation file; every choice by cross-validation on the
    training file (folds grouped by user and phone). Reads RSSI in dBm (100 in the files = not heard). Errors in
    EPSG:3857 metres (_m) and ground metres (_ground_m, divided by the projection's local scale); building and
    floor hit rates as fractions."""
    from inertia.cli.console import check_output, counted, say
    from inertia.core.atomic import write_text
    from inertia.core.errors import ValidationError
    from inertia.posture.protocols import FingerprintGrid, run_fingerprint_benchmark

    if dataset != "ujiindoorloc":
        raise ValidationError(f"--dataset {dataset!r}: only 'ujiindoorloc' holds fingerprints")
    check_output(json_out, "--json")
    grid = FingerprintGrid(metrics=("euclidean",), k=(1, 3), p_s=(1.0,), pknn_bin_db=(8.0,), pknn_k=(1,),
                           sklearn_k=(3,), n_query=100) if quick else FingerprintGrid()
    with counted("cross-validation on the training file") as bar:
        res = run_fingerprint_benchmark(home, grid=grid, seed=seed, progress=lambda _s, d, n: bar(d, n))
    write_text(json_out, res.to_json())
    for name in ("knn", "pknn", "sklearn_knn"):
        s = getattr(res, name)
        say(f"{name}: mean {s.mean_error_m:.2f} m (EPSG:3857), {s.mean_error_ground_m:.2f} m ground, median "
            f"{s.median_error_m:.2f} m, building {s.building_hit_rate:.3f}, floor {s.floor_hit_rate:.3f}; {s.params}")
    say(f"our kNN vs scikit-learn on identical settings: max difference {res.sklearn_equal_max_diff_m:.3g} m; "
        f"JSON -> {json_out}")


def _pairs(data: Path, users: list[str] | None) -> list:
    from inertia.core.errors import ValidationError
    from inertia.core.stream import SensorStream

    names = sorted(p.name[: -len("_training.npz")] for p in data.glob("*_training.npz"))
    if users:
        missing = [u for u in users if u not in names]
        if missing:
            raise ValidationError(f"--users {missing}: no <user>_training.npz in {data} (found {names})")
        names = [n for n in names if n in users]
    if not names:
        raise ValidationError(f"--data {data}: no <user>_training.npz / <user>_online.npz sessions (run "
                              "'inertia posture simulate' first)")
    return [(SensorStream.load(data / f"{n}_training.npz"), SensorStream.load(data / f"{n}_online.npz"))
            for n in names]


@app.command()
def simulate(
    out: Annotated[Path, typer.Option("--out", help="Output folder (created): <user>_training.npz, "
                                                    "<user>_online.npz, preset.json.")],
    preset: Annotated[str, typer.Option("--preset", help="Only 'thesis' (ch. 2.4.1's testbed).")] = "thesis",
    users: Annotated[int, typer.Option("--users", min=1, max=5, help="Users simulated (of the preset's 5).")] = 5,
    seed: Annotated[int, typer.Option("--seed", help="Seed of every random draw.")] = 0,
) -> None:
    """Simulate the thesis's testbed: per user a training session (P1-P5 held 30 s) and an online session (static
    replays, the four transitional movements twice). Streams at 30 packets/s: T<j>_A<i>.rss RSSI in dBm (NaN =
    lost packet), T<j>.acc in m/s^2 and T<j>.gyr in rad/s (sensor frame), T<j>.pos true positions in metres
    (world: origin at the right shoulder, x right, y forward, Z up); time in s; the simulator version in the
    metadata."""
    from inertia.cli.console import counted, say
    from inertia.core.atomic import write_text
    from inertia.core.errors import ValidationError
    from inertia.posture.simulate import ThesisPreset, simulate_user

    if preset != "thesis":
        raise ValidationError(f"--preset {preset!r}: only 'thesis' exists")
    out.mkdir(parents=True, exist_ok=True)
    p = ThesisPreset()
    with counted("simulating users") as bar:
        for u in range(users):
            tr, on = simulate_user(p, u, seed)
            name = p.users[u].name
            tr.save(out / f"{name}_training.npz")
            on.save(out / f"{name}_online.npz")
            bar(u + 1, users)
    write_text(out / "preset.json", p.to_json())
    say(f"wrote {users} users' sessions ({p.version}, seed {seed}) -> {out}")


@app.command()
def train(
    data: Annotated[Path, typer.Option("--data", help="Folder of simulated sessions.")],
    out: Annotated[Path, typer.Option("--out", help="Model JSON to write.")],
    users: Annotated[list[str] | None, typer.Option("--users", help="Users to train on (repeatable; default "
                                                                    "all).")] = None,
) -> None:
    """Build each user's radio map (mean RSS in dBm per trained posture) and choose the deterministic hybrid
    parameters (anchor subset, distance, k, p_s) on these users' sessions; positions in metres."""
    from inertia.cli.console import check_output, say
    from inertia.core.atomic import write_text
    from inertia.posture.online import train_model

    check_output(out)
    model = train_model(_pairs(data, users))
    write_text(out, model.to_json())
    say(f"model on {model.chosen_on}: target 1 {model.configs[0]}, target 2 {model.configs[1]}; mean PE on these "
        f"users {model.train_pe_cm:.1f} cm -> {out}")


@app.command()
def run(
    model: Annotated[Path, typer.Option("--model", help="Model JSON from 'inertia posture train'.")],
    input_file: Annotated[Path, typer.Option("--input", help="An online session (.npz or .parquet).")],
    out: Annotated[Path, typer.Option("--out", help="Output stream (.npz or .parquet).")],
) -> None:
    """Estimate T1/T2 positions (T<j>.est_pos, metres, world Z up) packet by packet from RSSI in dBm and
    accelerometers in m/s^2; time in s as the input's."""
    from inertia.cli.console import STREAM_SUFFIXES, check_output, say
    from inertia.core.stream import SensorStream
    from inertia.posture.online import PostureModel, run_recording

    check_output(out, suffixes=STREAM_SUFFIXES)
    res = run_recording(PostureModel.from_json(model), SensorStream.load(input_file))
    res.save(out)
    say(f"{len(res.time)} packets -> {out}")


@app.command()
def evaluate(
    data: Annotated[Path, typer.Option("--data", help="Folder of simulated sessions.")],
    json_out: Annotated[Path, typer.Option("--json", help="Write the result JSON here (PE in cm).")],
    thesis: Annotated[bool, typer.Option("--thesis/--no-thesis", help="Also the thesis's own protocol "
                                                                      "(Tables 2.2/2.3, fig. 2.6).")] = True,
) -> None:
    """The cross-user protocol (parameters chosen on the other users, scored on each held-out user): average
    position error (eq. 2.11) in cm of radio-only, accelerometer-only, hybrid and fusion, per movement, target,
    static and dynamic; positions in metres internally."""
    from inertia.cli.console import check_output, err_line, say
    from inertia.core.atomic import write_text
    from inertia.core.results import dumps
    from inertia.posture.thesis import evaluation_report

    check_output(json_out, "--json")
    rep = evaluation_report(_pairs(data, None), thesis=thesis, progress=lambda stage: err_line(f"... {stage}"))
    write_text(json_out, dumps(rep, indent=2))
    say(" ".join(f"{k}: {rep[k]['average_pe_cm']:.1f} cm;" for k in ("radio_only", "accelerometer_only", "hybrid",
                                                                     "fusion")) + f" JSON -> {json_out}")


@app.command()
def calibrate(
    json_out: Annotated[Path, typer.Option("--json", help="Write the scan JSON here (PE in cm).")],
    values: Annotated[list[float], typer.Option("--value", help="A candidate value of the parameter "
                                                                "(repeatable), in dB.")],
    parameter: Annotated[str, typer.Option("--parameter", help="RadioModel field scanned.")] = "fading_db",
    seed: Annotated[int, typer.Option("--seed", help="Seed of the calibration sessions.")] = 2014,
) -> None:
    """Run the thesis's protocol (hybrid, global optimisation) on the preset for each value of one free radio
    parameter (dB) and compare the average position errors in cm with Table 2.3 (9.1 / 12 cm)."""
    from inertia.cli.console import check_output, counted, say
    from inertia.core.atomic import write_text
    from inertia.core.results import dumps
    from inertia.posture.calibration import calibration_scan

    check_output(json_out, "--json")
    with counted("calibration") as bar:
        res = calibration_scan(values, parameter, seed, progress=bar)
    write_text(json_out, dumps(res, indent=2))
    for r in res["rows"]:
        say(f"{parameter}={r[parameter]:g}: deterministic {r['deterministic']['average_pe_cm']:.2f} cm, "
            f"probabilistic {r['probabilistic']['average_pe_cm']:.2f} cm, score {r['score']:.3f}")
    say(f"best {parameter} = {res['best']:g}; JSON -> {json_out}")
