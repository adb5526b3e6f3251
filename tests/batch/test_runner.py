"""inertia.batch on small synthetic inputs, sequential backend: naming, walking, resuming, failures, manifest."""

from __future__ import annotations

import errno
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from inertia.batch import (
    MANIFEST_NAME,
    STATE_DIR,
    BatchProgress,
    BatchResult,
    OrientationPipeline,
    find_inputs,
    output_name,
    run_batch,
)
from inertia.core.errors import ValidationError
from inertia.core.stream import Channel
from tests.batch._support import (
    CountingPipeline,
    NoSave,
    assert_same_streams,
    calls_of,
    imu_stream,
    load_outputs,
    write_inputs,
)

NAMES = ["a/x.npz", "b/x.npz", "b/c/y.npz", "z.npz"]


@pytest.fixture
def inputs(tmp_path: Path) -> Path:
    root = tmp_path / "in"
    write_inputs(root, NAMES)
    (root / "README.md").write_text("not a recording\n")
    (root / "a" / "notes.json").write_text("{}")
    (root / ".hidden").mkdir()
    write_inputs(root / ".hidden", ["h.npz"])
    return root


def counting(tmp_path: Path, **kw) -> CountingPipeline:
    d = tmp_path / "calls"
    d.mkdir(exist_ok=True)
    return CountingPipeline(str(d), **kw)


# ---- which files, and the name of each output --------------------------------------------------------------------

def test_walk_finds_recordings_only(inputs: Path) -> None:
    found = find_inputs([inputs])
    assert found.base == inputs.resolve()
    assert [found.relative(f).as_posix() for f in found.files] == sorted(NAMES)
    assert sorted(p.name for p in found.ignored) == ["README.md", "notes.json"]


def test_walk_skips_the_output_folder_and_duplicates(inputs: Path) -> None:
    out = inputs / "results"
    write_inputs(out, ["old.npz"])
    found = find_inputs([inputs, inputs / "a", inputs / "z.npz"], exclude=[out])
    assert [found.relative(f).as_posix() for f in found.files] == sorted(NAMES)


def test_a_named_file_is_an_input_even_unclaimed(tmp_path: Path) -> None:
    f = tmp_path / "notes.txt"
    f.write_text("hello\n")
    assert find_inputs([f]).files == [f.resolve()]


@pytest.mark.parametrize("missing", ["nope", "a/nope.npz"])
def test_missing_input_refused(inputs: Path, missing: str) -> None:
    with pytest.raises(ValidationError, match=r"no such file or folder") as exc:
        find_inputs([inputs, inputs / missing])
    assert missing.split("/")[-1] in str(exc.value)


def test_output_names_never_collide(inputs: Path, tmp_path: Path) -> None:
    # same file name in different folders, and same stem with different suffixes in one folder
    found = find_inputs([inputs / "a" / "x.npz", inputs / "b" / "x.npz", inputs / "b"])
    names = [output_name(found.relative(f), ".npz").as_posix() for f in found.files]
    assert names == ["a/x.npz.npz", "b/c/y.npz.npz", "b/x.npz.npz"]
    assert len(set(names)) == len(names)
    assert output_name(Path("d/x.csv"), ".npz") != output_name(Path("d/x.mat"), ".npz")


# ---- a run, and the same results whatever the order ----------------------------------------------------------

