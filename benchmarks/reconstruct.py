"""Motion-reconstruction benchmark (issues 19 and 20; the issue calls it ``benchmarks/reconstruction.py``), printed
as JSON.

    INERTIA_DATA=DIR python benchmarks/reconstruct.py [--db DB.npz] [--sizes base,1000000] [--frames 512]
        [--online 200] [--ref-frames 64] [--repeat 3] [--part1-ref-frames 0]

Ideal features, 5 sensors, k = 33, all features (RO+RR+RH), on the Bandai database with the ``running`` family
held out, as in its leave-one-task-family-out fold (N = 80,837 training rows; queries: every 10th running frame).
For each database size (``base`` = those rows; larger sizes by :func:`inertia.reconstruct.augment.augmented_database`
from them, seed 0: the rows, their left/right mirrors, then 1-degree perturbed copies of both):

- ``reference``: the straightforward float64 path of part 1 (``ExhaustiveSearch`` over ``ThesisKernel``, batches
  of 64), the plain baseline, on ``--ref-frames`` queries, timed in the same run;
- ``batch``: :class:`~inertia.reconstruct._fast.FastSearch` through ``Reconstructor.reconstruct`` (batches of 256),
  best of ``--repeat`` on ``--frames`` queries (frames/s);
- ``online``: one frame at a time (``Reconstructor.reconstruct`` of a one-frame ``Features``, the online path),
  latency median and 99th percentile over ``--online`` frames;
- ``agreement``: fast vs reference on the reference's queries: frames with identical neighbour lists, frames that
  differ only by near-ties (combined distances within 1e-6 relative), largest pose difference;
- memory: the database's row arrays and the search's float32 features (bytes);
- ``approx`` (with ``--approx-sizes``): the approximate search at that size: index build time, batch frames/s,
  online latency, memory, recall of the exact 33 neighbours of the batch frames.

``--approx-every Q`` compares the approximate search (:class:`~inertia.reconstruct.approx.ApproxSearch`, FAISS
candidates re-ranked with the stated bound) with the exact one on the leave-one-task-family-out folds of the whole
database, on every ``Q``-th frame of each held-out family: recall of the exact 33 neighbours, e^P and e^O of both,
throughput of both (``--approx-only`` skips the sizes).

``--scale N`` (N = 10,000,000 in the docs) builds N rows as above chunk by chunk
(:func:`inertia.reconstruct.scale.build_store`: float32 features, shapes in ``--scale-dir``/shapes.npy read back
memory-mapped; peak RSS stays a few GiB where the float64 database would hold 13.4 GiB) and measures the approximate
search there against the exact one in the same run: the exact ``FastSearch`` on ``--scale-exact`` fixed queries (the
first held-out running frames; latency per frame), the ``ApproxSearch`` index build, batch frames/s on ``--frames``
queries, online latency on ``--online``, recall of the exact 33 neighbours and e^P / e^O of both on the sample,
memory per part and the peak RSS.

``--augment N`` only builds ``augmented_database`` of N rows: build time, bytes, distinct rows, the mirror's
reflections and the skeletons' left/right asymmetry.

``--peer`` times the learned peer (:mod:`inertia.reconstruct.learned`, issue 21 item 3; needs PyTorch) on the same
queries beside the compiled nearest-neighbour search at the base size, in the same run: training on the base rows
(``--peer-epochs``, s), batch frames/s, one-frame latency, e^P/e^O of both on the queries (``--peer-only`` skips
the sizes).

``--part1-ref-frames`` also times the one-row-at-a-time reference of the tests (``tests/reconstruct/reference.py``)
at the base size (minutes per frame). The load average is printed before and after: the machine is shared.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import emit

from inertia.reconstruct import ExhaustiveSearch, Reconstructor
from inertia.reconstruct._fast import HAVE_NUMBA, FastSearch
from inertia.reconstruct._search import combine
from inertia.reconstruct.augment import augmented_database, database_bytes
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.evaluate import frame_latency_ms

GAMMA = {"ro": 1.0, "rr": 1.0, "rh": 1.0}


def _best_of(fn, arg, repeat: int):
    """``(times_s, last_result)`` of ``repeat`` calls ``fn(arg)``."""
    times, res = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        res = fn(arg)
        times.append(time.perf_counter() - t)
    return times, res


def agreement(train, feats, fast_rec, ref_rec, rel=1e-6):
    exact = ExhaustiveSearch()
    pe = exact.prepare(train, feats.sensors)
    d_all = combine(exact.kernel.distances(pe.kernel_state, feats, ["ro", "rr", "rh"]), GAMMA)
    same = ties = other = 0
    for t in range(feats.n_frames):
        a, b = fast_rec.neighbours[t], ref_rec.neighbours[t]
        if a.tolist() == b.tolist():
            same += 1
            continue
        da, db = d_all[t, a], d_all[t, b]
        if np.allclose(da, db, rtol=0, atol=rel * np.abs(db[np.isfinite(db)]).max()):
            ties += 1
        else:
            other += 1
    sign = np.sign(np.sum(fast_rec.orientations * ref_rec.orientations, axis=2))[..., None]
    return {"frames": feats.n_frames, "same_neighbours": same, "near_ties": ties, "other_differences": other,
            "max_pose_difference": float(np.abs(fast_rec.orientations * sign - ref_rec.orientations).max())}


def run_size(train, feats, a) -> dict:
    out: dict = {"rows": train.n_rows, "database_bytes": database_bytes(train)}
    search = FastSearch()
    t = time.perf_counter()
    fast = Reconstructor(train, k=33, search=search, batch_size=256)
    out["prepare_s"] = time.perf_counter() - t
    out["search_bytes"] = fast._prepared.nbytes
    fast.reconstruct(feats.slice(0, 16))  # compile / warm up
    fast.reconstruct(feats.slice(0, 1))
    n_b = min(a.frames, feats.n_frames)
    times, _ = _best_of(fast.reconstruct, feats.slice(0, n_b), a.repeat)
    out["batch"] = {"frames": n_b, "best_s": min(times), "frames_per_s": n_b / min(times),
                    "all_s": times, "threads": search.n_threads}
    out["online"] = frame_latency_ms(fast.reconstruct, feats, a.online)
    n_r = min(a.ref_frames, feats.n_frames)
    ref = Reconstructor(train, k=33, search=ExhaustiveSearch(), batch_size=64)
    fr = feats.slice(0, n_r)
    t = time.perf_counter()
    ref_rec = ref.reconstruct(fr)
    ref_s = time.perf_counter() - t
    out["reference"] = {"path": "ExhaustiveSearch(ThesisKernel) float64, batches of 64", "frames": n_r,
                        "seconds": ref_s, "frames_per_s": n_r / ref_s}
    out["batch_speedup_vs_reference"] = out["batch"]["frames_per_s"] / out["reference"]["frames_per_s"]
    out["agreement"] = agreement(train, fr, fast.reconstruct(fr), ref_rec)
    if a.approx_sizes:
        out["approx"] = run_approx(train, feats.slice(0, n_b), fast.reconstruct(feats.slice(0, n_b)), a)
    return out


def run_approx(train, feats, exact_rec, a) -> dict:
    from inertia.reconstruct.approx import ApproxSearch

    search = ApproxSearch(n_candidates=a.approx_candidates)
    t = time.perf_counter()
    recon = Reconstructor(train, k=33, search=search, batch_size=256)
    out = {"n_candidates": a.approx_candidates, "build_s": time.perf_counter() - t,
           "index_and_rerank_bytes": recon._prepared.nbytes, "nlist": recon._prepared.index.nlist,
           "nprobe": recon._prepared.index.nprobe}
    times, rec = _best_of(recon.reconstruct, feats, a.repeat)
    out["batch"] = {"frames": feats.n_frames, "frames_per_s": feats.n_frames / min(times), "all_s": times}
    out["online"] = frame_latency_ms(recon.reconstruct, feats, a.online)
    out["recall_at_33_vs_exact"] = float(np.mean([len(set(x) & set(y)) / 33 for x, y in
                                                  zip(rec.neighbours, exact_rec.neighbours, strict=True)]))
    return out


def _errors(db, rows, q_hat) -> dict:
    from inertia.body import forward_kinematics
    from inertia.reconstruct.metrics import body_segments, orientation_error, position_error

    seg = body_segments(db.skeleton, db.reference)
    q = db.global_orientations(rows)
    e_p = []
    for i, r in enumerate(rows):
        sk = db.skeleton_of(int(db.recording[r]))
        p_hat = forward_kinematics(sk, q_hat[i: i + 1], anchor=db.reference)
        p = forward_kinematics(sk, q[i: i + 1], anchor=db.reference)
        e_p.append(float(position_error(p_hat, p, seg)[0]))
    return {"position_error_cm": 100 * float(np.mean(e_p)),
            "orientation_error_deg": float(np.degrees(orientation_error(q_hat, q, seg).mean()))}


def distinct_hashed(shapes, chunk: int = 1_000_000) -> int:
    """Distinct rows of a large ``(N, ...)`` float32 array by a 64-bit hash of each row's bytes (memory: 8 B/row)."""
    mult = np.random.default_rng(0).integers(1, 2**63, int(np.prod(shapes.shape[1:])), dtype=np.uint64) | np.uint64(1)
    hashes = np.empty(shapes.shape[0], np.uint64)
    with np.errstate(over="ignore"):
        for s in range(0, shapes.shape[0], chunk):
            bits = np.ascontiguousarray(shapes[s: s + chunk]).reshape(-1, len(mult)).view(np.uint32)
            hashes[s: s + chunk] = (bits.astype(np.uint64) * mult).sum(axis=1)
    return len(np.unique(hashes))


