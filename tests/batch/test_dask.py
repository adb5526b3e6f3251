"""inertia.batch on a Dask LocalCluster of 3 worker processes: the same results as the sequential loop, failures
recorded (inertia's, unexpected ones, a worker that dies), and a killed run resumed where it stopped; on synthetic
files and on the data home's BROAD and RepoIMU T-stick files."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from inertia.batch import MANIFEST_NAME, STATE_DIR, OrientationPipeline, run_batch
from tests.batch._support import CountingPipeline, assert_same_streams, calls_of, load_outputs, write_inputs
from tests.conftest import dataset_dir

distributed = pytest.importorskip("distributed", reason="the batch extra (dask, distributed) is not installed")

ROOT = Path(__file__).resolve().parents[2]
N_WORKERS = 3


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster of 3 worker processes for the module (a worker that dies is not retried elsewhere)."""
    import dask

    from inertia.batch.runner import LOCAL_CLUSTER_OPTIONS

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), distributed.LocalCluster(
            n_workers=N_WORKERS, **LOCAL_CLUSTER_OPTIONS) as c:
        yield c


def real_inputs(n_broad: int | None = None, n_tstick: int | None = None) -> list[Path]:
    """BROAD trials and RepoIMU T-stick files of the data home (the first n of each, or all)."""
    broad = sorted((dataset_dir("broad") / "data_mat").glob("*.mat"))[:n_broad]
    tstick = sorted((dataset_dir("repoimu") / "TStick").glob("TStick_*.csv"))[:n_tstick]
    assert broad and tstick
    return broad + tstick


def corrupted_copies(real: list[Path], folder: Path) -> list[Path]:
    """A truncated BROAD trial and a RepoIMU file cut after its header, named as their formats' files are."""
    folder.mkdir()
    mat = next(p for p in real if p.suffix == ".mat")
    csv = next(p for p in real if p.suffix == ".csv")
    bad_mat = folder / mat.name
    bad_mat.write_bytes(mat.read_bytes()[:3000])
    bad_csv = folder / "TStick_Test99_Trial1.csv"
    head = csv.read_bytes().split(b"\n")[:3]
    bad_csv.write_bytes(b"\n".join(head) + b"\n1.0;2.0;garbage\n")
    return [bad_mat, bad_csv]


# ---- synthetic inputs ------------------------------------------------------------------------------------------

def test_dask_gives_the_sequential_results(cluster, tmp_path: Path) -> None:
    names = [f"s{i}/rec.npz" for i in range(6)] + ["t.npz", "u/v/w.npz", "u/x.npz"]
    write_inputs(tmp_path / "in", names)
    (tmp_path / "calls").mkdir()
    pipe = CountingPipeline(str(tmp_path / "calls"), delay_s=0.2)
    seq = run_batch([tmp_path / "in"], pipe, tmp_path / "seq", backend="sequential")
    par = run_batch([tmp_path / "in"], pipe, tmp_path / "par", scheduler=cluster.scheduler_address)
    assert (seq.n_done, par.n_done, par.n_failed) == (9, 9, 0)
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(tmp_path / "par"))
    assert [o.input for o in par.outcomes] == [o.input for o in seq.outcomes]
    workers = {o.worker for o in par.outcomes}
    assert len(workers) >= 2 and all(w.startswith("tcp://") for w in workers), workers
    assert len(calls_of(tmp_path / "calls")) == 18


def test_dask_records_every_kind_of_failure(cluster, tmp_path: Path) -> None:
    write_inputs(tmp_path / "in", ["ok1.npz", "ok2.npz", "bug.npz", "format.npz", "dies.npz"])
    (tmp_path / "in" / "damaged.npz").write_bytes(b"PK\x05\x06" + bytes(18))
    (tmp_path / "calls").mkdir()
    calls = str(tmp_path / "calls")
    seen = []
    run = run_batch([tmp_path / "in"], CountingPipeline(calls, fail_on=("bug.npz",)), tmp_path / "out",
                    scheduler=cluster.scheduler_address, progress=seen.append)
    run2 = run_batch([tmp_path / "in" / "format.npz", tmp_path / "in" / "dies.npz", tmp_path / "in" / "ok1.npz"],
                     CountingPipeline(calls, fail_on=("format.npz",), fail_with="format"), tmp_path / "out2",
                     scheduler=cluster.scheduler_address)
    run3 = run_batch([tmp_path / "in" / "dies.npz", tmp_path / "in" / "ok2.npz"],
                     CountingPipeline(calls, fail_on=("dies.npz",), fail_with="exit"), tmp_path / "out3",
                     scheduler=cluster.scheduler_address)
    got = {(Path(f.input).name, f.error["type"], f.error["kind"]) for r in (run, run2, run3) for f in r.failures}
    assert got == {("bug.npz", "RuntimeError", "unexpected"), ("damaged.npz", "FileFormatError", "inertia"),
                   ("format.npz", "FileFormatError", "inertia"), ("dies.npz", "KilledWorker", "unexpected")}
    assert (run.n_done, run2.n_done, run3.n_done) == (4, 2, 1)  # the others went on
    assert seen[-1].failed == 2 and seen[-1].finished == 6
    damaged = next(f for f in run.failures if Path(f.input).name == "damaged.npz")
    assert "damaged.npz" in damaged.error["message"]


