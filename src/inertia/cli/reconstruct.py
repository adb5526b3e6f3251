"""``inertia reconstruct``: build a shape database, reconstruct motions from five sensors, evaluate, run the
thesis's studies (ch. 5)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from inertia.cli.console import check_output, counted, say

HELP = "Motion reconstruction from 5 sensors by nearest-neighbour search (thesis ch. 5): database, run, evaluate."

app = typer.Typer(help=HELP, no_args_is_help=True, add_completion=False, rich_markup_mode=None)
experiment = typer.Typer(help="The studies of ch. 5.6: leave-one-task-family-out and the sweeps over k, features "
                              "and sensor sets (errors in cm and degrees, relative accuracy in %).",
                         no_args_is_help=True, add_completion=False, rich_markup_mode=None)
app.add_typer(experiment, name="experiment")

DbOpt = Annotated[Path, typer.Option("--db", help="A shape database written by `build-db` (.npz).")]
KOpt = Annotated[int, typer.Option("--k", min=1, help="Neighbours interpolated (eq. 5.30).")]
FeatOpt = Annotated[str, typer.Option("--features", help="Comma-separated subset of ro,rr,rh (gamma 1 each).")]
SensOpt = Annotated[str, typer.Option("--sensors", help="Comma-separated sensors, the pelvis included.")]
ALL_SENSORS = "pelvis,wrist_left,wrist_right,ankle_left,ankle_right"
SearchOpt = Annotated[str, typer.Option("--search", help="Neighbour search: fast (compiled exact search, the batch "
                                                         "path; float64 without numba), exact (part 1's float64 "
                                                         "path) or approx (FAISS candidates re-ranked, the "
                                                         "'ann' extra).")]


InputsOpt = Annotated[str, typer.Option("--inputs", help="Query features: ideal (from the mocap) or virtual "
                                                         "(simulated sensors, issue 21).")]
NoiseOpt = Annotated[str, typer.Option("--noise", help="IMU noise preset for virtual inputs (bmi160, mpu9250, "
                                                       "bmi270, lsm6dso, broad-aktos, ideal), turn-on biases "
                                                       "calibrated out.")]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the virtual sensors' errors.")]
OrientOpt = Annotated[str, typer.Option("--orientation", help="Virtual orientations: 9d (with magnetometer) or 6d.")]
QueryEveryOpt = Annotated[int, typer.Option("--query-every", min=1, help="Every n-th frame of a held-out family is a "
                                                                         "query (1: all).")]
StudyJsonOpt = Annotated[Path, typer.Option("--json", help="Write the study here (JSON).")]
GammaOpt = Annotated[str | None, typer.Option("--gamma", help="Per-feature gamma of eq. 5.29, e.g. "
                                                              "ro=1,rr=0.5,rh=0.25 (each in [0, 1]; overrides "
                                                              "--features).")]
RejectOpt = Annotated[float | None, typer.Option("--range-threshold", min=0.0, help="Drop a range longer than its "
                                                                                   "neighbours' prediction by more "
                                                                                   "than this, in m, and search "
                                                                                   "again (issue 21).")]
TemporalOpt = Annotated[float, typer.Option("--temporal-weight", min=0.0, help="Causal temporal consistency: "
                                                                               "weight per rad of mean segment "
                                                                               "angle to the previous frame's "
                                                                               "pose (0: off; issue 21).")]


def _model(noise: str, orientation: str):
    from inertia.core.errors import ValidationError
    from inertia.reconstruct.realistic import RealisticModel

    try:
        return RealisticModel(noise=noise, orientation=orientation.lower())
    except ValidationError as e:
        raise typer.BadParameter(str(e), param_hint="--noise/--orientation") from None


def _virtual(inputs: str, noise: str, seed: int, orientation: str):
    """None for ideal inputs, else ``features_of(i, motion)`` with the realistic features."""
    if inputs not in ("ideal", "virtual"):
        raise typer.BadParameter(f"choose ideal or virtual, not {inputs!r}", param_hint="--inputs")
    if inputs == "ideal":
        return None
    import numpy as np

    from inertia.reconstruct.realistic import synthesize_features

    model = _model(noise, orientation)

    def features_of(i, motion):  # test motion i draws from SeedSequence([seed, i])
        return synthesize_features(motion, model, np.random.SeedSequence([seed, i])).features

    return features_of


def _search(make, name: str):
    from inertia.core.errors import ValidationError

    try:
        return make(name)
    except ValidationError as e:
        raise typer.BadParameter(str(e), param_hint="--search") from None


def _gamma(features: str, gamma: str | None):
    """``--gamma ro=1,rr=0.5`` as a dict (features not named get 0), else the ``--features`` list."""
    if gamma is None:
        return features
    out = {"ro": 0.0, "rr": 0.0, "rh": 0.0}
    for part in gamma.split(","):
        name, _, value = part.partition("=")
        name = name.strip().lower()
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if name not in out or not 0.0 <= v <= 1.0:
            raise typer.BadParameter(f"expected feature=value pairs (ro, rr, rh; values in [0, 1]), got {part!r}",
                                     param_hint="--gamma")
        out[name] = v
    return out


def _robust(finder, range_threshold: float | None, temporal_weight: float):
    """``finder`` wrapped in a :class:`~inertia.reconstruct.robust.RobustSearch` when a robust step is on."""
    if range_threshold is None and temporal_weight == 0.0:
        return finder
    from inertia.core.errors import ValidationError
    from inertia.reconstruct.robust import RobustOptions, RobustSearch

    try:
        return RobustSearch(finder, RobustOptions(range_threshold_m=range_threshold,
                                                  temporal_weight=temporal_weight))
    except ValidationError as e:
        raise typer.BadParameter(str(e), param_hint="--search") from None


def _write_json(path: Path, data: dict) -> None:
    from inertia.core.atomic import write_text
    from inertia.core.results import dumps

    write_text(path, dumps(data, indent=2) + "\n")


@app.command("build-db")
def build_db(
    dirs: Annotated[list[Path], typer.Argument(metavar="BVH_DIR", help="Folders searched recursively for .bvh "
                                                                       "(symlinks followed), or BVH files.")],
    out: Annotated[Path, typer.Option("--out", help="The database file to write (.npz).")],
    extend: Annotated[bool, typer.Option("--extend", help="Add to the existing --out database: only files it does "
                                                          "not hold yet are read; its rows are kept as they are.")]
    = False,
) -> None:
    """Build a shape database (eqs. 5.10-5.11, 5.21) from motion-capture files; task labels from the dataset's
    json/cfg files when present, else from the file name.

    BVH centimetres are read as metres, Y up turned Z up; shapes are quaternions [w, x, y, z] relative to the
    pelvis, positions in metres in the pelvis frame."""
    from inertia.reconstruct.database import ShapeDatabase, build_database
    from inertia.reconstruct.protocols import find_motion_files, read_motions

    check_output(out, suffixes=(".npz",))
    files = find_motion_files(dirs)
    if not files:
        raise typer.BadParameter(f"no .bvh file under {', '.join(map(str, dirs))}", param_hint="BVH_DIR")
    t0 = time.perf_counter()
    base = ShapeDatabase.load(out) if extend and out.exists() else None
    if base is not None:
        held = {str(Path(r["file"]).resolve()) for r in base.recordings if r.get("file")}
        files = [f for f in files if str(f.resolve()) not in held]
    with counted("reading motions") as progress:
        motions = read_motions(files, progress=lambda i, n, _name: progress(i, n))
        if base is None:
            db = build_database(motions)
        else:
            db = base.extend(motions)
    db.metadata.setdefault("sources", [])
    db.metadata["sources"] = sorted(set(db.metadata["sources"]) | {str(d) for d in dirs})
    db.save(out)
    s = db.summary()
    say(f"{out}: {s['rows']} poses from {s['recordings']} recordings ({len(files)} read now, "
        f"{time.perf_counter() - t0:.1f} s); per family: "
        + ", ".join(f"{k} {v}" for k, v in s["rows_per_family"].items()))


@app.command()
def evaluate(
    db: DbOpt,
    test_dir: Annotated[list[Path], typer.Option("--test-dir", help="Folder(s) or BVH files of the test motions.")],
    json_out: Annotated[Path, typer.Option("--json", help="Write the result here (JSON).")],
    k: KOpt = 33,
    features: FeatOpt = "ro,rr,rh",
    sensors: SensOpt = ALL_SENSORS,
    bounds_every: Annotated[int, typer.Option("--bounds-every", min=0, help="Relative accuracy on every n-th "
                                                                            "frame (0: off).")] = 1,
    search: SearchOpt = "fast",
    inputs: InputsOpt = "ideal",
    noise: NoiseOpt = "bmi160",
    seed: SeedOpt = 0,
    orientation: OrientOpt = "9d",
    gamma: GammaOpt = None,
    range_threshold: RejectOpt = None,
    temporal_weight: TemporalOpt = 0.0,
) -> None:
    """Reconstruct every test motion against the database and score it; a test motion that is also in the
    database is left out of it for its own queries (the output lists these). --inputs virtual simulates the five
    sensors on each test motion (issue 21: VQF orientations, UWB ranges in m with body-blocking NLOS bias,
    barometric heights in m) instead of the ideal features.

    JSON keys: position_error_cm (eq. 5.33), orientation_error_deg (eq. 5.34, degrees), relative_accuracy_pct
    (eq. 5.41, %), joint_position_error_cm, jitter (m/s^3), frames, frames_per_s, per_task, excluded."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.evaluate import evaluate_motions
    from inertia.reconstruct.protocols import find_motion_files, read_motions
    from inertia.reconstruct.searches import search_named

    check_output(json_out, "--json")
    finder = _robust(_search(search_named, search), range_threshold, temporal_weight)
    weights = _gamma(features, gamma)
    database = ShapeDatabase.load(db)
    files = find_motion_files(test_dir)
    if not files:
        raise typer.BadParameter("no .bvh file found", param_hint="--test-dir")
    motions = list(read_motions(files))
    features_of = _virtual(inputs, noise, seed, orientation)
    with counted("reconstructing") as progress:
        res, _ = evaluate_motions(database, motions, k=k, gamma=weights, sensors=sensors,
                                  bounds_every=bounds_every, progress=progress, search=finder, batch_size=256,
                                  features_of=features_of)
    out = res.flat()
    out["inputs"] = {"inputs": inputs, **({"noise": noise, "seed": seed, "orientation": orientation}
                                          if features_of else {})}
    out["robust"] = {"range_threshold_m": range_threshold, "temporal_weight": temporal_weight}
    _write_json(json_out, out)
    m = res.metrics
    say(f"{res.frames} frames, {res.frames_per_s:.1f} frames/s ({search} search, batches of 256): "
        f"e^P {m['position_error_cm']:.2f} cm, "
        f"e^O {m['orientation_error_deg']:.2f} deg, relative accuracy {m['relative_accuracy_pct']:.1f} %")
    for note in res.excluded:
        say(f"excluded: {note}")


