"""``inertia orientation``: estimate an orientation stream, run the BROAD/RepoIMU benchmark."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from rich.table import Table

from inertia.cli._streams import ResampleOpt

if TYPE_CHECKING:
    from rich.progress import TaskID

# run_benchmark's BROAD stages: vqf online/offline x 9D/6D, the madgwick grid, accel_inclination, throughput
BROAD_STAGES = 7

app = typer.Typer(help="Orientation estimation (vqf, madgwick, accel_inclination) and its benchmark.",
                  no_args_is_help=True, add_completion=False, rich_markup_mode=None)


@app.command()
def estimate(
    inputs: Annotated[list[Path], typer.Argument(
        metavar="FILE_OR_DIR",
        help="Recordings any inertia reader knows (BROAD .mat, RepoIMU .csv, .npz, ...), or folders: walked for "
             "every file a reader knows (hidden files and the --out folder left out).")],
    out: Annotated[Path, typer.Option(
        "--out", help="One input file: the output stream (.npz or .parquet) with <sensor>.quat. Several inputs or "
                      "a folder: the output folder (created if absent): one <input's relative path>.npz per input, "
                      "and batch-manifest.json.")],
    method: Annotated[str, typer.Option("--method", help="vqf | madgwick | accel_inclination")] = "vqf",
    sensor: Annotated[str | None, typer.Option("--sensor", help="Sensor name (default: the only IMU).")] = None,
    no_mag: Annotated[bool, typer.Option("--no-mag", help="6D: ignore the magnetometer.")] = False,
    offline: Annotated[bool, typer.Option("--offline", help="vqf: offline (forward-backward) variant.")] = False,
    beta: Annotated[float, typer.Option("--beta", help="madgwick: gain (rad/s).")] = 0.1,
    variant: Annotated[str, typer.Option("--variant", help="madgwick: original_c | fixed")] = "original_c",
    resample: ResampleOpt = None,
    reference: Annotated[str | None, typer.Option(
        "--reference", metavar="CHANNEL",
        help="A reference orientation channel of the file ([w, x, y, z] sensor to earth, e.g. opt.quat): report "
             "the estimate's total/heading/inclination RMSE against it in deg (heading only meaningful for 9D "
             "against an ENU reference); stored in the output's metadata['reference_errors'].")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", min=1, help="Batch: worker processes of a local Dask cluster (default: the CPUs); 1 runs the "
                                 "files one after another in this process.")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Batch: address of a running Dask scheduler (tcp://HOST:8786) instead of a local "
                            "cluster; its workers must see the input and output paths.")] = None,
    out_format: Annotated[str, typer.Option("--format", help="Batch: output format, npz | parquet.")] = "npz",
    redo: Annotated[bool, typer.Option(
        "--redo", help="Batch: recompute inputs an earlier run finished (default: skip those whose output and "
                       "completion record match the input file and these options).")] = False,
) -> None:
    """Estimate the orientation of each input's IMU; write one stream per input (<sensor>.quat: quaternion w, x, y, z
    scalar first, sensor to earth).

    One input file with --out FILE writes that file. Several inputs or a folder run as a batch (on Dask with the
    batch extra): a progress bar, a table of done/skipped/failed, exit code 1 if any input failed (after the others
    finished); a re-run skips the inputs already done.
    """
    from inertia.batch import OrientationPipeline
    from inertia.cli import _batch
    from inertia.cli.main import STREAM_SUFFIXES, check_output, console, err_console, say
    from inertia.core.errors import ValidationError

    pipeline = OrientationPipeline(method=method, sensor=sensor, use_mag=not no_mag, offline=offline, beta=beta,
                                   variant=variant, resample_hz=resample, reference=reference)
    if _batch.is_single_file(inputs, out):
        _batch.check_single_options(**{"--workers": workers, "--scheduler": scheduler, "--redo": redo,
                                       "--format": out_format != "npz"})
        check_output(out, suffixes=STREAM_SUFFIXES)
        res = pipeline(inputs[0])
        path = res.save(out)
        md = res.metadata
        say(f"{method} ({md['dimensions']}, frame {md['reference_frame']}): {res.n} samples -> {path}")
        if reference is not None:
            e = md["reference_errors"]
            say(f"against {reference}: RMSE total {e['total_rmse_deg']:.2f} deg, heading {e['heading_rmse_deg']:.2f}"
                f" deg, inclination {e['inclination_rmse_deg']:.2f} deg over {e['samples_used']} samples")
        return
    if out_format not in _batch.BATCH_FORMATS:
        raise ValidationError(f"--format {out_format!r}: give one of {', '.join(_batch.BATCH_FORMATS)}")
    _batch.check_batch_out(out, STREAM_SUFFIXES)
    from inertia.batch import run_batch

    backend = _batch.backend_for(workers, scheduler, lambda m: err_console.print(m, style="dim", markup=False))
    result = _batch.run_with_progress(
        lambda progress: run_batch(inputs, pipeline, out, suffix=f".{out_format}", resume=not redo,
                                   progress=progress, **backend),
        f"orientation {method} ({_batch.describe(backend)})", err_console)
    for table in _batch.summary_tables(result):
        console.print(table)
    warned = sum(1 for o in result.outcomes if o.warnings)
    if warned:
        say(f"{warned} input(s) raised warnings: listed per input in the manifest")
    say(f"{result.n_done + result.n_skipped} outputs in {result.out_dir}; manifest {result.manifest}; "
        f"wall time {result.wall_time_s:.1f} s")
    _batch.exit_if_failed(result, err_console, result.manifest)


@app.command()
def benchmark(
    broad: Annotated[Path, typer.Option("--broad", help="BROAD folder (its root or data_mat/): .mat trials.")],
    json_out: Annotated[Path, typer.Option("--json", help="Write the full result JSON here (RMSE in degrees, "
                                                          "throughput in samples/s).")],
    repoimu: Annotated[Path | None, typer.Option("--repoimu", help="RepoIMU folder (T-stick part: .csv "
                                                                   "trials).")] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Small grids (smoke test).")] = False,
    trial: Annotated[list[str] | None, typer.Option("--trial", help="Only this trial (repeatable).")] = None,
) -> None:
    """Run every method on BROAD (and RepoIMU), print the table, write the JSON.

    Reads BROAD's .mat trials (acc m/s^2, gyr rad/s, mag uT in the sensor frame; the optical reference as
    quaternions [w, x, y, z], sensor-to-world, world ENU) and, with --repoimu, RepoIMU's T-stick CSVs (acc
    m/s^2, gyr rad/s, mag a.u.; Vicon quaternions [w, x, y, z], sensor-to-marker-world, aligned once as the
    JSON's rule says). Writes the JSON and prints tables of RMSE in degrees with BROAD's error metrics
    (q_err = q_est * q_ref^-1 in the world frame: total 2 acos|w|, inclination, heading) and throughput in
    samples/s. Every estimate is 9D (with mag) or 6D (heading unobservable: compared on inclination).
    """
    from inertia.cli.console import check_output, console, say
    from inertia.core.atomic import write_text
    from inertia.evaluation.orientation import run_benchmark

    check_output(json_out, "--json")
    with _StageBar(repoimu is not None) as stage:
        res = run_benchmark(broad, repoimu_dir=repoimu, quick=quick, trials=trial or None, progress=stage)
    write_text(json_out, res.to_json())
    table = Table("method", "setting", "dims", "all total", "all incl", "undist. total", "dist. total",
                  "samples/s", title=f"BROAD, {len(res.trials)} trials (RMSE, deg)")

    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:.2f}"

    for row in res.table():
        thr = row["throughput"]
        table.add_row(escape(str(row["key"])), escape(str(row["setting"])), escape(str(row["dims"])),
                      f(row["all.total_rmse_deg"]),
                      f(row["all.inclination_rmse_deg"]), f(row["undisturbed.total_rmse_deg"]),
                      f(row["disturbed.total_rmse_deg"]), "-" if thr is None else f"{thr:,.0f}")
    console.print(table)
    repo = res.repoimu
    if repo.get("status") == "ok":
        g = repo["groups"]
        rt = Table("method", "incl. all", "incl. unsat.", "total unsat. (heading aligned once)", "heading unsat.",
                   title=f"RepoIMU T-stick, {len(g['all'])} trials, {len(g['unsaturated'])} unsaturated (RMSE, deg)")
        for key, m in repo["methods"].items():
            a, u = m["means"]["all"], m["means"]["unsaturated"]
            rt.add_row(escape(key), f(a["inclination_rmse_deg"]), f(u["inclination_rmse_deg"]), f(u["total_rmse_deg"]),
                       f(u["heading_rmse_deg"]))
        console.print(rt)
    say(f"wall time {res.wall_time_s:.1f} s; RepoIMU: {res.repoimu.get('status')} "
        f"{res.repoimu.get('reason', '')}; JSON -> {json_out}")


class _StageBar:
    """The benchmark's stage messages as counted bars on stderr: BROAD's stages, then RepoIMU's trials.

    :func:`~inertia.evaluation.orientation.run_benchmark` reports a message as each stage starts, without a count:
    the :data:`BROAD_STAGES` BROAD stages (``vqf online 9D`` ... ``throughput``), then ``repoimu: ...`` once and
    ``repoimu <trial>`` per RepoIMU trial (how many is known only at the end). A stage that starts ends the one
    before it.
    """

    def __init__(self, with_repoimu: bool) -> None:
        from inertia.cli.console import count_bar

        self._bar = count_bar()
        self._broad = self._bar.add_task("BROAD", total=BROAD_STAGES)
        self._repo = self._bar.add_task("RepoIMU T-stick", total=None, visible=with_repoimu, start=False)
        self._seen = {self._broad: 0, self._repo: 0}

    def __enter__(self) -> _StageBar:
        self._bar.__enter__()
        return self

    def __call__(self, message: str) -> None:
        if not message.startswith("repoimu"):
            self._start(self._broad, f"BROAD: {message}")
            return
        self._bar.update(self._broad, completed=BROAD_STAGES, description="BROAD")
        self._bar.start_task(self._repo)  # its clock starts with its first stage
        if message.startswith("repoimu:"):  # the set-up before the trials
            self._bar.update(self._repo, description=escape(f"RepoIMU T-stick{message.removeprefix('repoimu')}"))
        else:
            self._start(self._repo, f"RepoIMU {message.removeprefix('repoimu ')}")

    def _start(self, task: TaskID, label: str) -> None:
        self._seen[task] += 1
        self._bar.update(task, completed=self._seen[task] - 1, description=escape(label))

    def __exit__(self, *exc: object) -> None:
        if exc[0] is None:  # every stage done
            self._bar.update(self._broad, completed=BROAD_STAGES, description="BROAD")
            n = self._seen[self._repo]
            self._bar.update(self._repo, completed=n, total=n, description="RepoIMU T-stick")
        self._bar.__exit__(*exc)
