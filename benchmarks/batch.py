"""Throughput of ``inertia.batch`` on a Dask LocalCluster (2 and 3 worker processes) against a plain sequential
loop, over the data home's BROAD trials and RepoIMU T-stick files, in one run, as JSON.

Each configuration reads every file, estimates its orientation (vqf, 9D) and writes one ``.npz`` per file:

- ``plain_loop``: ``for f in files: estimate_orientation(open_recording(f)).save(...)``, the baseline;
- ``sequential``: ``run_batch(..., backend="sequential")`` (the same loop with completion records and manifest);
- ``dask_N``: ``run_batch`` on a LocalCluster of N worker processes (one thread each), started beforehand and
  its workers' imports done: ``cluster_start_s`` (both) is reported apart, and ``with_start`` counts it in.

Every configuration runs after the same imports in the process that reads (``warm_up``).

Run: ``python benchmarks/batch.py [--workers 2 3] [--repeat 1]`` with ``INERTIA_DATA`` set. ``ratio`` is
``plain_loop`` seconds over the configuration's seconds (above 1: faster than the loop).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_home, emit


def inputs() -> list[Path]:
    home = data_home()
    files = sorted((home / "broad" / "data_mat").glob("*.mat")) + sorted((home / "repoimu" / "TStick").glob("*.csv"))
    if not files:
        sys.exit(f"no BROAD trials or RepoIMU T-stick files under {home} (set INERTIA_DATA)")
    return files


def plain_loop(files: list[Path], out: Path) -> tuple[float, int]:
    """Baseline: read, estimate, save, one file after another (no records, no manifest)."""
    from inertia.io.open import open_recording
    from inertia.orientation.api import estimate_orientation

    t0 = time.perf_counter()
    samples = 0
    for i, f in enumerate(files):
        stream = next(iter(open_recording(f).values()))
        res = estimate_orientation(stream)
        res.save(out / f"{i:03d}.npz")
        samples += res.n
    return time.perf_counter() - t0, samples


def warm_up() -> None:
    """Import what every file needs (vqf, scipy, the readers), so that no configuration pays it alone."""
    import inertia.io.broad
    import inertia.io.repoimu
    import inertia.orientation.api  # noqa: F401


def figures(seconds: float, n_files: int, samples: int, base: float) -> dict[str, float]:
    return {"seconds": round(seconds, 3), "files_per_s": round(n_files / seconds, 2),
            "samples_per_s": round(samples / seconds), "ratio": round(base / seconds, 3)}


def best(fn, repeat: int):
    runs = [fn() for _ in range(repeat)]
    return min(runs, key=lambda r: r[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--repeat", type=int, default=1, help="best of N runs per configuration")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # the data's known quirks (NaN optical samples) are not what is measured

    import distributed

    from inertia.batch import OrientationPipeline, run_batch
    from inertia.batch.runner import LOCAL_CLUSTER_OPTIONS

    files = inputs()
    pipe = OrientationPipeline()
    with tempfile.TemporaryDirectory(prefix="inertia-batch-bench-") as tmp:
        root = Path(tmp)

        def loop() -> tuple[float, int]:
            out = Path(tempfile.mkdtemp(dir=root))
            return plain_loop(files, out)

        def batch(**kw) -> tuple[float, int]:
            res = run_batch(files, pipe, Path(tempfile.mkdtemp(dir=root)), resume=False, **kw)
            assert res.n_failed == 0, res.failures
            return res.wall_time_s, res.n_samples

        warm_up()
        load_before = os.getloadavg()[0]
        base, samples = best(loop, args.repeat)
        results = {"files": len(files), "samples": samples,
                   "plain_loop": figures(base, len(files), samples, base)}
        t, _ = best(lambda: batch(backend="sequential"), args.repeat)
        results["sequential"] = figures(t, len(files), samples, base)
        for n in args.workers:
            t0 = time.perf_counter()
            with distributed.LocalCluster(n_workers=n, **LOCAL_CLUSTER_OPTIONS) as cluster, \
                    distributed.Client(cluster) as client:
                client.run(warm_up)
                start = time.perf_counter() - t0
                t, _ = best(lambda cluster=cluster: batch(scheduler=cluster.scheduler_address), args.repeat)
            results[f"dask_{n}"] = {**figures(t, len(files), samples, base), "cluster_start_s": round(start, 3),
                                    "with_start": figures(t + start, len(files), samples, base)}
    # other jobs on the machine slow every configuration and parallel ones most: the load says how busy it was
    emit({"what": "inertia orientation estimate (vqf 9D) over BROAD + RepoIMU T-stick, one .npz per file",
          "load_avg_1min": {"before": round(load_before, 2), "after": round(os.getloadavg()[0], 2)}, **results})


if __name__ == "__main__":
    main()
