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
             inputs: Annotated[list[Path], typer.Argument(
                 metavar="FILE_OR_DIR",
                 help="Recordings any inertia reader opens, or folders: walked for every file a reader knows "
                      "(hidden files and the --out folder left out).")],
             out: Annotated[Path, typer.Option(
                 "--out", help="One input file: a CSV of time_s,label (one row per sample). Several inputs or a "
                               "folder: the output folder (created if absent): <name>.labels.csv (start_s,end_s,"
                               "label runs), <name>.summary.json per input, cohort_summary.csv and "
                               "batch-manifest.json.")],
             nodes: Annotated[list[str] | None, typer.Option(
                 "--nodes", help="REC=MODEL: the recording's sensor REC is the model's node MODEL (repeat).")]
             = None,
             summary: Annotated[Path | None, typer.Option(
                 "--summary", help="One input file: also write its summary JSON (time in activity in s, bouts, "
                                   "wear time, per day), as a batch writes per input.")] = None,
             workers: Annotated[int | None, typer.Option(
                 "--workers", min=1, help="Batch: worker processes of a local Dask cluster (default: the CPUs); 1 "
                                          "runs the files one after another in this process.")] = None,
             scheduler: Annotated[str | None, typer.Option(
                 "--scheduler", help="Batch: address of a running Dask scheduler (tcp://HOST:8786).")] = None,
             chunk_rows: Annotated[int, typer.Option(
                 "--chunk-rows", min=1, help="Batch: rows per chunk when a Parquet recording is streamed (bounded "
                                             "memory).")] = 1 << 18,
             redo: Annotated[bool, typer.Option(
                 "--redo", help="Batch: recompute inputs an earlier run finished (default: skip them).")] = False,
             ) -> None:
    """Label every sample of one recording, or classify many on the batch runner and summarise each.

    The accelerometers must be in m/s^2 (or a unit convertible to it). One file: the labels CSV has time_s (time
    in s from the first sample) and label. A batch (several inputs or a folder, --out a folder) writes per
    recording the label runs (start_s, end_s in s), a summary (time in activity in s, bouts, wear time in s, per
    day) and cohort_summary.csv; Parquet recordings at the model's rate are streamed in chunks (bounded memory).
    Exit code 1 if any input failed (after the others finished).
    """
    from inertia.activity.model import ActivityModel
    from inertia.activity.streaming import ClassifyPipeline, classify_memory, read_acc
    from inertia.cli import _batch
    from inertia.cli.console import check_output, console, err_console, err_line, say
    from inertia.core.errors import ValidationError

    mapping = {}
    for item in nodes or []:
        if "=" not in item:
            raise ValidationError(f"--nodes {item!r}: give REC=MODEL (a recording sensor = a model node)")
        k, v = item.split("=", 1)
        mapping[k] = v
    if _batch.is_single_file(inputs, out):
        _batch.check_single_options(**{"--workers": workers, "--scheduler": scheduler, "--redo": redo})
        check_output(out, suffixes=(".csv",))
        if summary is not None:
            check_output(summary, "--summary", suffixes=(".json",))
        model = ActivityModel.load(model_path)
        acc, rate, meta = read_acc(inputs[0], mapping)
        rec = classify_memory(model, acc, rate, meta)
        for n in rec.notes:
            err_line(f"note: {n}")
        labels = rec.track.to_labels()
        r = model.rate_hz
        from inertia.core.atomic import write_text

        write_text(out, "time_s,label\n" + "".join(f"{i / r:.6f},{lab}\n" for i, lab in enumerate(labels)))
        if summary is not None:
            rec.summary(inputs[0].name)[0].to_json(summary)
        say(f"{labels.size} samples labelled -> {out}" + (f"; summary -> {summary}" if summary else ""))
        return
    if summary is not None:
        raise ValidationError("--summary applies to one input file; a batch writes <name>.summary.json per input")
    _batch.check_batch_out(out, (".csv", ".json"))
    from inertia.activity.cohort import write_cohort_csv
    from inertia.activity.streaming import cohort_summaries
    from inertia.batch import run_batch

    pipeline = ClassifyPipeline(str(model_path), tuple(sorted(mapping.items())), chunk_rows)
    backend = _batch.backend_for(workers, scheduler, lambda m: err_console.print(m, style="dim", markup=False))
    result = _batch.run_with_progress(
        lambda progress: run_batch(inputs, pipeline, out, suffix=".summary.json", resume=not redo,
                                   progress=progress, **backend),
        f"activity classify ({_batch.describe(backend)})", err_console)
    ok = [o for o in result.outcomes if o.status != "failed"]
    base = Path(result.base)
    failed = {Path(o.input).relative_to(base).as_posix() if Path(o.input).is_relative_to(base) else o.input:
              f"{o.error['type']}: {o.error['message']}" for o in result.failures}
    sums = cohort_summaries(result.out_dir, [o.output for o in ok])
    for s, o in zip(sums, ok, strict=True):
        s.name = Path(o.output).relative_to(result.out_dir).as_posix()[: -len(".summary.json")]
    table = write_cohort_csv(Path(result.out_dir) / "cohort_summary.csv", sums, failed)
    for t in _batch.summary_tables(result):
        console.print(t)
    say(f"{len(ok)} recordings summarised in {table}; manifest {result.manifest}; wall time "
        f"{result.wall_time_s:.1f} s")
    _batch.exit_if_failed(result, err_console, table, result.manifest)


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
