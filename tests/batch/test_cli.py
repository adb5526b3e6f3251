"""``inertia orientation estimate FILE_OR_DIR... --out DIR``: one file as before, a batch otherwise (progress,
summary table, exit code 1 after the others when an input failed, a re-run skips what is done)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from inertia import SensorStream
from inertia.batch import MANIFEST_NAME
from inertia.cli import main as cli_main
from tests.batch._support import assert_same_streams, load_outputs, write_inputs

NAMES = ["p1/t1.npz", "p1/t2.npz", "p2/t1.npz"]


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        cli_main.main(list(args))
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


@pytest.fixture
def study(tmp_path: Path) -> Path:
    write_inputs(tmp_path / "study", NAMES)
    (tmp_path / "study" / "protocol.txt").write_text("not a recording\n")
    return tmp_path / "study"


def test_one_file_keeps_out_file(study: Path, tmp_path: Path, capsys) -> None:
    code, out, err = _main(capsys, "orientation", "estimate", str(study / "p1" / "t1.npz"), "--out",
                           str(tmp_path / "one.npz"))
    assert code == 0, err
    assert out.startswith("vqf (9D, frame ENU): 200 samples -> ")
    s = SensorStream.load(tmp_path / "one.npz")
    assert s.channel("imu.quat").data.shape == (200, 4)
    assert not (tmp_path / MANIFEST_NAME).exists()


@pytest.mark.parametrize(("extra", "flag"), [(["--workers", "2"], "--workers"), (["--redo"], "--redo"),
                                             (["--format", "parquet"], "--format")])
def test_batch_options_refused_for_one_file(study: Path, tmp_path: Path, capsys, extra, flag) -> None:
    code, _, err = _main(capsys, "orientation", "estimate", str(study / "p1" / "t1.npz"), "--out",
                         str(tmp_path / "one.npz"), *extra)
    assert code == 1
    assert f"error: {flag} apply to a batch" in err
    assert not (tmp_path / "one.npz").exists()


@pytest.mark.parametrize("args", [["p1", "p2"], ["p1/t1.npz", "p2/t1.npz"], ["."]])
def test_several_inputs_need_an_output_folder(study: Path, tmp_path: Path, capsys, args) -> None:
    code, _, err = _main(capsys, "orientation", "estimate", *(str(study / a) for a in args), "--out",
                         str(tmp_path / "all.npz"))
    assert code == 1
    assert "--out" in err and "is a folder (one output per input)" in err


def test_batch_writes_a_table_and_resumes(study: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    code, stdout, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(out), "--workers", "1")
    assert code == 0, err
    assert "│ 3    │ 0       │ 0      │ 3     │" in stdout
    assert "orientation vqf (sequential)" in err and "3/3" in err
    assert sorted(load_outputs(out)) == [f"{n}.npz" for n in NAMES]
    code, stdout, _ = _main(capsys, "orientation", "estimate", str(study), "--out", str(out), "--workers", "1")
    assert code == 0 and "│ 0    │ 3       │ 0      │ 3     │" in stdout
    code, stdout, _ = _main(capsys, "orientation", "estimate", str(study), "--out", str(out), "--workers", "1",
                            "--redo")
    assert code == 0 and "│ 3    │ 0       │ 0      │ 3     │" in stdout
    code, stdout, _ = _main(capsys, "orientation", "estimate", str(study), "--out", str(out), "--workers", "1",
                            "--method", "madgwick")
    assert code == 0 and "│ 3    │ 0       │ 0      │ 3     │" in stdout  # other options: computed again
    assert all(s.metadata["method"] == "madgwick" for s in load_outputs(out).values())


def test_batch_failure_exits_1_after_the_others(study: Path, tmp_path: Path, capsys) -> None:
    (study / "p2" / "t2.npz").write_bytes(b"PK\x03\x04truncated")
    (study / "p1" / "t0.npz").write_bytes(b"")
    out = tmp_path / "out"
    code, stdout, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(out), "--workers", "1")
    assert code == 1
    assert "│ 3    │ 0       │ 2      │ 5     │" in stdout
    assert "p2/t2.npz" in stdout and "p1/t0.npz" in stdout and "empty file (0 bytes)" in stdout
    assert "error: 2 of 5 inputs failed" in err and "Traceback" not in err
    assert len(load_outputs(out)) == 3
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["counts"] == {"total": 5, "done": 3, "skipped": 0, "failed": 2}


def test_without_dask_the_batch_runs_sequentially_or_says_what_to_install(study: Path, tmp_path: Path, capsys,
                                                                         monkeypatch) -> None:
    import inertia.batch

    monkeypatch.setattr(inertia.batch, "dask_available", lambda: False)
    code, stdout, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "a"))
    assert code == 0 and "│ 3    │ 0       │ 0      │ 3     │" in stdout
    assert "orientation vqf (sequential)" in err
    assert "dask is not installed (pip install 'inertia[batch]')" in err
    for extra, flag in ((["--workers", "3"], "--workers 3"), (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler")):
        code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "b"), *extra)
        assert code == 1 and f"error: {flag} needs dask.distributed: pip install 'inertia[batch]'" in err


def test_workers_and_scheduler_are_one_or_the_other(study: Path, tmp_path: Path, capsys) -> None:
    code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "o"), "--workers",
                         "2", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 1 and "give one of them" in err


def test_unknown_format_refused(study: Path, tmp_path: Path, capsys) -> None:
    code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "o"), "--format",
                         "csv")
    assert code == 1 and "--format 'csv': give one of npz, parquet" in err


def test_parquet_outputs(study: Path, tmp_path: Path, capsys) -> None:
    pytest.importorskip("pyarrow", reason="the parquet extra is not installed")
    code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "o"), "--workers",
                         "1", "--format", "parquet")
    assert code == 0, err
    outs = sorted(p.relative_to(tmp_path / "o").as_posix() for p in (tmp_path / "o").rglob("*.parquet"))
    assert outs == [f"{n}.parquet" for n in NAMES]


def test_dask_workers_give_the_sequential_outputs(study: Path, tmp_path: Path, capsys) -> None:
    pytest.importorskip("distributed", reason="the batch extra (dask, distributed) is not installed")
    code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "seq"), "--workers",
                         "1")
    assert code == 0, err
    code, _, err = _main(capsys, "orientation", "estimate", str(study), "--out", str(tmp_path / "par"), "--workers",
                         "2")
    assert code == 0, err
    assert "orientation vqf (2 workers)" in err
    assert_same_streams(load_outputs(tmp_path / "seq"), load_outputs(tmp_path / "par"))


def test_estimate_resample_flag_makes_an_irregular_recording_regular(tmp_path: Path) -> None:
    import numpy as np

    from inertia import Channel, SensorStream
    from inertia.cli.main import main

    t = np.cumsum(np.r_[0.0, np.full(199, 0.01) + np.tile([0.0, 0.002], 100)[:199]])  # irregular 100 Hz
    rng = np.random.default_rng(5)
    s = SensorStream(t, {"imu.gyr": Channel(rng.normal(0, 0.01, (200, 3)), "rad/s", kind="gyr"),
                         "imu.acc": Channel(np.tile([0.0, 0.0, 9.81], (200, 1)), "m/s^2", kind="acc")})
    src = s.save(tmp_path / "irregular.npz")
    out = tmp_path / "q.npz"
    with pytest.raises(SystemExit) as info:
        main(["orientation", "estimate", str(src), "--out", str(out), "--no-mag"])
    assert info.value.code == 1 and not out.exists()
    with pytest.raises(SystemExit) as info:
        main(["orientation", "estimate", str(src), "--out", str(out), "--no-mag", "--resample", "100"])
    assert info.value.code == 0
    q = SensorStream.load(out)
    assert q.rate == 100.0 and q["imu.quat"].shape[1] == 4


def test_estimate_reference_reports_the_error_against_a_quaternion_channel(tmp_path: Path, capsys) -> None:
    import numpy as np

    from inertia import Channel, SensorStream
    from inertia.cli.main import main
    from inertia.core import rotations

    n = 400
    ref = rotations.from_axis_angle([0.0, 0.0, 1.0], np.linspace(0, 0.5, n))  # a slow turn about up
    gyr = np.zeros((n, 3))
    gyr[:, 2] = 0.5 / ((n - 1) / 100.0)
    s = SensorStream.regular(100.0, {"imu.gyr": Channel(gyr, "rad/s", kind="gyr"),
                                     "imu.acc": Channel(np.tile([0.0, 0.0, 9.81], (n, 1)), "m/s^2", kind="acc"),
                                     "opt.quat": Channel(ref, "1", "world", ("w", "x", "y", "z"), kind="quat"),
                                     "opt.pos": Channel(np.zeros((n, 3)), "m", "world", kind="pos")})
    src = s.save(tmp_path / "rec.npz")
    out = tmp_path / "q.npz"
    with pytest.raises(SystemExit) as info:
        main(["orientation", "estimate", str(src), "--out", str(out), "--no-mag", "--reference", "opt.quat"])
    assert info.value.code == 0
    said = capsys.readouterr().out
    assert "against opt.quat: RMSE total" in said
    errors = SensorStream.load(out).metadata["reference_errors"]
    assert errors["reference"] == "opt.quat" and errors["samples_used"] == n
    assert errors["inclination_rmse_deg"] < 1.0  # a pure turn about up: the 6D estimate's tilt matches
    for bad, match in (("opt.pos", "not a quaternion channel"), ("nope.quat", "no reference channel")):
        with pytest.raises(SystemExit) as info:
            main(["orientation", "estimate", str(src), "--out", str(tmp_path / "x.npz"), "--no-mag",
                  "--reference", bad])
        assert info.value.code == 1 and match in capsys.readouterr().err
