"""``inertia activity``: train, test and apply the threshold activity classifier; run the evaluation protocols."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

HELP = "Activity classification (thesis ch. 3): train, test, classify, evaluate."

app = typer.Typer(help=HELP, no_args_is_help=True, add_completion=False, rich_markup_mode=None)

DatasetOpt = Annotated[str, typer.Option("--dataset", help="dsads | hapt")]
DataDirOpt = Annotated[Path | None, typer.Option(
    "--data-dir", help="The dataset's own folder, laid out as in the data home (default: $INERTIA_DATA/<dataset>).")]
SubjectsOpt = Annotated[list[str] | None, typer.Option(
    "--subjects", help="Subject numbers (DSADS p1 = 1; HAPT users); repeat the option; default: all present.")]


def _load(dataset: str, data_dir: Path | None, subjects: list[str] | None) -> list:
    from inertia.activity.protocols.data import load_dsads, load_hapt
    from inertia.core.errors import ValidationError

    if dataset == "dsads":
        return load_dsads(data_dir, subjects)
    if dataset == "hapt":
        return load_hapt(data_dir, subjects)
    raise ValidationError(f"--dataset must be dsads or hapt, got {dataset!r}")


def _write_json(path: Path | None, data: dict) -> None:
    from inertia.core.atomic import write_text

    if path is not None:
        write_text(path, json.dumps(data, indent=2) + "\n")


@app.command()
def train(dataset: DatasetOpt, out: Annotated[Path, typer.Option("--out", help="The model (.json).")],
          data_dir: DataDirOpt = None, subjects: SubjectsOpt = None,
          nodes: Annotated[list[str] | None, typer.Option(
              "--nodes", help="Nodes to use (DSADS: torso, right_arm, left_arm, right_leg, left_leg; default all).")]
          = None) -> None:
    """Train the threshold classifier with the thesis's default grids and write the model as JSON.

    Reads accelerometers in m/s^2 (the dataset's own units converted once). The model lists p-feature thresholds
    (dimensionless), dev-feature thresholds in m/s^2, refinement lengths in s and the training rate in Hz.
    """
    from inertia.activity.model import train_model
    from inertia.cli.console import check_output, say

    check_output(out, suffixes=(".json",))
    recs = _load(dataset, data_dir, subjects)
    model = train_model(recs, nodes, dataset=dataset)
    model.save(out)
    say(f"trained on {dataset} subjects {', '.join(r.subject for r in recs)} at {model.rate_hz:g} Hz "
        f"({', '.join(model.feature_names())}) -> {out}")


@app.command()
def test(model_path: Annotated[Path, typer.Option("--model", help="A model written by train.")],
         dataset: DatasetOpt, data_dir: DataDirOpt = None, subjects: SubjectsOpt = None,
         json_out: Annotated[Path | None, typer.Option("--json", help="Write the scores as JSON.")] = None) -> None:
    """Score a model on labelled data: weighted F1 without and with null, per class, confusion matrix.

    F1, precision and recall are fractions (0-1); supports are sample counts. A recording at another rate than
    the model's (Hz) is resampled first (a note says so).
    """
    from inertia.activity.model import ActivityModel, test_model
    from inertia.activity.protocols.data import subjects_in
    from inertia.cli.console import check_output, err_line, say

    if json_out is not None:
        check_output(json_out, "--json", suffixes=(".json",))
    model = ActivityModel.load(model_path)
    subs = subjects or subjects_in(dataset, data_dir)
    seen = sorted(set(map(str, subs)) & set(map(str, model.trained_on.get("subjects", []))))
    if seen and model.trained_on.get("dataset") == dataset:
        err_line(f"warning: subject(s) {', '.join(seen)} were in the model's training set (a test on training data)")
    rep = test_model(model, _load(dataset, data_dir, subs))
    data = rep.summary()
    say(json.dumps(data, indent=2))
    _write_json(json_out, data)


@app.command()
def classify(model_path: Annotated[Path, typer.Option("--model", help="A model written by train.")],
             file: Annotated[Path, typer.Argument(help="A recording any inertia reader opens.")],
             out: Annotated[Path, typer.Option("--out", help="Labels: a CSV of time_s,label.")],
             nodes: Annotated[list[str] | None, typer.Option(
                 "--nodes", help="REC=MODEL: the recording's sensor REC is the model's node MODEL (repeat).")]
             = None) -> None:
    """Label every sample of a recording (null where no activity is detected).

    The accelerometers must be in m/s^2 (or a unit convertible to it); the labels CSV has time_s (time in s from
    the recording's clock) and label.
    """
    from inertia.activity.model import ActivityModel
    from inertia.cli.console import check_output, err_line, say
    from inertia.core.atomic import write_text
    from inertia.core.errors import ValidationError
    from inertia.io.open import open_recording

    check_output(out, suffixes=(".csv",))
    model = ActivityModel.load(model_path)
    mapping = {}
    for item in nodes or []:
        if "=" not in item:
            raise ValidationError(f"--nodes {item!r}: give REC=MODEL (a recording sensor = a model node)")
        k, v = item.split("=", 1)
        mapping[k] = v
    acc, rate = {}, None
    for stream in open_recording(file).values():
        for name in stream.channel_names:
            if stream.channel(name).kind != "acc":
                continue
            sensor = name.rsplit(".", 1)[0]
            if stream.rate is None:
                raise ValidationError(f"{file}: {name} is irregular; resample the recording first")
            acc[mapping.get(sensor, sensor)] = stream.channel(name).to_si().data
            rate = stream.rate
    if rate is None:
        raise ValidationError(f"{file}: no accelerometer channel found")
    labels, notes = model.classify(acc, rate)
    for n in notes:
        err_line(f"note: {n}")
    r = model.rate_hz
    write_text(out, "time_s,label\n" + "".join(f"{i / r:.6f},{lab}\n" for i, lab in enumerate(labels)))
    say(f"{labels.size} samples labelled -> {out}")


@app.command()
def evaluate(dataset: Annotated[str, typer.Option("--dataset", help="dsads | hapt | opportunity")],
             protocol: Annotated[str | None, typer.Option(
                 "--protocol", help="DSADS: within | loso (default loso); HAPT: loso; OPPORTUNITY: runs | loso "
                                    "(default runs: train Drill+ADL1-3, test ADL4-5 per subject).")] = None,
             data_dir: DataDirOpt = None, subjects: SubjectsOpt = None,
             json_out: Annotated[Path | None, typer.Option("--json", help="Write every score as JSON.")] = None,
             algorithms: Annotated[list[str] | None, typer.Option(
                 "--algorithms", help="threshold, knn1, knn3, ncc, lda, qda, hgb (repeat; default all).")] = None,
             peer: Annotated[str | None, typer.Option(
                 "--peer", help="acti-motus: compare it with our classifiers on DSADS's torso and right leg, "
                                "leave one subject out (needs the actimotus extra).")] = None,
             ) -> None:
    """Run every algorithm and node configuration under a protocol; print the mean F1w per configuration.

    F1w is a fraction (0-1); window lengths and refinement lengths are in s, accelerometers in m/s^2.
    OPPORTUNITY's irregular ~30 Hz runs are resampled to 30 Hz first; its configurations are the thesis's
    numbers 1-31 (fig. 3.7) on the nodes of fig. 3.1.
    """
    from inertia.activity.protocols.dsads import run_dsads
    from inertia.activity.protocols.hapt import run_hapt
    from inertia.activity.protocols.opportunity import run_opportunity
    from inertia.cli.console import check_output, counted, say
    from inertia.core.errors import ValidationError

    if json_out is not None:
        check_output(json_out, "--json", suffixes=(".json",))
    if protocol is None:
        protocol = "runs" if dataset == "opportunity" else "loso"
    if peer is not None:
        _evaluate_peer(peer, dataset, protocol, data_dir, subjects, algorithms, json_out)
        return
    with counted(f"{dataset} {protocol}") as progress:
        if dataset == "dsads":
            res = run_dsads(protocol, data_dir, subjects, algorithms=algorithms, progress=progress)
        elif dataset == "hapt":
            if protocol != "loso":
                raise ValidationError("HAPT runs leave-one-user-out only: --protocol loso")
            res = run_hapt(data_dir, subjects, algorithms=algorithms, progress=progress)
        elif dataset == "opportunity":
            res = run_opportunity(protocol, data_dir, subjects, algorithms=algorithms, progress=progress)
        else:
            raise ValidationError(f"--dataset must be dsads, hapt or opportunity, got {dataset!r}")
    for algo in res.scores:
        best = res.best(algo)
        say(f"{algo:10s} best configuration {best}: F1w {res.mean(algo, best):.3f}")
    for tag, rows in res.nested.items():
        say(f"nested {tag}: " + ", ".join(f"{s}: {r['configuration']} {r['threshold']:.3f}"
                                          for s, r in rows.items()))
    if json_out is not None:
        res.to_json(json_out)


def _evaluate_peer(peer: str, dataset: str, protocol: str, data_dir: Path | None, subjects: list[str] | None,
                   algorithms: list[str] | None, json_out: Path | None) -> None:
    from inertia.activity.protocols.peer import run_acti_motus_dsads
    from inertia.cli.console import counted, say
    from inertia.core.errors import ValidationError

    if peer != "acti-motus" or dataset != "dsads" or protocol != "loso":
        raise ValidationError("--peer acti-motus runs on --dataset dsads --protocol loso only")
    kw = {} if algorithms is None else {"algorithms": tuple(algorithms)}
    with counted("acti-motus vs inertia, DSADS loso") as progress:
        res = run_acti_motus_dsads(data_dir, subjects, progress=progress, **kw)
    folds = list(next(iter(res.scores.values())))
    say(f"F1w per fold ({', '.join(folds)}) and mean, units {' + '.join(res.units)}:")
    for m, byf in res.scores.items():
        say(f"{m:22s} " + " ".join(f"{byf[f]:.3f}" for f in folds) + f"  mean {res.mean(m):.3f}")
    if json_out is not None:
        res.to_json(json_out)
