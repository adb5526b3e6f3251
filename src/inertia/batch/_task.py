"""One input's work, as a worker runs it: the pipeline, the atomic write, the completion record.

A completion record (JSON, beside the outputs under ``.inertia-batch/``) is written, atomically, only after the
output is complete, and says which input (its size and modification time, or its SHA-256), which pipeline and
parameters, and which output. An input is *done* when its output exists and its record matches all three; so a
run killed at any moment (even inside a third-party ``save`` that is not atomic) is redone where it stopped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import socket
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inertia.batch.results import FileOutcome
from inertia.core.atomic import write_text
from inertia.core.errors import InertiaError, ValidationError

IDENTITIES = ("stat", "sha256")
RECORD_VERSION = 1


def _jsonable(value: Any) -> Any:
    """``value`` as JSON data, or its ``repr`` where JSON has no form for it (a callable, an array)."""
    try:
        return json.loads(json.dumps(value, allow_nan=False, sort_keys=True))
    except (TypeError, ValueError):
        return repr(value)


def _qualname(obj: Any) -> str:
    """``module.qualname`` of a function or class, or of an instance's class."""
    named = obj if hasattr(obj, "__qualname__") else type(obj)
    return f"{getattr(named, '__module__', '?')}.{named.__qualname__}"


def pipeline_fingerprint(pipeline: Callable[[Path], Any]) -> dict[str, Any]:
    """What identifies a pipeline in a completion record: ``{"name": module.qualname, "params": {...}}``.

    ``params`` comes from ``pipeline.get_params()`` when it has one (a scikit-learn-like estimator), else from its
    fields when it is a dataclass instance, else the arguments of a :func:`functools.partial`; a plain function
    has no parameters (changing its body does not invalidate earlier outputs: give it parameters that say so).
    """
    if isinstance(pipeline, functools.partial):
        return {"name": _qualname(pipeline.func),
                "params": {"args": _jsonable(list(pipeline.args)), "keywords": _jsonable(dict(pipeline.keywords))}}
    get_params = getattr(pipeline, "get_params", None)
    if callable(get_params):
        params = get_params()
    elif dataclasses.is_dataclass(pipeline) and not isinstance(pipeline, type):
        params = {f.name: getattr(pipeline, f.name) for f in dataclasses.fields(pipeline)}
    else:
        params = {}
    return {"name": _qualname(pipeline), "params": _jsonable(params)}


def input_identity(path: Path, identity: str) -> dict[str, Any]:
    """``{"size", "mtime_ns"}`` (``identity="stat"``) or ``{"size", "sha256"}`` of the file ``path``."""
    st = path.stat()
    if identity == "stat":
        return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(functools.partial(fh.read, 1 << 20), b""):
            h.update(block)
    return {"size": st.st_size, "sha256": h.hexdigest()}


@dataclass(frozen=True)
class Task:
    """One input to process (picklable: it travels to a Dask worker)."""

    index: int
    input: str
    output: str
    record: str
    output_name: str
    pipeline: Callable[[Path], Any]
    fingerprint: dict[str, Any]
    identity: str


def _expected_record(task: Task, ident: dict[str, Any]) -> dict[str, Any]:
    return {"version": RECORD_VERSION, "input": task.input, "identity": ident, "pipeline": task.fingerprint,
            "output": task.output_name}


def done_record(task: Task) -> dict[str, Any] | None:
    """``task``'s completion record when its output exists and the record matches the input (as it is now), the
    pipeline and the output; else None (the input is to be processed)."""
    out, rec = Path(task.output), Path(task.record)
    if not (out.is_file() and rec.is_file()):
        return None
    try:
        record = json.loads(rec.read_text(encoding="utf-8"))
        want = _expected_record(task, input_identity(Path(task.input), task.identity))
    except (OSError, ValueError):  # an unreadable or damaged record: not done, the output is written again
        return None
    if isinstance(record, dict) and all(record.get(k) == v for k, v in want.items()):
        return record
    return None


def _error(exc: BaseException) -> dict[str, str]:
    if isinstance(exc, InertiaError):
        kind = "inertia"
    elif isinstance(exc, OSError) and exc.errno is not None:
        kind = "environment"
    else:
        kind = "unexpected"
    err = {"type": type(exc).__name__, "message": " ".join(str(exc).splitlines()), "kind": kind}
    if kind == "unexpected":
        err["traceback"] = "".join(traceback.format_exception(exc))
    return err


def _warning_lines(caught: list[warnings.WarningMessage]) -> list[str]:
    return list(dict.fromkeys(f"{w.category.__name__}: {' '.join(str(w.message).splitlines())}" for w in caught))


def _write(result: Any, out: Path) -> None:
    save = getattr(result, "save", None)
    if not callable(save):
        raise TypeError(f"the pipeline returned a {type(result).__name__}, which has no save(path) method")
    out.parent.mkdir(parents=True, exist_ok=True)
    save(out)
    if not out.is_file():
        raise ValidationError(f"the result's save() did not write {str(out)!r}")


def _remove_stale(task: Task) -> None:
    """After a failure: what an earlier run left for this input (another input version or parameters) goes: the
    record, the output and the files the pipeline writes beside it (its optional ``companions(output)`` method
    lists them), so no output of an earlier run stands beside this run's failure."""
    companions = getattr(task.pipeline, "companions", None)
    extra = [Path(p) for p in companions(Path(task.output))] if callable(companions) else []
    for p in (Path(task.record), Path(task.output), *extra):
        with contextlib.suppress(OSError):
            p.unlink()


def run_task(task: Task, worker: str | None = None) -> FileOutcome:
    """Run the pipeline on ``task.input``, write its result to ``task.output`` and the completion record.

    Never raises for a failure of the input (inertia's errors, an ``OSError``, any ``Exception``): the outcome
    records it. ``KeyboardInterrupt`` and ``SystemExit`` stop the run as usual.
    """
    t0 = time.perf_counter()
    src, out = Path(task.input), Path(task.output)
    where = worker or f"{socket.gethostname()}:{os.getpid()}"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ident = input_identity(src, task.identity)  # before reading: a file changed meanwhile is redone
            result = task.pipeline(src)
            _write(result, out)
            n = getattr(result, "n", None)
            n_samples = int(n) if isinstance(n, int) else None
            seconds = time.perf_counter() - t0
            record = {**_expected_record(task, ident), "n_samples": n_samples, "seconds": round(seconds, 6),
                      "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
            Path(task.record).parent.mkdir(parents=True, exist_ok=True)
            write_text(task.record, json.dumps(record, indent=1, allow_nan=False))
        except Exception as exc:
            _remove_stale(task)
            return FileOutcome(task.input, "", "failed", seconds=time.perf_counter() - t0, error=_error(exc),
                               warnings=_warning_lines(caught), worker=where)
    return FileOutcome(task.input, task.output, "done", seconds=seconds, n_samples=n_samples,
                       warnings=_warning_lines(caught), worker=where)