@app.command()
def run(
    db: DbOpt,
    input_file: Annotated[Path, typer.Option("--input", help="A recording (.npz/.parquet stream of <sensor>.quat, "
                                                             "<a>-<b>.range, <sensor>.baro) or a BVH (ideal "
                                                             "features from its mocap).")],
    out: Annotated[Path, typer.Option("--out", help="The reconstructed motion (.bvh).")],
    k: KOpt = 33,
    features: FeatOpt = "ro,rr,rh",
    sensors: SensOpt = ALL_SENSORS,
    search: SearchOpt = "fast",
    gamma: GammaOpt = None,
    range_threshold: RejectOpt = None,
    temporal_weight: TemporalOpt = 0.0,
) -> None:
    """Reconstruct a full-body motion from a recording and write it as BVH (pelvis at the origin, or on the
    input's pelvis trajectory for a BVH input).

    The recording's <sensor>.quat are segment-to-world quaternions [w, x, y, z] (world Z up), ranges in m,
    pressures in Pa. The BVH is written in centimetres, Y up, angles in degrees, as `inertia body export`."""
    from inertia.reconstruct import Reconstructor, ideal_features
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.output import motion_from_reconstruction
    from inertia.reconstruct.protocols import read_motion
    from inertia.reconstruct.recording import read_recording

    check_output(out, suffixes=(".bvh",))
    database = ShapeDatabase.load(db)
    origin = None
    if input_file.suffix.lower() == ".bvh":
        motion = read_motion(input_file)
        feats = ideal_features(motion, sensors)
        rate = motion.rate
        origin = motion.position("pelvis")
    else:
        feats, stream = read_recording(input_file, sensors)
        rate = stream.rate or 30.0
    from inertia.reconstruct.searches import search_named

    finder = _robust(_search(search_named, search), range_threshold, temporal_weight)
    recon = Reconstructor(database, sensors=sensors, k=k, gamma=_gamma(features, gamma), search=finder,
                          batch_size=256)
    with counted("reconstructing") as progress:
        rec = recon.reconstruct(feats, progress=progress)
    motion_out = motion_from_reconstruction(database.skeleton, rec, rate, origin=origin, source=str(input_file))
    motion_out.to_bvh(out)
    say(f"{out}: {motion_out.n_frames} frames at {rate:g} Hz ({', '.join(recon.sensors)}; k={k})")