# ---- the data home's BROAD and RepoIMU T-stick files ----------------------------------------------------------

@pytest.mark.realdata
def test_real_files_on_a_local_cluster_of_3(cluster, tmp_path: Path) -> None:
    real = real_inputs(n_broad=4, n_tstick=4)
    bad = corrupted_copies(real, tmp_path / "corrupt")
    files = real + bad
    seq = run_batch(files, OrientationPipeline(), tmp_path / "seq", backend="sequential")
    par = run_batch(files, OrientationPipeline(), tmp_path / "par", scheduler=cluster.scheduler_address)
    assert par.backend == "dask" and len({o.worker for o in par.outcomes}) > 1
    for res in (seq, par):
        assert (res.n_done, res.n_failed) == (len(real), 2)
        assert sorted(Path(f.input).name for f in res.failures) == sorted(p.name for p in bad)
        assert all(f.error["kind"] == "inertia" and f.error["type"] == "FileFormatError" for f in res.failures)
        assert all(Path(f.input).name in f.error["message"] for f in res.failures)
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(tmp_path / "par"))
    assert par.n_samples == seq.n_samples > 100_000


_KILLED_RUN = textwrap.dedent("""
    import sys
    from inertia.batch import run_batch
    from tests.batch._support import CountingPipeline
    files, out, calls = sys.argv[1].split(","), sys.argv[2], sys.argv[3]
    run_batch(files, CountingPipeline(calls, delay_s=0.5), out, n_workers=3)
    """)


def _records(out: Path) -> int:
    state = out / STATE_DIR
    return sum(1 for _ in state.rglob("*.json")) if state.is_dir() else 0


def _group_gone(pgid: int, within_s: float) -> bool:
    """Whether every process of the group ``pgid`` has ended (zombies reaped) within ``within_s`` seconds."""
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.realdata
def test_a_killed_run_is_finished_where_it_stopped(cluster, tmp_path: Path) -> None:
    files = real_inputs(n_broad=5, n_tstick=5)
    out, calls = tmp_path / "out", tmp_path / "calls"
    calls.mkdir()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT)])}
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_RUN, ",".join(map(str, files)), str(out), str(calls)],
                            env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while _records(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, f"the run ended before it was killed: {proc.stderr.read().decode()[-2000:]}"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run and its cluster's worker processes: one process group
        proc.wait()
    assert _group_gone(proc.pid, within_s=20), "a process of the killed run is still running"
    done_before = _records(out)
    calls_before = len(calls_of(calls))
    assert 3 <= done_before < len(files)
    assert not (out / MANIFEST_NAME).exists()  # it never finished

    resumed = run_batch(files, CountingPipeline(str(calls), delay_s=0.5), out, scheduler=cluster.scheduler_address)
    assert (resumed.n_skipped, resumed.n_done, resumed.n_failed) == (done_before, len(files) - done_before, 0)
    assert len(calls_of(calls)) - calls_before == len(files) - done_before  # only what was missing was computed
    assert not [p for p in out.rglob("*.tmp")]  # what the kill left half-written is gone
    seq = run_batch(files, OrientationPipeline(), tmp_path / "seq", backend="sequential")
    assert seq.n_done == len(files)
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(out))


@pytest.mark.realdata
@pytest.mark.slow
def test_all_broad_and_tstick_files_on_3_workers(cluster, tmp_path: Path) -> None:
    files = real_inputs()
    broad, tstick = dataset_dir("broad") / "data_mat", dataset_dir("repoimu") / "TStick"
    seq = run_batch([broad, tstick], OrientationPipeline(), tmp_path / "seq", backend="sequential")
    par = run_batch([broad, tstick], OrientationPipeline(), tmp_path / "par", scheduler=cluster.scheduler_address)
    assert seq.n_done == par.n_done == len(files) and par.n_failed == 0
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(tmp_path / "par"))
    again = run_batch([broad, tstick], OrientationPipeline(), tmp_path / "par", scheduler=cluster.scheduler_address)
    assert (again.n_skipped, again.n_done) == (len(files), 0)
    shutil.rmtree(tmp_path / "seq")
