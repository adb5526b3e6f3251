"""Streamed classification equals the in-memory path bit for bit, whatever the chunks; chunked Parquet files."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.activity.cohort import NonWear
from inertia.activity.features import NodeFeatures, feature_table
from inertia.activity.model import ActivityModel, train_model
from inertia.activity.simulate import free_living, write_free_living
from inertia.activity.streaming import StreamingClassifier, classify_file, classify_memory
from inertia.core.chunks import ChunkWriter, iter_chunks, read_header
from inertia.core.errors import FileFormatError, UnitError, ValidationError
from inertia.core.stream import SensorStream

pytest.importorskip("pyarrow", reason="Parquet needs pyarrow (the parquet extra)")

RATE = 25.0
SMALL = {"r_grid": (95, 99, 100), "l1_grid_s": (0, 1, 2), "l2_grid_s": (0, 2, 4), "l3_grid_s": (0, 2, 4)}


@pytest.fixture(scope="module")
def model() -> ActivityModel:
    recs = [free_living(1200, RATE, seed=s, subject=f"s{s}", start_hour=22.75) for s in (1, 2, 3)]
    return train_model(recs, dataset="simulated", params=SMALL)


@pytest.fixture(scope="module")
def recording():
    """40 min crossing 19:00 (non-wear starts), with NaN gaps of one node and of all nodes."""
    rec = free_living(2400, RATE, seed=11, start_hour=18.6)
    acc = {k: v.copy() for k, v in rec.acc.items()}
    acc["torso"][5000:5040] = np.nan
    acc["right_leg"][20000] = np.nan
    for a in acc.values():
        a[31000:31100] = np.nan
    return acc


def _streamed(model, acc, k):
    sc = StreamingClassifier(model, RATE)
    n = next(iter(acc.values())).shape[0]
    parts = [sc.update({m: a[i:i + k] for m, a in acc.items()}) for i in range(0, n, k)] + [sc.finish()]
    codes = np.concatenate(parts)
    return np.asarray([*sc.classes, "null"])[codes]


@pytest.mark.parametrize("k", [1_000_000, 11, 613, 4097])
def test_chunks_give_the_in_memory_labels(model, recording, k):
    acc = recording
    if k == 11:  # small chunks on a short stretch around the first change of activity (and the NaN gap)
        full, _ = model.classify(recording, RATE)
        c = int(np.flatnonzero(full[1:] != full[:-1])[0])
        acc = {m: a[max(0, c - 1000):c + 1000] for m, a in recording.items()}
    want, _ = model.classify(acc, RATE)
    got = _streamed(model, acc, k)
    assert got.shape == want.shape
    assert np.array_equal(got, want), np.flatnonzero(got != want)[:10]
    assert len(set(want)) >= 2  # several activities: the comparison is not trivial


@pytest.mark.parametrize("order", ["C", "F"])
def test_streamed_features_are_the_feature_table_bit_for_bit(model, recording, order):
    """Stronger than equal labels: every feature value handed to the online phase is the in-memory one."""
    acc = {m: np.asarray(a[2000:12000], order=order) for m, a in recording.items()}
    want = feature_table(acc, RATE, model.nodes, cutoff_hz=model.cutoff_hz, dev_window_s=model.dev_window_s).values
    sc = StreamingClassifier(model, RATE)
    seen = []
    inner = sc._online.update
    sc._online.update = lambda rows: (seen.append(np.array(rows)), inner(rows))[1]
    for i in range(0, 10000, 1777):
        sc.update({m: a[i:i + 1777] for m, a in acc.items()})
    sc.finish()
    got = np.concatenate(seen)
    assert got.shape == want.shape and np.array_equal(got, want, equal_nan=True)
    assert np.isnan(want).any() and np.isfinite(want).any()  # the gaps are in it


def test_calibration_and_a_tiny_half_window_stream_alike(model, recording):
    nodes = [NodeFeatures(nf.node, nf.kinds, nf.axis, (0.1, -0.2, 0.05), (1.01, 0.99, 1.0)) for nf in model.nodes]
    m2 = ActivityModel(nodes, model.classifier, model.trained_on, model.cutoff_hz, dev_window_s=0.2)
    acc = {m: a[3000:7000] for m, a in recording.items()}
    want, _ = m2.classify(acc, RATE)
    assert np.array_equal(_streamed(m2, acc, 13), want)
    assert np.array_equal(_streamed(m2, acc, 1001), want)


def test_streaming_refuses_what_memory_refuses(model, recording):
    with pytest.raises(ValidationError, match="model's rate"):
        StreamingClassifier(model, 50.0)
    sc = StreamingClassifier(model, RATE)
    with pytest.raises(ValidationError, match="--nodes"):
        sc.update({"torso": recording["torso"][:10]})
    with pytest.raises(UnitError):
        sc.update({m: a[:500] / 9.80665 for m, a in recording.items()})
    sc = StreamingClassifier(model, RATE)
    sc.finish()
    with pytest.raises(ValidationError, match="finished"):
        sc.update({m: a[:5] for m, a in recording.items()})


@pytest.mark.parametrize("k", [37, 1500, 4096])
def test_nonwear_in_chunks_equals_whole(k):
    rec = free_living(2 * 3600, RATE, seed=3, start_hour=18.5)
    whole = NonWear(RATE)
    whole.update(rec.acc)
    s0, e0 = whole.finish()
    nw = NonWear(RATE)
    n = rec.labels.size
    for i in range(0, n, k):
        nw.update({m: a[i:i + k] for m, a in rec.acc.items()})
    s1, e1 = nw.finish()
    assert np.array_equal(s0, s1) and np.array_equal(e0, e1)
    # the table period (19:00-20:30) is found, to the minute block
    assert s0.size == 1 and abs(s0[0] - 1800) <= 60 and abs(e0[0] - 7200) <= 60


def test_nonwear_needs_an_hour_of_stillness():
    still = {"a": np.tile([0.0, 0.0, 9.81], (RATE_N := int(59 * 60 * RATE), 1))}
    nw = NonWear(RATE)
    nw.update(still)
    assert nw.finish()[0].size == 0  # 59 min is not non-wear
    nw = NonWear(RATE)
    nw.update({"a": np.tile([0.0, 0.0, 9.81], (RATE_N + int(60 * RATE), 1))})
    s, e = nw.finish()
    assert s.tolist() == [0.0] and e.tolist() == [3600.0]
    with pytest.raises(ValidationError):
        NonWear(0.0)


def test_file_streamed_equals_file_in_memory(model, tmp_path):
    path = write_free_living(tmp_path / "r.parquet", 2 * 3600, RATE, seed=5)
    streamed = classify_file(model, path, chunk_rows=10_001)
    s = SensorStream.load(path)
    acc = {nm.split(".")[0]: s[nm] for nm in s.channel_names}
    mem = classify_memory(model, acc, RATE, s.metadata)
    assert np.array_equal(streamed.track.starts, mem.track.starts) and streamed.track.labels == mem.track.labels
    assert all(np.array_equal(a, b) for a, b in zip(streamed.nonwear_s, mem.nonwear_s, strict=True))
    assert streamed.start_time == "2026-03-02T08:00:00+01:00" and "streamed" in streamed.notes[0]
    assert streamed.summary("r")[0].to_dict() == {**mem.summary("r")[0].to_dict(), "notes": streamed.notes}


def test_chunk_writer_and_reader(tmp_path):
    path = tmp_path / "c.parquet"
    with ChunkWriter(path, 10, 50.0, {"a.acc": {"unit": "g", "kind": "acc"}}, {"start_time": "x"}) as w:
        w.write(np.arange(6) / 50.0, {"a.acc": np.ones((6, 3))})
        w.write(np.arange(6, 10) / 50.0, {"a.acc": np.ones((4, 3))})
    h = read_header(path)
    assert h.n == 10 and h.rate == 50.0 and h.channels["a.acc"].unit == "g"
    got = list(iter_chunks(path, 3))
    assert [t.size for t, _ in got] == [3, 3, 3, 1]
    assert np.array_equal(np.concatenate([d["a.acc"] for _, d in got]), np.ones((10, 3)))
    assert SensorStream.load(path).metadata == {"start_time": "x"}
    with pytest.raises(ValidationError, match="chunk_rows"):
        next(iter_chunks(path, 0))
    with pytest.raises(ValidationError, match="no channel"):
        next(iter_chunks(path, 3, ["b.acc"]))
    with pytest.raises(ValidationError, match="declares"), ChunkWriter(tmp_path / "short.parquet", 5, 50.0,
                                                                       {"a.acc": {"unit": "g", "kind": "acc"}}) as w:
        w.write(np.arange(2) / 50.0, {"a.acc": np.ones((2, 3))})
    assert not (tmp_path / "short.parquet").exists()  # atomic: an incomplete file never appears
    bad = tmp_path / "bad.parquet"
    bad.write_bytes(path.read_bytes()[:200])
    with pytest.raises(FileFormatError, match="bad.parquet"):
        list(iter_chunks(bad, 3))


def test_memory_does_not_grow_with_the_recording(model, tmp_path):
    """Peak Python-tracked memory (numpy's arrays) of a streamed file: 2.5 times longer, about the same peak (the
    files hold a row group per hour: the reader holds one and reads the next ahead)."""
    import tracemalloc

    peaks = []
    for hours in (2.0, 5.0):
        path = write_free_living(tmp_path / f"{hours}.parquet", hours * 3600, RATE, seed=1)
        tracemalloc.start()
        classify_file(model, path, chunk_rows=5000)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.3 * peaks[0], peaks
