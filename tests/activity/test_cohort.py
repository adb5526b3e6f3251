"""Label tracks as runs, summaries (time in activity, bouts, wear time, days), and the cohort command."""

from __future__ import annotations

import csv
import json
import os
import signal
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from inertia.activity.cohort import (
    NONWEAR,
    LabelTrack,
    RecordingSummary,
    RunLengths,
    cohort_rows,
    summarize,
    write_cohort_csv,
)
from inertia.activity.model import train_model
from inertia.activity.simulate import free_living, write_free_living
from inertia.activity.streaming import classify_memory
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.stream import Channel, SensorStream

RATE = 25.0
SMALL = {"r_grid": (95, 99, 100), "l1_grid_s": (0, 1, 2), "l2_grid_s": (0, 2, 4), "l3_grid_s": (0, 2, 4)}


# ---- run lengths and summaries ---------------------------------------------------------------------------------

def test_run_lengths_across_blocks_and_csv_round_trip(tmp_path):
    lab = np.array(["sit"] * 5 + ["walk"] * 3 + ["sit"] * 2 + ["null"] * 4)
    names, codes = np.unique(lab, return_inverse=True)
    rl = RunLengths()
    for i in range(0, codes.size, 3):  # blocks cut runs
        rl.update(codes[i:i + 3])
    s, e, c = rl.runs()
    assert s.tolist() == [0, 5, 8, 10] and e.tolist() == [5, 8, 10, 14]
    assert [names[k] for k in c] == ["sit", "walk", "sit", "null"]
    tr = LabelTrack.from_labels(lab, 2.0)
    assert np.array_equal(tr.to_labels(), lab) and tr.n == 14
    text = tr.to_csv(tmp_path / "l.csv")
    assert text.splitlines()[:3] == ["start_s,end_s,label", "0.000000,2.500000,sit", "2.500000,4.000000,walk"]
    back = LabelTrack.from_csv(tmp_path / "l.csv", 2.0)
    assert back.labels == tr.labels and np.array_equal(back.starts, tr.starts) and np.array_equal(back.ends, tr.ends)
    (tmp_path / "bad.csv").write_text("start_s,end_s,label\n1,x,sit\n")
    with pytest.raises(FileFormatError, match="line 2"):
        LabelTrack.from_csv(tmp_path / "bad.csv", 2.0)


def test_overlay_and_clip():
    tr = LabelTrack(1.0, np.array([0, 10, 20]), np.array([10, 20, 30]), ["sit", "walk", "lie"])
    ov = tr.overlay([5, 25], [15, 40], NONWEAR)
    assert list(zip(ov.starts.tolist(), ov.ends.tolist(), ov.labels, strict=True)) == [
        (0, 5, "sit"), (5, 15, NONWEAR), (15, 20, "walk"), (20, 25, "lie"), (25, 30, NONWEAR)]
    c = ov.clip(3, 17)
    assert c.starts.tolist() == [3, 5, 15] and c.ends.tolist() == [5, 15, 17]


def _hand_track():
    # 1 Hz: sit 0-600, walk 600-900, sit 900-1000, lie 1000-90000 (crosses a day), null 90000-90100
    return LabelTrack(1.0, np.array([0, 600, 900, 1000, 90000]), np.array([600, 900, 1000, 90000, 90100]),
                      ["sit", "walk", "sit", "lie", "null"])