@app.command("synth-inputs")
def synth_inputs(
    bvh: Annotated[Path, typer.Argument(metavar="BVH", help="The motion to put the virtual sensors on.")],
    out: Annotated[Path, typer.Option("--out", help="The recording to write (.npz or .parquet), read by `run`.")],
    noise: NoiseOpt = "bmi160",
    seed: SeedOpt = 0,
    orientation: OrientOpt = "9d",
) -> None:
    """Realistic sensor features of a motion in the recording format of `run` (issue 21): <sensor>.quat
    (segment-to-world [w, x, y, z], world Z up) from VQF on virtual IMUs (heading aligned once on a 3 s still
    stance before the take), <a>-<b>.range in m from virtual UWB with noise and a non-line-of-sight bias where the
    body blocks the path, <sensor>.baro in Pa from virtual barometers with noise and drift (offsets calibrated on
    the stance)."""
    from inertia.reconstruct.protocols import read_motion
    from inertia.reconstruct.realistic import synthesize_features
    from inertia.reconstruct.recording import write_recording

    check_output(out, suffixes=(".npz", ".parquet"))
    model = _model(noise, orientation)
    motion = read_motion(bvh)
    res = synthesize_features(motion, model, seed)
    write_recording(res.features, out, rate=motion.rate)
    blocked = ", ".join(f"{k} {100 * v:.0f} %" for k, v in res.nlos_fraction.items() if v > 0) or "none"
    say(f"{out}: {res.features.n_frames} frames at {motion.rate:g} Hz ({noise}, {orientation}, seed {seed}); "
        f"paths blocked: {blocked}")


