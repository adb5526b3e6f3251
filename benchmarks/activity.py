"""Benchmark of inertia.activity: training time of the threshold classifier and online throughput of every algorithm.

Prints JSON. Training: DSADS subjects 1-3 (one LOSO training set), every feature of the 5 units (p and dev on
each: F = 10), the thesis's full default grids; the plain baseline is a straightforward loop over the same
combinations (AND of the detections, F1 per combination; refinement by running the refinement per grid point),
timed on a reduced grid and extrapolated per combination to the full grid. Online: samples/s of the chunked
online phase (blocks of 10 000 samples, same labels as sample by sample: tests/activity/test_threshold.py) and of
each baseline's predict on window-mean rows.

    INERTIA_DATA=/work/data-home PYTHONPATH=src python benchmarks/activity.py --json .out/bench.json

``--case week`` (no dataset needed): a week of 3-node 50 Hz simulated free-living data (30 240 000 samples per
node, 90.7 M in all; :mod:`inertia.activity.simulate`, seed 2026) written to a Parquet file (``--week-file``,
generated when absent, never committed), classified from the file in chunks (:func:`inertia.activity.streaming.
classify_file`), against its plain baseline, the in-memory path (the file read whole, ``ActivityModel.classify``),
on the first day (what fits comfortably in memory), with the streamed path on that same day (labels compared).
Each measured run is a fresh process: ``peak_rss_mb`` is its peak resident memory (``ru_maxrss``), reading
included. The model is trained on simulated recordings (3 x 45 min, 50 Hz, small refinement grids).

    PYTHONPATH=src nice -n 5 python benchmarks/activity.py --case week --week-file .out/week.parquet \
        --json .out/bench_week.json
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import time

import numpy as np

from inertia.activity._refine import refine
from inertia.activity._threshold import L1_GRID_S, L23_GRID_S, R_GRID, OnlineThreshold, ThresholdClassifier
from inertia.activity.baselines import BASELINES, baseline
from inertia.activity.features import FeatureTable, NodeFeatures, feature_table, main_axis
from inertia.activity.protocols.data import load_dsads


def _f1(w: np.ndarray, pos: np.ndarray, neg: np.ndarray) -> float:
    tp, fp = np.sum(w & pos), np.sum(w & neg)
    return 2 * tp / (tp + fp + pos.sum()) if tp + fp + pos.sum() else 0.0


def plain_training(model: ThresholdClassifier, X, y, groups, subsets, r_grid, l1, l2, l3) -> tuple[float, int]:
    """The straightforward loop of ch. 3.2.2 over (activity, C_a, r_p, r_dev, s), then (l1, l2, l3, s)."""
    st = model._prepare(X, y, groups)  # thresholds per separation, shared (cheap): the loop is what is timed
    codes, sel, thr, is_p = st["codes"], st["sel"], st["thr"], st["is_p"]
    t0 = time.perf_counter()
    n = 0
    for a in range(st["classes"].size):
        best, arg = -1.0, None
        for c in subsets:
            for rp, rd in itertools.product(range(len(r_grid)), repeat=2):
                f = 0.0
                for s, (_, te) in enumerate(sel):
                    w = np.ones(te.size, bool)
                    for j in c:
                        ri = rp if is_p[j] else rd
                        w &= (X[te, j] >= thr[s][0][a, ri, j]) & (X[te, j] <= thr[s][1][a, ri, j])
                    co = codes[te]
                    f += _f1(w, co == a, (co >= 0) & (co != a))
                    n += 1
                if f > best:
                    best, arg = f, (c, rp, rd)
        c, rp, rd = arg
        for s, (_, te) in enumerate(sel):
            co = codes[te]
            w = np.ones(te.size, bool)
            for j in c:
                ri = rp if is_p[j] else rd
                w &= (X[te, j] >= thr[s][0][a, ri, j]) & (X[te, j] <= thr[s][1][a, ri, j])
            for a1, a2, a3 in itertools.product(l1, l2, l3):
                _f1(refine(w, a1, a2, a3), co == a, (co >= 0) & (co != a))
                n += 1
    return time.perf_counter() - t0, n


def complexity(seed: int = 0) -> list[dict]:
    """Table 3.1 measured: online cost per sample (us) of every algorithm as F, A and the training size D grow.

    Synthetic episodes (features drawn around one centre per activity); the threshold classifier is trained
    with small refinement grids (its online cost does not depend on the grids' size).
    """
    rng = np.random.default_rng(seed)
    rows = []
    small = {"l1_grid_s": (0, 0.4), "l2_grid_s": (0, 0.8), "l3_grid_s": (0, 0.8)}
    for F, A, D in [(2, 4, 20_000), (4, 4, 20_000), (8, 4, 20_000), (8, 2, 20_000), (8, 8, 20_000),
                    (8, 4, 5_000), (8, 4, 80_000)]:
        centres = rng.uniform(-1, 1, (A, F))
        lab = np.repeat(rng.integers(0, A, D // 50), 50)[:D]
        X = centres[lab] + 0.1 * rng.standard_normal((lab.size, F))
        y = np.array([f"a{k}" for k in lab])
        Xq = np.tile(X, (5, 1))
        row = {"F": F, "A": A, "D": int(lab.size)}
        m = ThresholdClassifier(rate_hz=25.0, feature_kinds=["dev"] * F, **small).fit(X, y)
        on = OnlineThreshold(m)
        t0 = time.perf_counter()
        for i in range(0, Xq.shape[0], 10_000):
            on.update(Xq[i:i + 10_000])
        on.finish()
        row["threshold"] = 1e6 * (time.perf_counter() - t0) / Xq.shape[0]
        for name in ("knn1", "knn3", "ncc", "lda", "qda"):
            est = baseline(name).fit(X, y)
            q = Xq[:20_000]
            t0 = time.perf_counter()
            est.predict(q)
            row[name] = 1e6 * (time.perf_counter() - t0) / q.shape[0]
        rows.append(row)
    return rows


WEEK_S = 7 * 86400
WEEK_RATE = 50.0
WEEK_SEED = 2026


def _week_model(path: str) -> tuple[str, float | None]:
    """The 50 Hz model of the week case (trained once, then read from ``path``)."""
    from pathlib import Path

    from inertia.activity.model import train_model
    from inertia.activity.simulate import free_living

    if Path(path).is_file():
        return path, None
    t0 = time.perf_counter()
    recs = [free_living(2700, WEEK_RATE, seed=s, subject=f"s{s}", start_hour=22.5) for s in (1, 2, 3)]
    small = {"r_grid": (95, 99, 100), "l1_grid_s": (0, 1, 2), "l2_grid_s": (0, 2, 4), "l3_grid_s": (0, 2, 4)}
    train_model(recs, dataset="simulated", params=small).save(path)
    return path, time.perf_counter() - t0


def _peak_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _run_streamed(model_path: str, path: str, chunk_rows: int, n_rows: int | None) -> dict:
    """In a fresh process: classify the file (or its first ``n_rows``) in chunks; time, peak RSS, the track."""
    from inertia.activity.cohort import NonWear, RunLengths
    from inertia.activity.model import ActivityModel
    from inertia.activity.streaming import StreamingClassifier, classify_file
    from inertia.core.chunks import iter_chunks

    model = ActivityModel.load(model_path)
    t0, c0 = time.perf_counter(), time.process_time()
    if n_rows is None:
        rec = classify_file(model, path, chunk_rows=chunk_rows)
        seconds = time.perf_counter() - t0
        summary = rec.summary("week")[0]
        return {"seconds": seconds, "cpu_s": time.process_time() - c0,
                "peak_rss_mb": _peak_rss_mb(), "n_samples_per_node": rec.track.n,
                "n_runs": len(rec.track.labels), "wear_time_s": summary.wear_time_s,
                "time_in_activity_s": summary.time_in_activity_s, "n_days": len(summary.per_day)}
    sc, nw, runs, seen = StreamingClassifier(model, WEEK_RATE), NonWear(WEEK_RATE), RunLengths(), 0
    for _, data in iter_chunks(path, chunk_rows):
        acc = {k.split(".")[0]: v for k, v in data.items()}
        take = min(n_rows - seen, next(iter(acc.values())).shape[0])
        acc = {k: v[:take] for k, v in acc.items()}
        runs.update(sc.update(acc))
        nw.update(acc)
        seen += take
        if seen >= n_rows:
            break
    runs.update(sc.finish())
    nw.finish()
    seconds = time.perf_counter() - t0
    s, e, c = runs.runs()
    return {"seconds": seconds, "cpu_s": time.process_time() - c0,
            "peak_rss_mb": _peak_rss_mb(), "n_samples_per_node": int(seen),
            "track": (s.tolist(), e.tolist(), [([*sc.classes, "null"])[k] for k in c.tolist()])}


def _run_memory(model_path: str, path: str, n_rows: int) -> dict:
    """In a fresh process: the plain path: read the first ``n_rows`` whole, ``ActivityModel.classify``."""
    from inertia.activity.cohort import LabelTrack, NonWear
    from inertia.activity.model import ActivityModel
    from inertia.core.chunks import iter_chunks

    model = ActivityModel.load(model_path)
    t0, c0 = time.perf_counter(), time.process_time()
    parts: dict[str, list] = {}
    seen = 0
    for _, data in iter_chunks(path, n_rows):  # one chunk: the whole day
        for k, v in data.items():
            parts.setdefault(k.split(".")[0], []).append(v[: n_rows - seen])
        seen += next(iter(data.values()))[: n_rows - seen].shape[0]
        if seen >= n_rows:
            break
    acc = {k: np.concatenate(v) for k, v in parts.items()}
    labels, _ = model.classify(acc, WEEK_RATE)
    nw = NonWear(WEEK_RATE)
    nw.update(acc)
    nw.finish()
    seconds = time.perf_counter() - t0
    tr = LabelTrack.from_labels(labels, WEEK_RATE)
    return {"seconds": seconds, "cpu_s": time.process_time() - c0,
            "peak_rss_mb": _peak_rss_mb(), "n_samples_per_node": int(labels.size),
            "track": (tr.starts.tolist(), tr.ends.tolist(), tr.labels)}


def week(args: argparse.Namespace) -> dict:
    """The week-long case (see the module docstring)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from pathlib import Path

    from inertia.activity.simulate import write_free_living

    out: dict = {"data": f"simulated free living, 3 nodes, {WEEK_RATE:g} Hz, seed {WEEK_SEED}, {WEEK_S} s",
                 "file": args.week_file, "chunk_rows": args.chunk_rows}
    if not Path(args.week_file).is_file():
        t0 = time.perf_counter()
        write_free_living(args.week_file, WEEK_S, WEEK_RATE, seed=WEEK_SEED)
        out["generate_s"] = time.perf_counter() - t0
    out["file_mb"] = Path(args.week_file).stat().st_size / 1e6
    model, train_s = _week_model(args.model)
    out["model"], out["train_s"] = model, train_s
    day = int(86400 * WEEK_RATE)

    def fresh(fn, *a):
        with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as ex:
            return ex.submit(fn, *a).result()

    base = fresh(_run_memory, model, args.week_file, day)
    streamed_day = fresh(_run_streamed, model, args.week_file, args.chunk_rows, day)
    out["identical_labels_first_day"] = base.pop("track") == streamed_day.pop("track")
    out["in_memory_first_day"] = base
    out["streamed_first_day"] = streamed_day
    wk = fresh(_run_streamed, model, args.week_file, args.chunk_rows, None)
    out["streamed_week"] = wk
    out["streamed_week"]["n_samples_all_nodes"] = 3 * wk["n_samples_per_node"]
    out["load_average_1min_after"] = os.getloadavg()[0]
    out["target_s"] = 60.0
    out["target_met"] = wk["seconds"] < 60.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data-dir", default=None, help="the DSADS folder (default: $INERTIA_DATA/dsads)")
    ap.add_argument("--json", default=None, help="also write the JSON here")
    ap.add_argument("--case", choices=("dsads", "week"), default="dsads", help="dsads (default) or week")
    ap.add_argument("--week-file", default=".out/week.parquet", help="week case: the Parquet file (made if absent)")
    ap.add_argument("--model", default=".out/week_model.json", help="week case: the 50 Hz model (made if absent)")
    ap.add_argument("--chunk-rows", type=int, default=1 << 18, help="week case: rows per chunk")
    args = ap.parse_args()
    if args.case == "week":
        text = json.dumps(week(args), indent=2)
        print(text)
        if args.json:
            from inertia.core.atomic import write_text

            write_text(args.json, text + "\n")
        return
    recs = load_dsads(args.data_dir, [1, 2, 3])
    nodes = [NodeFeatures(n, ("p", "dev"), main_axis(np.concatenate([r.acc[n][r.labels == "stand"] for r in recs])))
             for n in recs[0].acc]
    table = FeatureTable.concat([feature_table(r.acc, r.rate_hz, nodes, labels=r.labels, subject=r.subject,
                                               baseline_window_s=1.0) for r in recs])
    X, y, g = table.values, table.labels, table.subject
    F = X.shape[1]
    out: dict = {"data": "DSADS subjects 1-3, 25 Hz", "n_samples": int(table.n), "n_features": F}
    model = ThresholdClassifier(rate_hz=25.0, feature_kinds=table.kinds, null_label="")
    t0 = time.perf_counter()
    model.fit(X, y, groups=g)
    out["train_full_grid_s"] = time.perf_counter() - t0
    R = len(R_GRID)
    L1 = np.unique(np.round(np.asarray(L1_GRID_S) * 25)).size
    L23 = np.unique(np.round(np.asarray(L23_GRID_S) * 25)).size
    A, S = model.classes_.size, 3
    full_combos = A * S * ((2 ** F - 1) * R * R + L1 * L23 * L23)
    out["full_grid_combinations"] = int(full_combos)
    # the plain loop on a reduced grid: subsets of at most 2 features, R = {95, 100}, 3 x 3 x 3 lengths
    subsets = [c for k in (1, 2) for c in itertools.combinations(range(F), k)]
    plain_s, n_plain = plain_training(model, X, y, g, subsets, (95, 100), (0, 10, 25), (0, 40, 80), (0, 40, 80))
    per = plain_s / n_plain
    out["plain_loop"] = {"reduced_grid_combinations": n_plain, "seconds": plain_s, "seconds_per_combination": per,
                         "extrapolated_full_grid_s": per * full_combos}
    out["speedup_vs_plain"] = per * full_combos / out["train_full_grid_s"]
    # online throughput
    Xt = np.tile(X, (8, 1))[:1_200_000]
    on = OnlineThreshold(model)
    t0 = time.perf_counter()
    k = 0
    for i in range(0, Xt.shape[0], 10_000):
        k += on.update(Xt[i:i + 10_000]).size
    k += on.finish().size
    thr = {"threshold": Xt.shape[0] / (time.perf_counter() - t0)}
    assert k == Xt.shape[0]
    means = np.column_stack([table.extra[f"{nf.node}.mean"] for nf in nodes])
    har = np.column_stack([table.extra[f"{nf.node}.har"] for nf in nodes])
    lab = np.flatnonzero(y != "")[::12]
    for name in BASELINES:
        Z = har if name == "hgb" else means
        est = baseline(name).fit(Z[lab], y[lab])
        q = Z[: 20_000]
        t0 = time.perf_counter()
        est.predict(q)
        thr[name] = q.shape[0] / (time.perf_counter() - t0)
    out["online_samples_per_s"] = thr
    out["complexity_us_per_sample"] = complexity()
    out["online_note"] = ("threshold: chunked online phase (10 000-sample blocks, F = 10, A = 4); baselines: predict "
                          f"on per-sample window-mean rows (HAR features for hgb), trained on {lab.size} rows")
    text = json.dumps(out, indent=2)
    print(text)
    if args.json:
        from inertia.core.atomic import write_text

        write_text(args.json, text + "\n")


if __name__ == "__main__":
    main()
