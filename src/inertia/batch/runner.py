"""Map a pipeline over many recordings, on Dask (``dask.distributed``) or sequentially, resumably.

:func:`run_batch` gives every input one output file under ``out_dir`` (named from the input's path relative to
the inputs' common folder, see :func:`inertia.batch.output_name`), written atomically, with a completion record;
records a per-file failure without stopping the others; skips inputs an earlier run finished (same input size and
modification time, or SHA-256, same pipeline and parameters); and writes the run's manifest JSON
(:data:`MANIFEST_NAME`). The library never prints: progress goes to the ``progress`` callback.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import time
import uuid
from collections.abc import Callable, Iterable, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import inertia
from inertia.batch._inputs import InputSet, find_inputs, output_name
from inertia.batch._task import IDENTITIES, Task, _error, done_record, pipeline_fingerprint, run_task
from inertia.batch.results import BatchProgress, BatchResult, FileOutcome, ProgressCallback
from inertia.core.atomic import write_text
from inertia.core.errors import ValidationError

__all__ = ["BACKENDS", "LOCAL_CLUSTER_OPTIONS", "MANIFEST_NAME", "STATE_DIR", "dask_available", "run_batch"]

BACKENDS = ("dask", "sequential")
STATE_DIR = ".inertia-batch"  # completion records and the lock, under the output folder
MANIFEST_NAME = "batch-manifest.json"
LOCAL_CLUSTER_OPTIONS: dict[str, Any] = {
    "threads_per_worker": 1,  # the filters hold the GIL: one process per input at a time
    "processes": True,
    "dashboard_address": None,
    # the scheduler's health/metrics HTTP server on any free port of localhost (its default, 8787, warns when taken)
    "scheduler_kwargs": {"dashboard_address": "127.0.0.1:0"},
    "silence_logs": logging.ERROR,
}
"""How :func:`run_batch` starts its ``LocalCluster`` (the benchmark and the tests start theirs alike)."""
SCHEDULER_TIMEOUT_S = 20  # how long to try to reach a scheduler address before giving up
_SUFFIX_RE = re.compile(r"^(\.[A-Za-z0-9]+)+$")  # ".npz", or a compound suffix such as ".summary.json"


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported (the ``batch`` extra: ``pip install 'inertia[batch]'``)."""
    import importlib.util

    return importlib.util.find_spec("distributed") is not None


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _prepare_out_dir(out_dir: Path) -> Path:
    if out_dir.exists() and not out_dir.is_dir():
        raise ValidationError(f"output folder {str(out_dir)!r} is a file: give a folder")
    if not out_dir.exists():
        parent = out_dir.parent if str(out_dir.parent) else Path(".")
        if not parent.is_dir():
            raise ValidationError(f"output folder {str(out_dir)!r}: its folder {str(parent)!r} does not exist "
                                  "(create it first)")
        try:
            out_dir.mkdir()
        except FileExistsError:
            pass
        except OSError as exc:
            raise ValidationError(f"output folder {str(out_dir)!r} cannot be created: {exc.strerror}") from exc
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise ValidationError(f"output folder {str(out_dir)!r} is not writable")
    return out_dir.resolve()


def _check_args(backend: str, suffix: str, identity: str, n_workers: int | None, scheduler: str | None) -> None:
    if backend not in BACKENDS:
        raise ValidationError(f"unknown batch backend {backend!r}; known: {', '.join(BACKENDS)}")
    if not _SUFFIX_RE.match(suffix):
        raise ValidationError(f"output suffix {suffix!r}: give a file suffix such as '.npz'")
    if identity not in IDENTITIES:
        raise ValidationError(f"unknown input identity {identity!r}; known: {', '.join(IDENTITIES)}")
    if n_workers is not None and (isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1):
        raise ValidationError(f"n_workers must be a whole number >= 1, not {n_workers!r}")
    if scheduler is not None and n_workers is not None:
        raise ValidationError("give n_workers (a local cluster) or scheduler (an existing one), not both")
    if backend == "sequential" and (scheduler is not None or n_workers not in (None, 1)):
        raise ValidationError("the sequential backend runs in this process: n_workers and scheduler do not apply")