@experiment.command("loto")
def loto_cmd(
    db: DbOpt,
    json_out: StudyJsonOpt,
    k: KOpt = 33,
    features: FeatOpt = "ro,rr,rh",
    sensors: SensOpt = ALL_SENSORS,
    query_every: QueryEveryOpt = 1,
    bounds_every: Annotated[int, typer.Option("--bounds-every", min=0, help="Relative accuracy on every n-th "
                                                                            "query (0: off).")] = 10,
    family: Annotated[list[str] | None, typer.Option("--family", help="Only these families (repeatable).")] = None,
) -> None:
    """Leave-one-task-family-out over the database (ideal features), per family and on average, with the files
    of every fold."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.experiments import loto

    check_output(json_out, "--json")
    database = ShapeDatabase.load(db)
    with counted("leave-one-family-out") as progress:
        def step(fam: str, done: int, total: int) -> None:
            progress(done, total)

        res = loto(database, k=k, sensors=sensors, gamma=features, query_every=query_every,
                   bounds_every=bounds_every, families=family, progress=step)
    _write_json(json_out, res.to_dict())
    for f in res.folds:
        m = f.evaluation.metrics
        say(f"{f.family:10s} {f.evaluation.frames:6d} frames {len(f.files):4d} files: e^P "
            f"{m['position_error_cm']:.2f} cm, e^O {m['orientation_error_deg']:.2f} deg, "
            f"rel. acc. {m['relative_accuracy_pct']:.1f} %")
    a = res.average
    say(f"average    e^P {a['position_error_cm']:.2f} cm, e^O {a['orientation_error_deg']:.2f} deg, rel. acc. "
        f"{a['relative_accuracy_pct']:.1f} %; {a['frames_per_s']:.1f} frames/s; {res.elapsed_s:.0f} s")


@experiment.command("realistic")
def realistic_cmd(
    db: DbOpt,
    json_out: StudyJsonOpt,
    k: KOpt = 33,
    noise: NoiseOpt = "bmi160",
    seed: SeedOpt = 0,
    query_every: QueryEveryOpt = 5,
    search: SearchOpt = "fast",
    uncalibrated: Annotated[bool, typer.Option("--uncalibrated", help="Keep the preset's turn-on biases, scale and "
                                                                      "cross-axis errors (datasheet tolerances).")]
    = False,
    online: Annotated[bool, typer.Option("--online", help="VQF online instead of offline.")] = False,
    warmup_s: Annotated[float, typer.Option("--warmup-s", min=0.0, help="Still stance before each take, in s "
                                                                        "(0: align and calibrate on the first "
                                                                        "second of the motion).")] = 3.0,
    headline: Annotated[bool, typer.Option("--headline", help="Only RO+RR+RH: ideal, 9D and 6D (no other "
                                                              "combinations, no budget).")] = False,
) -> None:
    """Ideal versus realistic features (issue 21) on the leave-one-task-family-out folds: RO, RO+RR, RO+RH and all
    with ideal and virtual 9D features, all with 6D orientations, and the error budget (one feature type realistic
    at a time). Errors in cm and degrees; needs the database's BVH files (the sensors are simulated on them)."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.experiments import FEATURE_SETS
    from inertia.reconstruct.protocols import motion_loader
    from inertia.reconstruct.realistic import RealisticModel
    from inertia.reconstruct.realistic_study import feature_study
    from inertia.reconstruct.searches import search_named

    check_output(json_out, "--json")
    finder = _search(search_named, search)
    model = _model(noise, "9d")
    model = RealisticModel(noise=model.noise, calibrate_imu=not uncalibrated, offline=not online, warmup_s=warmup_s)
    database = ShapeDatabase.load(db)
    with counted("realistic features study") as progress:
        res = feature_study(database, motion_loader(database), noise=noise, seed=seed, k=k, model=model,
                            query_every=query_every, search=finder, progress=lambda _w, d, t: progress(d, t),
                            budget=not headline, feature_sets=[("ro", "rr", "rh")] if headline else FEATURE_SETS)
    _write_json(json_out, res)
    for p in res["points"]:
        a = p["study"]["average"]
        say(f"{p['inputs']:7s} {p['orientation']:2s} {'+'.join(p['features']):9s} realistic "
            f"{'+'.join(p['realistic']) or '-':9s}: e^P {a['position_error_cm']:.2f} cm, e^O "
            f"{a['orientation_error_deg']:.2f} deg (mean over families)")


