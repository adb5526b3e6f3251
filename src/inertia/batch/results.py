"""What a batch run reports: one :class:`FileOutcome` per input, :class:`BatchProgress` while it runs, and the
:class:`BatchResult` (written as the run's manifest JSON)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from inertia.core.results import ResultMixin

__all__ = ["STATUSES", "BatchProgress", "BatchResult", "FileOutcome", "ProgressCallback"]

STATUSES = ("done", "skipped", "failed")
"""``done``: computed and written in this run; ``skipped``: already done by an earlier run (its completion record
matches); ``failed``: no output written, the error recorded."""

ERROR_KINDS = ("inertia", "environment", "unexpected")
"""``inertia``: one of inertia's own errors (the input's fault: a damaged file, a value refused); ``environment``:
an ``OSError`` of the operating system (no space, no permission); ``unexpected``: anything else (a bug, a worker
that died), with its traceback in the manifest."""


@dataclass
class FileOutcome(ResultMixin):
    """The result of one input.

    Attributes
    ----------
    input : str
        The input file (absolute path).
    output : str
        The output file (absolute path); absent when ``status`` is ``"failed"``.
    status : str
        One of :data:`STATUSES`.
    seconds : float
        Wall time of the pipeline and the write on the worker (0 for a skipped input).
    n_samples : int or None
        Samples of the result (its ``n``), when it has one.
    error : dict or None
        For a failure: ``type`` (the exception's class name), ``message``, ``kind`` (one of ``ERROR_KINDS``) and,
        for an unexpected one, ``traceback``.
    warnings : list of str
        Distinct warnings the input raised (``Category: message``).
    worker : str or None
        Which worker ran it (a Dask worker's address, ``"sequential"``).
    """

    input: str
    output: str
    status: str
    seconds: float = 0.0
    n_samples: int | None = None
    error: dict[str, str] | None = None
    warnings: list[str] = field(default_factory=list)
    worker: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FileOutcome:
        return cls(**d)


@dataclass(frozen=True)
class BatchProgress(ResultMixin):
    """One progress report: ``finished`` of ``total`` inputs (done + skipped + failed so far), and the outcome
    that was just recorded (None for the first report, sent once the skipped inputs are known)."""

    total: int
    finished: int
    done: int
    skipped: int
    failed: int
    last: FileOutcome | None = None


ProgressCallback = Callable[[BatchProgress], None]


@dataclass
class BatchResult(ResultMixin):
    """A batch run: its outcomes (in input order) and how it ran.

    Attributes
    ----------
    outcomes : list of FileOutcome
        One per input, in the order of the inputs.
    backend : str
        ``"dask"`` or ``"sequential"``.
    n_workers : int or None
        Workers of the local cluster started for the run (None with a scheduler address or sequentially).
    scheduler : str or None
        The Dask scheduler's address used.
    pipeline : dict
        The pipeline's name and parameters (what a completion record must match).
    out_dir, base, manifest : str
        The output folder, the folder output names are relative to, and the manifest JSON written.
    ignored : list of str
        Files met in the input folders that no reader claims.
    wall_time_s : float
        Wall time of the whole run, cluster start included (s).
    started, finished : str
        ISO 8601 times (UTC).
    """

    outcomes: list[FileOutcome]
    backend: str
    n_workers: int | None
    scheduler: str | None
    pipeline: dict[str, Any]
    out_dir: str
    base: str
    manifest: str
    ignored: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    started: str = ""
    finished: str = ""
    inertia_version: str = ""
    complete: bool = True

    def _count(self, status: str) -> int:
        return sum(o.status == status for o in self.outcomes)

    @property
    def n_done(self) -> int:
        return self._count("done")

    @property
    def n_skipped(self) -> int:
        return self._count("skipped")

    @property
    def n_failed(self) -> int:
        return self._count("failed")

    @property
    def failures(self) -> list[FileOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def n_samples(self) -> int:
        """Samples of the results computed in this run (``done`` only)."""
        return sum(o.n_samples or 0 for o in self.outcomes if o.status == "done")

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["counts"] = {"total": len(self.outcomes), "done": self.n_done, "skipped": self.n_skipped,
                       "failed": self.n_failed}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> BatchResult:
        d = {k: v for k, v in d.items() if k != "counts"}
        d["outcomes"] = [FileOutcome.from_dict(o) for o in d["outcomes"]]
        return cls(**d)