def test_summary_numbers_by_hand():
    s, full = summarize(_hand_track(), (np.array([2000.0]), np.array([5600.0])), name="r", classes=["cycle"])
    assert s.duration_s == 90100 and s.nonwear_s == 3600 and s.wear_time_s == 86500
    assert s.time_in_activity_s == {"sit": 700.0, "stand": 0.0, "walk": 300.0, "lie": 85400.0, "null": 100.0,
                                    "cycle": 0.0}
    assert sum(s.time_in_activity_s.values()) == s.wear_time_s
    assert s.bouts["sit"] == {"count": 2, "durations_s": [600.0, 100.0]}
    assert s.bouts["lie"]["durations_s"] == [1000.0, 84400.0]  # cut by the non-wear period: two bouts
    assert "null" not in s.bouts and s.bouts["cycle"]["count"] == 0
    assert s.day_basis == "24h_from_start" and [d["day"] for d in s.per_day] == [1, 2]
    d1, d2 = s.per_day
    assert (d1["start_s"], d1["end_s"], d2["start_s"], d2["end_s"]) == (0.0, 86400.0, 86400.0, 90100.0)
    assert d1["wear_time_s"] == 86400 - 3600 and d2["time_in_activity_s"]["lie"] == 3600.0
    assert d2["time_in_activity_s"]["null"] == 100.0 and d1["bouts"]["lie"] == 2 and d2["bouts"]["lie"] == 1
    assert NONWEAR in full.labels
    assert RecordingSummary.from_json(s.to_json()) == s


def test_calendar_days_follow_the_start_time():
    s, _ = summarize(_hand_track(), None, start_time="2026-03-02T23:00:00+01:00")
    assert s.day_basis == "calendar" and s.start_time == "2026-03-02T23:00:00+01:00"
    assert [d["day"] for d in s.per_day] == ["2026-03-02", "2026-03-03", "2026-03-04"]
    assert [(d["start_s"], d["end_s"]) for d in s.per_day] == [(0.0, 3600.0), (3600.0, 90000.0), (90000.0, 90100.0)]
    assert s.per_day[0]["time_in_activity_s"]["sit"] == 700.0 and s.wear_time_s == s.duration_s
    with pytest.raises(ValidationError, match="ISO 8601"):
        summarize(_hand_track(), None, start_time="yesterday")


def test_cohort_table(tmp_path):
    a, _ = summarize(_hand_track(), None, name="a")
    b, _ = summarize(LabelTrack(1.0, np.array([0]), np.array([50]), ["cycle"]), None, name="b")
    rows = cohort_rows([a, b], {"c.npz": "FileFormatError: damaged"})
    assert [r["recording"] for r in rows] == ["a", "b", "c.npz"]
    assert rows[0]["lie_s"] == 89000.0 and rows[1]["cycle_s"] == 50.0 and rows[0]["cycle_s"] == 0.0
    assert rows[2]["status"] == "failed" and "damaged" in rows[2]["error"]
    path = write_cohort_csv(tmp_path / "c.csv", [a, b], {"c.npz": "x"})
    back = list(csv.DictReader(path.open()))
    assert len(back) == 3 and float(back[0]["walk_s"]) == 300.0 and back[0]["walk_bouts"] == "1"


# ---- the command -----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cohort(tmp_path_factory):
    """A model (25 Hz) and a folder of 21 recordings: 18 short .npz, 3 .parquet crossing a non-wear period."""
    pytest.importorskip("pyarrow", reason="Parquet needs pyarrow (the parquet extra)")
    root = tmp_path_factory.mktemp("cohort")
    recs = [free_living(1200, RATE, seed=s, subject=f"s{s}", start_hour=22.75) for s in (1, 2, 3)]
    model = root / "model.json"
    train_model(recs, dataset="simulated", params=SMALL).save(model)
    folder = root / "in"
    (folder / "site_b").mkdir(parents=True)
    for i in range(18):
        r = free_living(300, RATE, seed=100 + i, start_hour=9.0 + i / 2)
        meta = {"start_time": f"2026-03-0{2 + i % 3}T{9 + i // 2:02d}:{30 * (i % 2):02d}:00+01:00"} if i % 2 else {}
        chans = {f"{k}.acc": Channel(v, "m/s^2", kind="acc") for k, v in r.acc.items()}
        SensorStream.regular(RATE, chans, metadata=meta).save(folder / ("site_b" if i >= 12 else "") / f"r{i:02d}.npz")
    for i in range(3):  # 18:50 to 20:26: 86 min of non-wear from 19:00
        write_free_living(folder / f"long{i}.parquet", 1.6 * 3600, RATE, seed=200 + i,
                          start_time="2026-03-02T18:50:00+01:00", start_hour=18.0 + 50 / 60)
    (folder / "corrupt.npz").write_bytes(b"PK\x03\x04 this is no zip archive")
    return SimpleNamespace(model=model, folder=folder, root=root)