def run_scale(db, base, rows, feats, a) -> dict:
    from inertia.reconstruct.approx import ApproxSearch
    from inertia.reconstruct.features import SENSORS
    from inertia.reconstruct.scale import Prebuilt, build_store

    n = a.scale
    out: dict = {"rows": n, "from_rows": base.n_rows, "load_average_before": os.getloadavg()}
    t = time.perf_counter()
    store = build_store(base, n, a.scale_dir, seed=0, chunk=250_000)
    out["build_s"] = time.perf_counter() - t
    out["build_rows_per_s"] = n / out["build_s"]
    out["load_average_after_build"] = os.getloadavg()
    out["peak_rss_after_build_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    out["bytes"] = store.nbytes()
    out["float64_database_bytes_would_be"] = int(n * database_bytes(base) / base.n_rows)
    out["distinct_rows_by_shape_hash"] = distinct_hashed(store.shapes)
    sample = feats.slice(0, a.scale_exact)
    exact = Reconstructor(store.database, k=33, search=Prebuilt(FastSearch(), store.fast), batch_size=256)
    exact.reconstruct(feats.slice(0, 2))  # compile / load numba's cache
    lat, nbs, qs = [], [], []
    for i in range(sample.n_frames):
        t = time.perf_counter()
        r = exact.reconstruct(sample.slice(i, i + 1))
        lat.append(1e3 * (time.perf_counter() - t))
        nbs.append(r.neighbours[0])
        qs.append(r.orientations[0])
    ex_nb, ex_q = np.array(nbs), np.array(qs)
    out["exact"] = {"path": "FastSearch online, frame by frame", "frames": sample.n_frames,
                    "median_ms": float(np.median(lat)), "p99_ms": float(np.percentile(lat, 99)),
                    **_errors(db, rows[: sample.n_frames], ex_q)}
    search = ApproxSearch(n_candidates=a.approx_candidates, nlist=a.scale_nlist, nprobe=32)
    t = time.perf_counter()
    prepared = search.prepare_arrays(SENSORS, *store.approx_arrays(), store.heights)
    out["approx_build_s"] = time.perf_counter() - t
    out["load_average_after_index"] = os.getloadavg()
    idx = prepared.index
    out["approx"] = {"n_candidates": a.approx_candidates, "nlist": idx.nlist, "nprobe": idx.nprobe,
                     "index_bytes": int(idx.ntotal * (idx.d * 4 + 8))}
    recon = Reconstructor(store.database, k=33, search=Prebuilt(search, prepared), batch_size=256)
    recon.reconstruct(feats.slice(0, 2))
    n_b = min(a.frames, feats.n_frames)
    times, _ = _best_of(recon.reconstruct, feats.slice(0, n_b), a.repeat)
    out["approx"]["batch"] = {"frames": n_b, "frames_per_s": n_b / min(times), "all_s": times}
    out["approx"]["online"] = frame_latency_ms(recon.reconstruct, feats, a.online)
    ap = recon.reconstruct(sample)
    out["approx"]["recall_at_33_vs_exact"] = float(np.mean([len(set(x) & set(y)) / 33 for x, y in
                                                            zip(ap.neighbours, ex_nb, strict=True)]))
    out["approx"].update(_errors(db, rows[: sample.n_frames], ap.orientations))
    out["load_average_after"] = os.getloadavg()
    out["peak_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return out


def run_augment(base, n) -> dict:
    """Build time, bytes and distinct rows of ``augmented_database(base, n, seed=0)``."""
    from inertia.reconstruct.augment import database_mirror_map
    from inertia.reconstruct.mirror import rest_asymmetry

    mm = database_mirror_map(base)
    out: dict = {"from_rows": base.n_rows, "load_average_before": os.getloadavg(),
                 "reflections": dict(zip(base.skeleton.names, mm.reflections, strict=True)),
                 "rest_asymmetry_m": [rest_asymmetry(sk, mm, base.reference) for sk in base.skeletons]}
    t = time.perf_counter()
    big = augmented_database(base, n, seed=0)
    out.update(build_s=time.perf_counter() - t, rows=big.n_rows, database_bytes=database_bytes(big),
               augmented=big.metadata["augmented"])

    def distinct(d) -> int:
        flat = np.ascontiguousarray(np.round(np.concatenate([d.shapes.reshape(d.n_rows, -1), d.absolute], axis=1), 9))
        return len(np.unique(flat.view(np.dtype((np.void, flat.dtype.itemsize * flat.shape[1])))))

    out["distinct_rows"] = distinct(big)
    out["distinct_rows_of_the_shared_database"] = distinct(base)
    out["load_average_after"] = os.getloadavg()
    return out


def approx_folds(db, every: int, n_candidates: int) -> dict:
    from inertia.reconstruct.approx import ApproxSearch
    from inertia.reconstruct.evaluate import evaluate_rows
    from inertia.reconstruct.experiments import family_folds

    out: dict = {"query_every": every, "n_candidates": n_candidates, "folds": {}}
    tot = {"frames": 0, "recall_sum": 0.0}
    for fam, recs in family_folds(db):
        train = db.without(recs)
        rows = db.rows_of(recs)[::every]
        res = {}
        for name, search in (("exact", FastSearch()), ("approx", ApproxSearch(n_candidates=n_candidates))):
            t = time.perf_counter()
            r, rec = evaluate_rows(train, db, rows, k=33, search=search, bounds_every=0, batch_size=256)
            res[name] = {"position_error_cm": r.metrics["position_error_cm"],
                         "orientation_error_deg": r.metrics["orientation_error_deg"],
                         "frames_per_s": r.frames_per_s, "seconds_with_prepare": time.perf_counter() - t,
                         "neighbours": rec.neighbours}
        ex, ap = res["exact"].pop("neighbours"), res["approx"].pop("neighbours")
        recall = float(np.mean([len(set(a) & set(b)) / 33 for a, b in zip(ex, ap, strict=True)]))
        out["folds"][fam] = {"rows": train.n_rows, "frames": len(rows), "recall_at_33": recall, **res,
                             "delta_position_error_cm": res["approx"]["position_error_cm"]
                             - res["exact"]["position_error_cm"],
                             "delta_orientation_error_deg": res["approx"]["orientation_error_deg"]
                             - res["exact"]["orientation_error_deg"]}
        tot["frames"] += len(rows)
        tot["recall_sum"] += recall * len(rows)
    f = out["folds"].values()
    out["mean_over_families"] = {key: float(np.mean([v[key] for v in f])) for key in
                                 ("recall_at_33", "delta_position_error_cm", "delta_orientation_error_deg")}
    out["recall_at_33_pooled"] = tot["recall_sum"] / tot["frames"]
    return out


def run_peer(train, db, rows, feats, a) -> dict:
    """The learned peer against the compiled exact search on the same queries (the peer is trained on ``train``)."""
    from inertia.reconstruct.evaluate import score_frames
    from inertia.reconstruct.learned import PeerNetwork, train_peer

    peer = train_peer(train, network=PeerNetwork(max_epochs=a.peer_epochs, seed=0))
    nn = Reconstructor(train, k=33, search=FastSearch(), batch_size=256)
    out: dict = {"train_s": peer.network.train_s_, "epochs": peer.network.n_epochs_, "rows": train.n_rows,
                 "width": peer.network.width, "depth": peer.network.depth}
    for name, fn in (("peer", peer.reconstruct), ("nearest_neighbour", lambda f: nn.reconstruct(f).orientations)):
        fn(feats.slice(0, 16))
        n_b = min(a.frames, feats.n_frames)
        times, q = _best_of(fn, feats.slice(0, n_b), a.repeat)
        sc = score_frames(db, rows[:n_b], q, [train.sensor_segment(s) for s in feats.sensors])
        out[name] = {"batch": {"frames": n_b, "frames_per_s": n_b / min(times), "all_s": times},
                     "online": frame_latency_ms(fn, feats, a.online),
                     "position_error_cm": 100 * float(sc["position_error"].mean()),
                     "orientation_error_deg": float(np.degrees(sc["orientation_error"].mean()))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--db", type=Path, default=None)
    ap.add_argument("--sizes", default="base,1000000")
    ap.add_argument("--frames", type=int, default=512)
    ap.add_argument("--online", type=int, default=200)
    ap.add_argument("--ref-frames", type=int, default=64)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--part1-ref-frames", type=int, default=0)
    ap.add_argument("--approx-every", type=int, default=0)
    ap.add_argument("--approx-candidates", type=int, default=1024)
    ap.add_argument("--approx-only", action="store_true")
    ap.add_argument("--approx-sizes", action="store_true", help="also time the approximate search at each size")
    ap.add_argument("--augment", type=int, default=0, help="only build this many rows: time, bytes, distinct rows")
    ap.add_argument("--scale", type=int, default=0, help="rows of the chunked approximate case (e.g. 10000000)")
    ap.add_argument("--scale-dir", type=Path, default=Path(".out/scale"))
    ap.add_argument("--scale-exact", type=int, default=32, help="fixed queries of the exact search at --scale")
    ap.add_argument("--scale-nlist", type=int, default=4096)
    ap.add_argument("--peer", action="store_true", help="also time the learned peer beside the fast search")
    ap.add_argument("--peer-epochs", type=int, default=5)
    ap.add_argument("--peer-only", action="store_true")
    a = ap.parse_args()
    out: dict = {"load_average_before": os.getloadavg(), "numba": HAVE_NUMBA}
    t0 = time.perf_counter()
    if a.db is None:
        from inertia.reconstruct.protocols import bandai_database

        db = bandai_database()
        out["build_s"] = time.perf_counter() - t0
    else:
        db = ShapeDatabase.load(a.db)
        out["load_s"] = time.perf_counter() - t0
    fam = np.array([db.recordings[r]["family"] for r in db.recording])
    base = db.subset(fam != "running")
    rows = np.flatnonzero(fam == "running")[::10]
    feats = db.features(rows)
    out["queries"] = {"held_out_family": "running", "available": len(rows)}
    if a.approx_every:
        out["approx_vs_exact"] = approx_folds(db, a.approx_every, a.approx_candidates)
    if a.augment:
        out["augment"] = run_augment(base, a.augment)
    if a.scale:
        out["scale"] = run_scale(db, base, np.flatnonzero(fam == "running")[::10], feats, a)
    if a.peer:
        out["peer_vs_nearest_neighbour"] = run_peer(base, db, rows, feats, a)
    sizes = {}
    for s in ([] if a.approx_only or a.scale or a.augment or a.peer_only else a.sizes.split(",")):
        if s == "base":
            train = base
        else:
            t = time.perf_counter()
            train = augmented_database(base, int(s), seed=0)
            aug_s = time.perf_counter() - t
        sizes[str(train.n_rows)] = run_size(train, feats, a)
        if s != "base":
            sizes[str(train.n_rows)]["augment_s"] = aug_s
        del train
    out["sizes"] = sizes
    if a.part1_ref_frames:
        from tests.reconstruct.reference import reconstruct_one

        t = time.perf_counter()
        for i in range(a.part1_ref_frames):
            reconstruct_one(base, feats.sensors, feats.orientations[i], feats.ranges[i], feats.heights[i], 33, GAMMA)
        out["one_row_reference"] = {"frames": a.part1_ref_frames,
                                    "frames_per_s": a.part1_ref_frames / (time.perf_counter() - t)}
    out["load_average_after"] = os.getloadavg()
    out["peak_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    emit({"benchmark": "reconstruct", **out})


if __name__ == "__main__":
    main()