def _remove_stale_temps(paths: Iterable[Path]) -> None:
    """Temporary files a killed run left beside its outputs (``.<name>.<random>.tmp``, see inertia.core.atomic)."""
    by_dir: dict[Path, set[str]] = {}
    for p in paths:
        by_dir.setdefault(p.parent, set()).add(p.name)
    for folder, names in by_dir.items():
        try:
            entries = os.listdir(folder)
        except OSError:  # not created yet
            continue
        for entry in entries:
            if entry.startswith(".") and entry.endswith(".tmp"):
                stem = entry[1:-4].rsplit(".", 1)[0]
                if stem in names:
                    with contextlib.suppress(OSError):
                        (folder / entry).unlink()


def _tasks(inputs: InputSet, pipeline: Callable[[Path], Any], out_dir: Path, suffix: str,
           identity: str) -> list[Task]:
    fingerprint = pipeline_fingerprint(pipeline)
    tasks = []
    for i, f in enumerate(inputs.files):
        name = output_name(inputs.relative(f), suffix)
        tasks.append(Task(index=i, input=str(f), output=str(out_dir / name),
                          record=str(out_dir / STATE_DIR / name.with_name(name.name + ".json")),
                          output_name=name.as_posix(), pipeline=pipeline, fingerprint=fingerprint,
                          identity=identity))
    return tasks


def _on_worker(task: Task) -> FileOutcome:
    from distributed import get_worker

    return run_task(task, worker=get_worker().address)


def _run_sequential(tasks: Sequence[Task], record: Callable[[Task, FileOutcome], None]) -> None:
    for t in tasks:
        record(t, run_task(t, worker="sequential"))