@experiment.command("robust")
def robust_cmd(
    db: DbOpt,
    json_out: StudyJsonOpt,
    table: Annotated[Path, typer.Option("--table", help="Realistic feature table (.npz) of every database row: read "
                                                        "when it exists, else synthesised (about 2 minutes on "
                                                        "Bandai) and written there.")],
    k: KOpt = 33,
    noise: NoiseOpt = "bmi160",
    seed: SeedOpt = 0,
    query_every: QueryEveryOpt = 6,
    inner_recordings: Annotated[int, typer.Option("--inner-recordings", min=1, help="Inner folds use every n-th "
                                                                                    "recording (whole takes) of "
                                                                                    "each training family.")] = 8,
    variant: Annotated[list[str] | None, typer.Option("--variant", help="plain, gamma, reject, temporal, combined "
                                                                        "(repeatable; default all).")] = None,
    family: Annotated[list[str] | None, typer.Option("--family", help="Only these held-out families "
                                                                      "(repeatable).")] = None,
    search: SearchOpt = "fast",
    chosen: Annotated[Path | None, typer.Option("--chosen", help="A previous `experiment robust` JSON: reuse its "
                                                                 "nested-CV settings per held-out family and only "
                                                                 "score (e.g. with --query-every 1).")] = None,
) -> None:
    """Robust matching (issue 21, item 2) against the plain method on the leave-one-task-family-out folds with
    realistic features: per-feature gamma, range rejection (threshold in m) and temporal consistency, each chosen by
    nested cross-validation on the training families only. Errors in cm and degrees."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.robust_study import VARIANTS, load_table, robust_study, save_table
    from inertia.reconstruct.searches import search_named

    check_output(json_out, "--json")
    _search(search_named, search)
    variants = list(variant) if variant else list(VARIANTS)
    bad = [v for v in variants if v not in VARIANTS]
    if bad:
        raise typer.BadParameter(f"unknown variant(s) {bad}: choose from {', '.join(VARIANTS)}",
                                 param_hint="--variant")
    database = ShapeDatabase.load(db)
    if table.exists():
        tab, summary = load_table(table, database.n_rows)
        say(f"{table}: realistic features of {tab.n_frames} rows (seed {summary.get('seed')})")
    else:
        from inertia.reconstruct.protocols import motion_loader
        from inertia.reconstruct.realistic import feature_table

        check_output(table, "--table", suffixes=(".npz",))
        with counted("synthesising the realistic features") as progress:
            tab, summary = feature_table(database, motion_loader(database), _model(noise, "9d"), seed,
                                         progress=progress)
        save_table(tab, table, summary)
    given = None
    if chosen is not None:
        import json

        from inertia.core.errors import FileFormatError

        try:
            given = {f["family"]: f["chosen"] for f in json.loads(chosen.read_text())["folds"]}
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise FileFormatError(chosen, f"not an `experiment robust` result ({e})", field="folds") from None
    with counted("robust matching study") as progress:
        res = robust_study(database, tab, k=k, query_every=query_every, inner_recordings=inner_recordings,
                           search_of=lambda: search_named(search), variants=variants, families=family,
                           chosen=given, progress=lambda _f, d, n: progress(d, n))
    res["table"] = {"path": str(table), "seed": summary.get("seed"), "model": summary.get("model")}
    _write_json(json_out, res)
    for f in res["folds"]:
        say(f"{f['family']:10s} " + ", ".join(f"{v} {s['position_error_cm']:.2f}" for v, s in f["scores"].items())
            + " cm")
    say("mean over families: " + ", ".join(f"{v} e^P {m['position_error_cm']:.2f} cm e^O "
                                           f"{m['orientation_error_deg']:.2f} deg" for v, m in res["mean"].items())
        + f"; {res['elapsed_s']:.0f} s")


@experiment.command("sweep")
def sweep_cmd(
    over: Annotated[str, typer.Argument(help="k | features | sensors")],
    db: DbOpt,
    json_out: Annotated[Path, typer.Option("--json", help="Write the sweep here (JSON).")],
    k: KOpt = 33,
    features: FeatOpt = "ro,rr,rh",
    sensors: SensOpt = ALL_SENSORS,
    query_every: QueryEveryOpt = 10,
    bounds_every: Annotated[int, typer.Option("--bounds-every", min=0, help="Relative accuracy on every n-th "
                                                                            "query (0: off).")] = 0,
) -> None:
    """One leave-one-task-family-out study per value of k (fig. 5.4), per feature combination (fig. 5.5) or per
    sensor configuration (figs. 5.6-5.7), on the same folds; timed in the output."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.experiments import sweep

    check_output(json_out, "--json")
    database = ShapeDatabase.load(db)
    t0 = time.perf_counter()
    with counted(f"sweep over {over}") as progress:
        res = sweep(database, over, k=k, sensors=sensors, features=features, query_every=query_every,
                    bounds_every=bounds_every, progress=lambda _w, d, n: progress(d, n))
    out = {"over": over, "query_every": query_every, "bounds_every": bounds_every,
           "elapsed_s": time.perf_counter() - t0, "points": [r.to_dict() for r in res]}
    _write_json(json_out, out)
    for r in res:
        a = r.average
        say(f"{r.name:50s} e^P {a['position_error_cm']:.2f} cm, e^O {a['orientation_error_deg']:.2f} deg "
            f"({r.elapsed_s:.0f} s)")


