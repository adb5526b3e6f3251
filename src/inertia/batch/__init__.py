"""Batch processing of many recordings on Dask (``dask.distributed``) or sequentially: resumable, atomic, one
result file per input, per-file failures recorded. See ``docs/batch.md``.

Floor: above :mod:`inertia.orientation` and :mod:`inertia.datasets`, below the applications; it never imports the
CLI. ``dask`` and ``distributed`` come with the ``batch`` extra and are imported only when the Dask backend runs.
"""

from inertia.batch._inputs import InputSet, find_inputs, known_format, output_name
from inertia.batch.pipelines import OrientationPipeline
from inertia.batch.results import STATUSES, BatchProgress, BatchResult, FileOutcome, ProgressCallback
from inertia.batch.runner import BACKENDS, MANIFEST_NAME, STATE_DIR, dask_available, run_batch

__all__ = [
    "BACKENDS",
    "MANIFEST_NAME",
    "STATE_DIR",
    "STATUSES",
    "BatchProgress",
    "BatchResult",
    "FileOutcome",
    "InputSet",
    "OrientationPipeline",
    "ProgressCallback",
    "dask_available",
    "find_inputs",
    "known_format",
    "output_name",
    "run_batch",
]