def _run_dask(tasks: Sequence[Task], record: Callable[[Task, FileOutcome], None], n_workers: int | None,
              scheduler: str | None) -> int | None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ValidationError("the dask backend needs dask.distributed: pip install 'inertia[batch]' (or run the "
                              "sequential backend)") from None
    with contextlib.ExitStack() as stack:
        if scheduler is not None:
            try:
                client = stack.enter_context(Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s"))
            except (OSError, TimeoutError, ValueError) as exc:
                raise ValidationError(f"could not connect to the Dask scheduler {scheduler!r}: {exc}") from exc
        else:
            n_workers = n_workers or max(1, min(os.cpu_count() or 1, len(tasks)))
            cluster = stack.enter_context(LocalCluster(n_workers=n_workers, **LOCAL_CLUSTER_OPTIONS))
            client = stack.enter_context(Client(cluster))
        token = uuid.uuid4().hex[:8]
        futures = client.map(_on_worker, list(tasks), key=[f"inertia-batch-{token}-{t.index}" for t in tasks],
                             pure=False)
        by_key = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        for fut in as_completed(futures):
            task = by_key[fut.key]
            try:
                outcome = fut.result()
            except Exception as exc:  # the worker died (KilledWorker) or the cluster went away
                outcome = FileOutcome(task.input, "", "failed", error=_error(exc))
            record(task, outcome)
        return n_workers if scheduler is None else None


def run_batch(
    inputs: Sequence[str | PathLike[str]] | InputSet,
    pipeline: Callable[[Path], Any],
    out_dir: str | PathLike[str],
    *,
    suffix: str = ".npz",
    backend: str = "dask",
    n_workers: int | None = None,
    scheduler: str | None = None,
    progress: ProgressCallback | None = None,
    resume: bool = True,
    identity: str = "stat",
) -> BatchResult:
    """Run ``pipeline`` on every input file and write one result per input under ``out_dir``.

    Parameters
    ----------
    inputs : sequence of path, or InputSet
        Files and folders (folders are walked for files a reader knows, see :func:`inertia.batch.find_inputs`;
        the output folder is never walked), or an :class:`~inertia.batch.InputSet` already found.
    pipeline : callable
        ``pipeline(path) -> result``, where ``result`` has ``save(path)`` (a
        :class:`~inertia.core.stream.SensorStream`, or any result object of inertia); picklable for Dask (a
        module-level function or a dataclass instance such as :class:`~inertia.batch.OrientationPipeline`). Its
        name and parameters (``get_params()``, or its dataclass fields) are part of each completion record.
    out_dir : path
        Output folder (created if absent; its parent must exist). Input ``base/a/x.csv`` gives
        ``out_dir/a/x.csv<suffix>``; records live in ``out_dir/.inertia-batch/``, the manifest is
        ``out_dir/batch-manifest.json``.
    suffix : str
        Output suffix, passed to ``result.save`` in the file name (``".npz"`` or ``".parquet"`` for streams).
    backend : {"dask", "sequential"}
        ``"dask"``: a ``dask.distributed`` ``LocalCluster`` of ``n_workers`` worker processes (one thread each;
        default: the CPUs, at most one per input), or the cluster at ``scheduler``. ``"sequential"``: a plain loop
        in this process.
    n_workers : int, optional
        Workers of the local cluster.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); its workers must see the input and output
        paths and have inertia installed.
    progress : callable, optional
        Called with a :class:`~inertia.batch.BatchProgress` once the skipped inputs are known and after each input.
    resume : bool
        Skip inputs whose output and completion record match (default). ``False`` recomputes every input.
    identity : {"stat", "sha256"}
        How a record recognises its input: size and modification time (default, free), or size and SHA-256
        (reads every input once more, survives a copy that changes modification times).

    Returns
    -------
    BatchResult
        One outcome per input (``done``, ``skipped`` or ``failed`` with the error's type, message and kind), also
        written as the manifest.

    Raises
    ------
    ValidationError
        An argument out of range, no input, a missing input path, an output folder that cannot be written, another
        run holding the output folder, or an unreachable scheduler. A failing *input* never raises: it is
        recorded, and the other inputs go on.
    """
    from filelock import FileLock, Timeout

    _check_args(backend, suffix, identity, n_workers, scheduler)
    t0 = time.perf_counter()
    started = _now()
    out = _prepare_out_dir(Path(out_dir))
    found = inputs if isinstance(inputs, InputSet) else find_inputs(inputs, exclude=[out])
    state = out / STATE_DIR
    state.mkdir(exist_ok=True)
    lock = FileLock(state / "lock", timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise ValidationError(f"another batch run is writing into {str(out)!r} (it holds {str(state / 'lock')!r}); "
                              "wait for it to finish or choose another output folder") from None
    try:
        tasks = _tasks(found, pipeline, out, suffix, identity)
        _remove_stale_temps([out / MANIFEST_NAME, *(Path(p) for t in tasks for p in (t.output, t.record))])
        outcomes: list[FileOutcome | None] = [None] * len(tasks)
        pending: list[Task] = []
        for t in tasks:
            rec = done_record(t) if resume else None
            if rec is None:
                pending.append(t)
            else:
                n = rec.get("n_samples")
                outcomes[t.index] = FileOutcome(t.input, t.output, "skipped",
                                                n_samples=n if isinstance(n, int) else None)
        counts = {"done": 0, "skipped": len(tasks) - len(pending), "failed": 0}

        def report(last: FileOutcome | None) -> None:
            if progress is not None:
                progress(BatchProgress(len(tasks), sum(counts.values()), counts["done"], counts["skipped"],
                                       counts["failed"], last))

        def record(task: Task, outcome: FileOutcome) -> None:
            outcomes[task.index] = outcome
            counts[outcome.status] += 1
            report(outcome)

        result = BatchResult([], backend, None, scheduler, tasks[0].fingerprint if tasks else
                             pipeline_fingerprint(pipeline), str(out), str(found.base), str(out / MANIFEST_NAME),
                             ignored=[str(p) for p in found.ignored], started=started,
                             inertia_version=inertia.__version__, complete=False)
        report(None)
        try:
            if pending and backend == "dask":
                result.n_workers = _run_dask(pending, record, n_workers, scheduler)
            elif pending:
                _run_sequential(pending, record)
            result.complete = True
        finally:
            result.outcomes = [o for o in outcomes if o is not None]
            result.wall_time_s = round(time.perf_counter() - t0, 6)
            result.finished = _now()
            write_text(out / MANIFEST_NAME, result.to_json())
        return result
    finally:
        lock.release()