@app.command()
def figures(
    db: DbOpt,
    out: Annotated[Path, typer.Option("--out", help="Folder for the PNG/GIF files (created if absent).")],
    sweep_json: Annotated[list[Path] | None, typer.Option("--sweep", help="Sweep JSON files of `experiment "
                                                                          "sweep` to plot (repeatable).")] = None,
    k: KOpt = 33,
    animation_s: Annotated[float, typer.Option("--animation-s", min=0.0, help="Length of the held-out animation "
                                                                               "in seconds (0: none).")] = 3.0,
) -> None:
    """Figures of docs/reconstruct.md: juxtaposed stick figures (fig. 5.9) of one held-out frame per task family
    (metres, pelvis at the origin, Z up), a short animation, and the sweep bar charts (cm, degrees)."""
    from inertia.body.plot import animate, save_figure
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.experiments import held_out_poses
    from inertia.reconstruct.plots import plot_juxtaposed, plot_sweep
    from inertia.reconstruct.results import StudyResult

    out.mkdir(parents=True, exist_ok=True)
    database = ShapeDatabase.load(db)
    families = sorted({r["family"] for r in database.recordings})
    truth, est, titles = [], [], []
    for fam in families:
        rec_i = next(i for i, r in enumerate(database.recordings) if r["family"] == fam)
        n = database.recordings[rec_i]["n_frames"]
        t, e = held_out_poses(database, rec_i, [n // 2], k=k)
        truth.append(t[0])
        est.append(e[0])
        titles.append(f"{database.recordings[rec_i]['task']} ({fam})")
    import numpy as np

    fig = plot_juxtaposed(database.skeleton, np.stack(truth), np.stack(est), titles)
    say(str(save_figure(fig, out / "reconstruct_poses.png", dpi=60)))
    if animation_s > 0:
        rec_i = next(i for i, r in enumerate(database.recordings) if r["task"] == "walk-turn-left") \
            if any(r["task"] == "walk-turn-left" for r in database.recordings) else 0
        rate = float(database.recordings[rec_i]["rate"])
        n = min(int(animation_s * rate), database.recordings[rec_i]["n_frames"])
        t, e = held_out_poses(database, rec_i, np.arange(n), k=k)
        with counted("animation") as progress:
            say(str(animate(database.skeleton, t, out / "reconstruct_walk.gif", rate=rate, estimate=e, stride=3,
                            dpi=40, progress=progress)))
    for p in sweep_json or []:
        import json as _json

        data = _json.loads(p.read_text())
        pts = [StudyResult.from_dict(d) for d in data["points"]]
        horizontal = data["over"] == "sensors"
        fig = plot_sweep(pts, xlabel={"k": "k", "features": "features", "sensors": "sensor set"}[data["over"]],
                         horizontal=horizontal)
        say(str(save_figure(fig, out / f"reconstruct_sweep_{data['over']}.png", dpi=70)))


PeerInputsOpt = Annotated[str, typer.Option("--inputs", help="Peer inputs: ideal (from the mocap) or virtual "
                                                             "(simulated sensors, bmi160 calibrated, VQF 9D; the "
                                                             "network is trained on them too).")]


def _peer_tables(database, inputs: str, seed: int):
    """``{kind: None (ideal) or the realistic feature table}`` for a comma-separated ``--inputs``."""
    kinds = [s.strip() for s in inputs.split(",") if s.strip()]
    bad = [s for s in kinds if s not in ("ideal", "virtual")]
    if bad or not kinds:
        raise typer.BadParameter(f"choose ideal and/or virtual, not {inputs!r}", param_hint="--inputs")
    tables = {}
    for kind in kinds:
        if kind == "ideal":
            tables[kind] = None
            continue
        from inertia.reconstruct.protocols import motion_loader
        from inertia.reconstruct.realistic import RealisticModel, feature_table

        with counted("synthesising the sensors") as progress:
            tables[kind] = feature_table(database, motion_loader(database), RealisticModel(), seed,
                                         progress=progress)[0]
    return tables


@app.command("train-peer")
def train_peer_cmd(
    db: DbOpt,
    out: Annotated[Path, typer.Option("--out", help="The model file to write (.pt: weights, hyperparameters and "
                                                    "input normalisation).")],
    inputs: PeerInputsOpt = "ideal",
    seed: Annotated[int, typer.Option("--seed", help="Seed of the weights, the validation split and the virtual "
                                                     "sensors.")] = 0,
    epochs: Annotated[int, typer.Option("--epochs", min=1, help="Upper bound on training epochs (early stopping "
                                                                "on 10 % of the recordings).")] = 20,
    width: Annotated[int, typer.Option("--width", min=1, help="Hidden units per layer.")] = 256,
    depth: Annotated[int, typer.Option("--depth", min=1, help="Hidden layers.")] = 3,
) -> None:
    """Train the learned peer (issue 21): an MLP from the 5 sensors' RO (6D, relative to the pelvis), pelvis tilt,
    RR ranges in m and RH heights in m to every body segment's orientation (6D, loss on rotation matrices), on
    every row of the database. Needs the 'learned' extra (PyTorch CPU, Python 3.11); training time in s printed."""
    from inertia.core.errors import ValidationError
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.learned import PeerNetwork, train_peer

    check_output(out, suffixes=(".pt",))
    if inputs not in ("ideal", "virtual"):
        raise typer.BadParameter(f"choose ideal or virtual, not {inputs!r}", param_hint="--inputs")
    database = ShapeDatabase.load(db)
    table = _peer_tables(database, inputs, seed)[inputs]
    try:
        peer = train_peer(database, features=table, network=PeerNetwork(max_epochs=epochs, seed=seed, width=width,
                                                                         depth=depth))
    except ValidationError as e:
        raise typer.BadParameter(str(e), param_hint="--db") from None
    peer.info["inputs"] = inputs
    peer.save(out)
    n = peer.network
    say(f"{out}: {n.n_train_} training rows, {n.n_val_} validation rows; {n.n_epochs_} epochs (best {n.best_epoch_}, "
        f"validation angle {n.history_[n.best_epoch_ - 1]['val_angle_deg']:.2f} deg) in {n.train_s_:.1f} s")


@experiment.command("peer")
def peer_cmd(
    db: DbOpt,
    json_out: StudyJsonOpt,
    inputs: Annotated[str, typer.Option("--inputs", help="ideal, virtual or ideal,virtual (the peer is trained on "
                                                         "the same kind of features it is tested on).")] = "ideal",
    query_every: QueryEveryOpt = 1,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the networks and the virtual sensors.")] = 0,
    k: KOpt = 33,
    epochs: Annotated[int, typer.Option("--epochs", min=1, help="Upper bound on training epochs per fold.")] = 20,
    select: Annotated[bool, typer.Option("--select/--no-select", help="Choose width and depth per fold on an inner "
                                                                      "split of its training families.")] = True,
    select_epochs: Annotated[int, typer.Option("--select-epochs", min=1, help="Epochs per grid point on the inner "
                                                                              "split.")] = 3,
    family: Annotated[list[str] | None, typer.Option("--family", help="Only these families (repeatable).")] = None,
) -> None:
    """The learned peer and the nearest-neighbour method on the same leave-one-task-family-out folds, query
    frames and features (issue 21): e^P in cm, e^O in degrees, joint position error, jitter, training time in s,
    frames/s in batch and one frame at a time, per family and mean over families, in one JSON."""
    from inertia.reconstruct.database import ShapeDatabase
    from inertia.reconstruct.learned import PeerNetwork
    from inertia.reconstruct.learned_study import peer_study
    from inertia.reconstruct.searches import search_named

    check_output(json_out, "--json")
    database = ShapeDatabase.load(db)
    tables = _peer_tables(database, inputs, seed)
    with counted("peer study") as progress:
        res = peer_study(database, tables, query_every=query_every, seed=seed, k=k, search=search_named("fast"),
                         network=PeerNetwork(max_epochs=epochs), select=select, families=family,
                         select_epochs=select_epochs,
                         progress=lambda _w, d, t: progress(d, t))
    _write_json(json_out, res)
    for kind, r in res["inputs"].items():
        for method in ("peer", "nearest_neighbour"):
            a = r[method]["average"]
            say(f"{kind:7s} {method:17s}: e^P {a['position_error_cm']:.2f} cm, e^O {a['orientation_error_deg']:.2f} "
                f"deg (mean over families), {a['frames_per_s']:.0f} frames/s")
