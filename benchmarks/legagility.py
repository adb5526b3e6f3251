"""Leg agility: the simulated evaluation protocol (issue 17) and the pipeline's speed, printed as JSON.

    PYTHONPATH=src python benchmarks/legagility.py --sessions 200 --json .out/legagility_eval.json

Speed: seconds per session of the whole analysis (alignment, VQF, segmentation, variables, rules), with its plain
baseline in the same run: the orientation filter alone (``estimate_orientation`` on the same two streams).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from inertia.legagility.analyze import analyze_session
from inertia.legagility.protocols.simulated import EVALUATION_SEEDS, evaluate_simulated
from inertia.legagility.simulate import simulate_session
from inertia.orientation import estimate_orientation


def _speed(n: int = 5) -> dict[str, float]:
    sims = [simulate_session("pd-updrs1", 500 + i) for i in range(n)]
    t0 = time.perf_counter()
    for s in sims:
        analyze_session(s.left.stream(), s.right.stream())
    t1 = time.perf_counter()
    for s in sims:
        for leg in (s.left, s.right):
            estimate_orientation(leg.stream("t"), "vqf", use_mag=False)
    t2 = time.perf_counter()
    return {"analyze_s_per_session": (t1 - t0) / n, "baseline_vqf_only_s_per_session": (t2 - t1) / n,
            "samples_per_session": float(sum(s.left.time.size + s.right.time.size for s in sims) / n)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sessions", type=int, default=200)
    ap.add_argument("--first-seed", type=int, default=EVALUATION_SEEDS.start)
    ap.add_argument("--method", default="vqf")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    res = evaluate_simulated(a.sessions, a.first_seed, method=a.method)
    out = {"summary": res.summary, "settings": res.settings, "wall_time_s": time.perf_counter() - t0,
           "speed": _speed()}
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        res.to_json(a.json)
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