def test_run_writes_one_output_per_input_and_a_manifest(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    seen: list[BatchProgress] = []
    res = run_batch([inputs], OrientationPipeline(), out, backend="sequential", progress=seen.append)
    assert (res.n_done, res.n_skipped, res.n_failed) == (4, 0, 0)
    outs = load_outputs(out)
    assert sorted(outs) == [f"{n}.npz" for n in sorted(NAMES)]
    assert all("imu.quat" in s for s in outs.values())
    assert [p.finished for p in seen] == [0, 1, 2, 3, 4]
    assert seen[-1].done == 4 and seen[-1].total == 4
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["counts"] == {"total": 4, "done": 4, "skipped": 0, "failed": 0}
    assert manifest["complete"] is True
    assert manifest["pipeline"]["name"] == "inertia.batch.pipelines.OrientationPipeline"
    assert manifest["pipeline"]["params"]["method"] == "vqf"
    assert BatchResult.from_json((out / MANIFEST_NAME).read_text()).n_done == 4
    assert sum(o["n_samples"] for o in manifest["outcomes"]) == sum(200 + 10 * i for i in range(4))


# ---- resuming: only what is missing or stale is computed --------------------------------------------------------

def test_rerun_skips_done_inputs(inputs: Path, tmp_path: Path) -> None:
    out, pipe = tmp_path / "out", counting(tmp_path)
    first = run_batch([inputs], pipe, out, backend="sequential")
    before = load_outputs(out)
    second = run_batch([inputs], pipe, out, backend="sequential")
    assert (first.n_done, second.n_done, second.n_skipped) == (4, 0, 4)
    assert len(calls_of(Path(pipe.calls_dir))) == 4  # not one call more
    assert_same_streams(before, load_outputs(out))


def test_missing_output_or_record_is_redone(inputs: Path, tmp_path: Path) -> None:
    out, pipe = tmp_path / "out", counting(tmp_path)
    run_batch([inputs], pipe, out, backend="sequential")
    (out / "a" / "x.npz.npz").unlink()  # output gone
    (out / STATE_DIR / "b" / "c" / "y.npz.npz.json").unlink()  # record gone (killed between output and record)
    (out / STATE_DIR / "z.npz.npz.json").write_text("{ damaged")  # record damaged
    res = run_batch([inputs], pipe, out, backend="sequential")
    assert (res.n_done, res.n_skipped) == (3, 1)
    assert calls_of(Path(pipe.calls_dir)) == sorted(["x.npz", "x.npz", "y.npz", "z.npz", "x.npz", "y.npz", "z.npz"])


def test_changed_input_is_redone(inputs: Path, tmp_path: Path) -> None:
    out, pipe = tmp_path / "out", counting(tmp_path)
    run_batch([inputs], pipe, out, backend="sequential")
    write_inputs(inputs, ["z.npz", "a/x.npz", "b/x.npz"][:1])  # new content (another size)
    st = (inputs / "b" / "x.npz").stat()
    os.utime(inputs / "b" / "x.npz", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # touched only
    res = run_batch([inputs], pipe, out, backend="sequential")
    redone = sorted(Path(o.input).relative_to(inputs).as_posix() for o in res.outcomes if o.status == "done")
    assert redone == ["b/x.npz", "z.npz"]


def test_sha256_identity_survives_a_touch(inputs: Path, tmp_path: Path) -> None:
    out, pipe = tmp_path / "out", counting(tmp_path)
    run_batch([inputs], pipe, out, backend="sequential", identity="sha256")
    for name in ("a/x.npz", "z.npz"):
        st = (inputs / name).stat()
        os.utime(inputs / name, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    res = run_batch([inputs], pipe, out, backend="sequential", identity="sha256")
    assert (res.n_done, res.n_skipped) == (0, 4)
    res = run_batch([inputs], pipe, out, backend="sequential")  # another identity: recomputed
    assert res.n_done == 4


@pytest.mark.parametrize("change", [{"method": "madgwick"}, {"use_mag": False}, {"beta": 0.2, "method": "madgwick"}])
def test_other_parameters_redo_everything(inputs: Path, tmp_path: Path, change: dict) -> None:
    out = tmp_path / "out"
    run_batch([inputs], OrientationPipeline(), out, backend="sequential")
    res = run_batch([inputs], OrientationPipeline(**change), out, backend="sequential")
    assert res.n_done == 4
    outs = load_outputs(out)
    for key, value in change.items():
        if key == "use_mag":
            assert all(s.metadata["dimensions"] == "6D" for s in outs.values())
        elif key == "method":
            assert all(s.metadata["method"] == value for s in outs.values())
        else:
            assert all(s.metadata["params"][key] == value for s in outs.values())


def test_resume_false_recomputes(inputs: Path, tmp_path: Path) -> None:
    out, pipe = tmp_path / "out", counting(tmp_path)
    run_batch([inputs], pipe, out, backend="sequential")
    assert run_batch([inputs], pipe, out, backend="sequential", resume=False).n_done == 4
    assert len(calls_of(Path(pipe.calls_dir))) == 8


def test_stale_temporary_files_of_a_killed_run_are_removed(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out / "a").mkdir(parents=True)
    stale = [out / "a" / ".x.npz.npz.k3j_x9q2.tmp", out / ".batch-manifest.json.abcdefgh.tmp"]
    keep = out / "a" / ".someone-elses.tmp"
    for p in [*stale, keep]:
        p.write_bytes(b"half")
    run_batch([inputs], OrientationPipeline(), out, backend="sequential")
    assert not any(p.exists() for p in stale)
    assert keep.exists()


# ---- failures: recorded, the others go on ----------------------------------------------------------------------

def test_failures_are_recorded_and_the_batch_goes_on(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    bad = inputs / "b" / "broken.npz"
    bad.write_bytes(b"PK\x03\x04 not really a zip")
    empty = inputs / "empty.npz"
    empty.write_bytes(b"")
    res = run_batch([inputs], OrientationPipeline(), out, backend="sequential")
    assert (res.n_done, res.n_failed) == (4, 2)
    by_input = {Path(o.input).name: o for o in res.failures}
    for name in ("broken.npz", "empty.npz"):
        err = by_input[name].error
        assert err["kind"] == "inertia" and err["type"] == "FileFormatError"
        assert name in err["message"]
        assert "traceback" not in err
    assert "empty file (0 bytes)" in by_input["empty.npz"].error["message"]
    assert not (out / "b" / "broken.npz.npz").exists()
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["counts"]["failed"] == 2
    # a re-run tries the failed ones again, and only them
    assert run_batch([inputs], OrientationPipeline(), out, backend="sequential").n_skipped == 4


def test_inertia_and_unexpected_errors_are_told_apart(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = run_batch([inputs], counting(tmp_path, fail_on=("y.npz",)), out, backend="sequential")
    (fail,) = res.failures
    assert fail.error["kind"] == "unexpected" and fail.error["type"] == "RuntimeError"
    assert fail.error["message"] == "injected bug on y.npz"
    assert "Traceback" in fail.error["traceback"]
    res = run_batch([inputs], counting(tmp_path, fail_on=("y.npz", "z.npz"), fail_with="format"), out,
                    backend="sequential")
    assert sorted((Path(f.input).name, f.error["kind"]) for f in res.failures) == [("y.npz", "inertia"),
                                                                                   ("z.npz", "inertia")]
    assert "line 7, field 'imu.acc': injected" in res.failures[0].error["message"]


def test_a_result_without_save_is_a_failure(inputs: Path, tmp_path: Path) -> None:
    res = run_batch([inputs / "z.npz", inputs / "a"], NoSave(), tmp_path / "out", backend="sequential")
    assert res.n_failed == 2
    assert all("has no save(path)" in f.error["message"] for f in res.failures)


def test_a_failure_removes_what_an_earlier_run_left(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run_batch([inputs], OrientationPipeline(), out, backend="sequential")
    assert (out / "z.npz.npz").exists()
    res = run_batch([inputs], counting(tmp_path, fail_on=("z.npz",)), out, backend="sequential")
    assert res.n_failed == 1
    assert not (out / "z.npz.npz").exists() and not (out / STATE_DIR / "z.npz.npz.json").exists()


def test_warnings_are_recorded_per_file(tmp_path: Path) -> None:
    (tmp_path / "in").mkdir()
    for i, (lo, hi) in enumerate([(100, 110), (5, 6)]):
        s = imu_stream(n=300, seed=i)
        acc = s.channel("imu.acc").data.copy()
        acc[lo:hi] = np.nan
        s.with_channels({"imu.acc": Channel(acc, "m/s^2", kind="acc")}).save(tmp_path / "in" / f"gap{i}.npz")
    imu_stream(n=300).save(tmp_path / "in" / "clean.npz")
    res = run_batch([tmp_path / "in"], OrientationPipeline(), tmp_path / "out", backend="sequential")
    by_name = {Path(o.input).name: o for o in res.outcomes}
    assert all(o.status == "done" for o in res.outcomes)
    assert by_name["clean.npz"].warnings == []
    for name, rng in (("gap0.npz", "100-109"), ("gap1.npz", "5")):
        (w,) = by_name[name].warnings
        assert w.startswith("InertiaWarning: imu: input samples not used") and rng in w, w


# ---- arguments and the output folder ---------------------------------------------------------------------------

@pytest.mark.parametrize(("kw", "message"), [
    ({"backend": "spark"}, "unknown batch backend 'spark'"),
    ({"suffix": "npz"}, "output suffix 'npz'"),
    ({"identity": "md5"}, "unknown input identity 'md5'"),
    ({"n_workers": 0}, "n_workers must be a whole number >= 1"),
    ({"n_workers": 2, "scheduler": "tcp://127.0.0.1:1"}, "not both"),
    ({"backend": "sequential", "n_workers": 3}, "do not apply"),
])
def test_arguments_checked(inputs: Path, tmp_path: Path, kw: dict, message: str) -> None:
    with pytest.raises(ValidationError, match=message):
        run_batch([inputs], OrientationPipeline(), tmp_path / "out", **kw)
    assert not (tmp_path / "out").exists()


def test_output_folder_checked(inputs: Path, tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValidationError, match="is a file"):
        run_batch([inputs], OrientationPipeline(), f, backend="sequential")
    with pytest.raises(ValidationError, match="does not exist"):
        run_batch([inputs], OrientationPipeline(), tmp_path / "no" / "out", backend="sequential")


def test_a_second_run_into_the_same_folder_is_refused(inputs: Path, tmp_path: Path) -> None:
    from filelock import FileLock

    out = tmp_path / "out"
    (out / STATE_DIR).mkdir(parents=True)
    with FileLock(out / STATE_DIR / "lock"), pytest.raises(ValidationError, match="another batch run"):
        run_batch([inputs], OrientationPipeline(), out, backend="sequential")


def test_orientation_pipeline_checks_its_parameters() -> None:
    with pytest.raises(ValidationError, match="unknown orientation method 'kalman'"):
        OrientationPipeline(method="kalman")
    with pytest.raises(ValidationError, match="beta"):
        OrientationPipeline(method="madgwick", beta=-1.0)


@pytest.mark.parametrize("folders", [["empty"], ["docs"], ["empty", "docs"]])
def test_folders_without_recordings_refused(tmp_path: Path, folders: list[str]) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "docs").mkdir()
    for name in ("README.md", "a.json", "b.txt", "c.txt"):
        (tmp_path / "docs" / name).write_text("x")
    with pytest.raises(ValidationError, match="no file a reader knows") as exc:
        run_batch([tmp_path / f for f in folders], OrientationPipeline(), tmp_path / "out", backend="sequential")
    assert ("4 other files, e.g. 'README.md', 'a.json', 'b.txt', ..." in str(exc.value)) == ("docs" in folders)


@dataclass(frozen=True)
class _Unwritable:
    errno_: int

    def save(self, path: Path) -> Path:
        raise OSError(self.errno_, os.strerror(self.errno_), str(path))


@dataclass(frozen=True)
class _FailingSave:
    errno_: int

    def __call__(self, path: Path) -> _Unwritable:
        return _Unwritable(self.errno_)


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EACCES, errno.EROFS])
def test_an_os_error_is_the_environment(inputs: Path, tmp_path: Path, code: int) -> None:
    res = run_batch([inputs / "z.npz", inputs / "a"], _FailingSave(code), tmp_path / "out", backend="sequential")
    assert res.n_failed == 2
    for f in res.failures:
        assert f.error["kind"] == "environment" and f.error["type"] in ("OSError", "PermissionError")
        assert os.strerror(code) in f.error["message"]


def test_an_interrupted_run_leaves_a_partial_manifest_and_no_lock(inputs: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"

    def stop_after_two(p: BatchProgress) -> None:
        if p.finished == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_batch([inputs], OrientationPipeline(), out, backend="sequential", progress=stop_after_two)
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["complete"] is False and manifest["counts"]["done"] == 2
    res = run_batch([inputs], OrientationPipeline(), out, backend="sequential")  # the lock was released
    assert (res.n_skipped, res.n_done) == (2, 2)


def test_an_unreachable_scheduler_is_refused(inputs: Path, tmp_path: Path, monkeypatch) -> None:
    pytest.importorskip("distributed", reason="the batch extra (dask, distributed) is not installed")
    from inertia.batch import runner

    monkeypatch.setattr(runner, "SCHEDULER_TIMEOUT_S", 1)
    with pytest.raises(ValidationError, match=r"could not connect to the Dask scheduler 'tcp://127.0.0.1:9'"):
        run_batch([inputs], OrientationPipeline(), tmp_path / "out", scheduler="tcp://127.0.0.1:9")


def test_dask_backend_starts_its_own_local_cluster(inputs: Path, tmp_path: Path) -> None:
    pytest.importorskip("distributed", reason="the batch extra (dask, distributed) is not installed")
    seq = run_batch([inputs], OrientationPipeline(), tmp_path / "seq", backend="sequential")
    par = run_batch([inputs], OrientationPipeline(), tmp_path / "par", n_workers=2)
    assert (par.backend, par.n_workers, par.n_done) == ("dask", 2, 4)
    assert all(o.worker.startswith("tcp://127.0.0.1:") for o in par.outcomes)
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(tmp_path / "par"))
    assert seq.n_workers is None