def _summary(path: Path) -> dict:
    return json.loads(path.read_text())


def test_single_file_summary_and_bad_options(cohort, tmp_path, activity_cli):
    run = activity_cli
    rec = cohort.folder / "long0.parquet"
    r = run("classify", "--model", str(cohort.model), str(rec), "--out", str(tmp_path / "l.csv"), "--summary",
            str(tmp_path / "s.json"))
    assert r.returncode == 0, r.stderr
    s = _summary(tmp_path / "s.json")
    assert abs(s["nonwear_s"] - 86 * 60) <= 120 and s["day_basis"] == "calendar"  # the 86 min on the table
    assert sum(s["time_in_activity_s"].values()) == pytest.approx(s["wear_time_s"])
    rows = (tmp_path / "l.csv").read_text().splitlines()
    assert rows[0] == "time_s,label" and len(rows) == 1 + round(1.6 * 3600 * RATE)
    r = run("classify", "--model", str(cohort.model), str(rec), "--out", str(tmp_path / "l.csv"), "--workers", "2")
    assert r.returncode != 0 and "--workers" in r.stderr
    r = run("classify", "--model", str(cohort.model), str(cohort.folder), "--out", str(tmp_path / "o"), "--summary",
            str(tmp_path / "x.json"))
    assert r.returncode != 0 and "--summary" in r.stderr
    r = run("classify", "--model", str(cohort.model), str(cohort.folder), "--out", str(tmp_path / "o.csv"))
    assert r.returncode != 0 and "folder" in r.stderr


def _kill_one_worker_when_output_appears(out: Path, pids: dict[str, int], killed: list[int]) -> threading.Thread:
    def watch() -> None:
        t_end = time.monotonic() + 120
        while time.monotonic() < t_end:
            if out.is_dir() and any(out.rglob("*.summary.json")):
                pid = sorted(pids.values())[0]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.02)

    th = threading.Thread(target=watch, daemon=True)
    th.start()
    return th


@pytest.mark.slow  # a LocalCluster of 3 processes and 21 recordings: about 30 s of CPU
def test_cohort_on_a_local_cluster_survives_a_killed_worker_and_a_corrupt_file(cohort, tmp_path, activity_cli):
    distributed = pytest.importorskip("distributed", reason="the batch extra (dask, distributed) is not installed")
    from inertia.batch.runner import LOCAL_CLUSTER_OPTIONS

    run = activity_cli
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=3, **LOCAL_CLUSTER_OPTIONS) as cluster, \
            distributed.Client(cluster) as client:
        pids = client.run(os.getpid)
        assert len(pids) == 3
        killed: list[int] = []
        th = _kill_one_worker_when_output_appears(out, pids, killed)
        r = run("classify", "--model", str(cohort.model), str(cohort.folder), "--out", str(out), "--scheduler",
                cluster.scheduler_address, "--chunk-rows", "20000")
        th.join(timeout=5)
    assert killed, "no worker was killed: the run finished before any output appeared"
    assert r.returncode == 1, r.stderr  # the corrupt file
    man = json.loads((out / "batch-manifest.json").read_text())
    status = {Path(o["input"]).name: o["status"] for o in man["outcomes"]}
    assert len(status) == 22 and status.pop("corrupt.npz") == "failed"
    assert set(status.values()) == {"done"}, status
    workers = {o["worker"] for o in man["outcomes"] if o["status"] == "done"}
    assert len(workers) >= 2
    with pytest.raises(ProcessLookupError):  # the worker was killed indeed
        os.kill(killed[0], 0)
    table = list(csv.DictReader((out / "cohort_summary.csv").open()))
    assert len(table) == 22
    failed = [row for row in table if row["status"] == "failed"]
    assert [row["recording"] for row in failed] == ["corrupt.npz"] and "corrupt.npz" in failed[0]["error"]
    names = sorted(row["recording"] for row in table if row["status"] == "done")
    assert "site_b/r12.npz" in names and "long2.parquet" in names
    for row in table:
        if row["status"] == "done":
            assert (out / f"{row['recording']}.labels.csv").is_file()
    # the summaries agree with the single-file command (in memory) on every recording
    for name in names:
        got = _summary(out / f"{name}.summary.json")
        one = tmp_path / "one.json"
        if name in ("long1.parquet", "site_b/r13.npz"):
            r1 = run("classify", "--model", str(cohort.model), str(cohort.folder / name), "--out",
                     str(tmp_path / "one.csv"), "--summary", str(one))
            assert r1.returncode == 0, r1.stderr
            want = _summary(one)
        else:
            from inertia.activity.model import ActivityModel
            from inertia.activity.streaming import read_acc

            acc, rate, meta = read_acc(cohort.folder / name)
            want = classify_memory(ActivityModel.load(cohort.model), acc, rate, meta).summary(Path(name).name)[0]
            want = json.loads(want.to_json())
        got.pop("notes"), want.pop("notes")
        assert got == want, name
    long0 = _summary(out / "long0.parquet.summary.json")
    assert abs(long0["nonwear_s"] - 86 * 60) <= 120 and long0["per_day"][0]["day"] == "2026-03-02"
    # a second run resumes: nothing to do but the corrupt file, the same table
    before = (out / "cohort_summary.csv").read_text()
    r = run("classify", "--model", str(cohort.model), str(cohort.folder), "--out", str(out), "--workers", "1")
    assert r.returncode == 1
    man = json.loads((out / "batch-manifest.json").read_text())
    assert sum(o["status"] == "skipped" for o in man["outcomes"]) == 21
    assert (out / "cohort_summary.csv").read_text() == before


def test_pipeline_parameters(cohort, tmp_path):
    from inertia.activity.streaming import ClassifyPipeline

    with pytest.raises(ValidationError, match="cannot read"):
        ClassifyPipeline(str(tmp_path / "missing.json"))
    (tmp_path / "not.json").write_text("{}")
    with pytest.raises(FileFormatError, match="not an activity model"):
        ClassifyPipeline(str(tmp_path / "not.json"))
    with pytest.raises(ValidationError, match="chunk_rows"):
        ClassifyPipeline(str(cohort.model), chunk_rows=0)
    a, b = ClassifyPipeline(str(cohort.model), chunk_rows=10), ClassifyPipeline(str(cohort.model))
    assert a.get_params() == b.get_params() and len(a.get_params()["model_sha256"]) == 64  # chunks: not results
    copy = tmp_path / "m.json"
    copy.write_text(cohort.model.read_text().replace('"dataset": "simulated"', '"dataset": "other"'))
    assert ClassifyPipeline(str(copy)).get_params()["model_sha256"] != a.get_params()["model_sha256"]
    out = a(cohort.folder / "r00.npz")
    assert out.n == 300 * RATE and out.summary.name == "r00.npz" and out.summary.day_basis == "24h_from_start"
    path = out.save(tmp_path / "r00.npz.summary.json")
    assert (tmp_path / "r00.npz.labels.csv").read_text().startswith("start_s,end_s,label\n")
    assert RecordingSummary.from_json(path) == out.summary


def test_a_failed_rerun_leaves_no_labels_of_the_earlier_run(cohort, tmp_path):
    import shutil

    from inertia.activity.streaming import ClassifyPipeline
    from inertia.batch import run_batch

    src = tmp_path / "in"
    src.mkdir()
    rec = src / "r00.npz"
    shutil.copy(cohort.folder / "r00.npz", rec)
    out = tmp_path / "out"
    pipe = ClassifyPipeline(str(cohort.model))
    first = run_batch([src], pipe, out, suffix=".summary.json", backend="sequential")
    labels, summary = out / "r00.npz.labels.csv", out / "r00.npz.summary.json"
    assert first.n_done == 1 and labels.is_file() and summary.is_file()
    rec.write_bytes(b"not a recording any more")  # the input changed: the re-run processes it again, and fails
    second = run_batch([src], pipe, out, suffix=".summary.json", backend="sequential")
    assert second.n_failed == 1
    assert not labels.exists() and not summary.exists()  # neither the summary nor its labels of the first run stays
