"""The evaluation protocol on simulated sessions (issue 17's "Done when"): presets and seeds named up front, every
session simulated, analysed and scored against its ground truth.

Items: session ``i`` of ``n_sessions`` is preset ``PRESET_ORDER[i % 7]`` with seed ``first_seed + i``. The
evaluation seeds are :data:`EVALUATION_SEEDS` (10000-10199); the seeds the method was developed on are
:data:`TUNING_SEEDS` (1000-1009, every preset): no threshold was changed after an evaluation seed ran.

Metrics: a detected repetition matches a true one when their peaks are within ``match_s`` = 0.3 s (one-to-one,
nearest first); F1 over all legs; for legs whose true score is 0-3, the median |Θ error| (deg) and |Ω error| (%) of
the matched repetitions and the |right-left difference error| (percentage points) of Θ and Ω per session; UPDRS
exact and within-one rates over all legs; the optical correlations (z_H vs θ, v_H vs ω) per leg.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from inertia.core.results import ResultMixin
from inertia.legagility.analyze import analyze_session, session_truth
from inertia.legagility.optical import compare_optical
from inertia.legagility.results import LegResult
from inertia.legagility.simulate import simulate_session

__all__ = ["EVALUATION_SEEDS", "PRESET_ORDER", "TUNING_SEEDS", "SimulatedEvaluation", "evaluate_simulated",
           "match_peaks"]

PRESET_ORDER = ("healthy", "pd-updrs1", "updrs0", "updrs1", "updrs2", "updrs3", "updrs4")
TUNING_SEEDS = range(1000, 1010)
EVALUATION_SEEDS = range(10000, 10200)


@dataclass
class SimulatedEvaluation(ResultMixin):
    """Summary (``summary``: the metrics of the module docstring) and one row per leg (``legs``)."""

    summary: dict[str, Any] = field(default_factory=dict)
    legs: list[dict[str, Any]] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)


def match_peaks(est: np.ndarray, true: np.ndarray, tol_s: float = 0.3) -> list[tuple[int, int]]:
    """One-to-one pairs ``(i_est, i_true)`` of peak times within ``tol_s``, nearest pairs first."""
    pairs = sorted(((abs(e - t), i, j) for i, e in enumerate(est) for j, t in enumerate(true) if abs(e - t) <= tol_s))
    used_i, used_j, out = set(), set(), []
    for _, i, j in pairs:
        if i not in used_i and j not in used_j:
            used_i.add(i)
            used_j.add(j)
            out.append((i, j))
    return out


def _leg_row(est: LegResult | None, tru: LegResult, tol: float) -> dict[str, Any]:
    reps = est.repetitions if est is not None else []
    pairs = match_peaks(np.array([r.t_P for r in reps]), np.array([r.t_P for r in tru.repetitions]), tol)
    th = [abs(reps[i].Theta_deg - tru.repetitions[j].Theta_deg) for i, j in pairs]
    om = [abs(reps[i].Omega_deg_s / tru.repetitions[j].Omega_deg_s - 1) * 100 for i, j in pairs]
    return {"tp": len(pairs), "n_est": len(reps), "n_true": len(tru.repetitions), "theta_err_deg": th,
            "omega_err_pct": om, "score_true": tru.updrs.score if tru.updrs else None,
            "score_est": est.updrs.score if est is not None and est.updrs else None,
            "rule_est": est.updrs.rule if est is not None and est.updrs else "", "rule_true": tru.updrs.rule
            if tru.updrs else "", "issues": list(est.issues) if est is not None else []}


def evaluate_simulated(n_sessions: int = 200, first_seed: int = EVALUATION_SEEDS.start, *, method: str = "vqf",
                       match_s: float = 0.3, progress: Callable[[int, int], None] | None = None
                       ) -> SimulatedEvaluation:
    """Run the protocol over ``n_sessions`` sessions (see the module docstring); ``progress(done, total)``."""
    legs: list[dict[str, Any]] = []
    rl: list[dict[str, float]] = []
    for i in range(n_sessions):
        preset, seed = PRESET_ORDER[i % len(PRESET_ORDER)], first_seed + i
        sim = simulate_session(preset, seed)
        est = analyze_session(sim.left.stream(), sim.right.stream(), method=method)
        tru = session_truth(sim)
        kins = getattr(est, "_kinematics", {})
        for side in ("left", "right"):
            row = _leg_row(getattr(est, side), getattr(tru, side), match_s)
            leg = getattr(sim, side)
            if side in kins and len(getattr(est, side).repetitions) >= 3:
                k = kins[side]
                opt = compare_optical(k.time, k.theta, k.omega, leg.heel_time - leg.time[0], leg.heel_pos[:, 2])
                row.update(corr_z_theta=opt.corr_z_theta, corr_v_omega=opt.corr_v_omega)
            legs.append({"preset": preset, "seed": seed, "side": side, **row})
        both = all(r["score_true"] is not None and r["score_true"] <= 3 for r in legs[-2:])
        if both and est.right_left_difference_pct and tru.right_left_difference_pct:
            rl.append({k: abs(est.right_left_difference_pct[k] - tru.right_left_difference_pct[k])
                       for k in ("Theta", "Omega")})
        if progress is not None:
            progress(i + 1, n_sessions)
    return SimulatedEvaluation(_summary(legs, rl), legs, {"n_sessions": n_sessions, "first_seed": first_seed,
                                                          "method": method, "match_s": match_s,
                                                          "presets": list(PRESET_ORDER)})


def _summary(legs: list[dict[str, Any]], rl: list[dict[str, float]]) -> dict[str, Any]:
    tp = sum(r["tp"] for r in legs)
    n_est, n_true = sum(r["n_est"] for r in legs), sum(r["n_true"] for r in legs)
    prec, rec = tp / max(n_est, 1), tp / max(n_true, 1)
    low = [r for r in legs if r["score_true"] is not None and r["score_true"] <= 3]
    th = np.concatenate([r["theta_err_deg"] for r in low]) if low else np.zeros(0)
    om = np.concatenate([r["omega_err_pct"] for r in low]) if low else np.zeros(0)
    scored = [r for r in legs if r["score_true"] is not None]
    exact = [r["score_est"] == r["score_true"] for r in scored]
    within = [r["score_est"] is not None and abs(r["score_est"] - r["score_true"]) <= 1 for r in scored]
    z = [r["corr_z_theta"] for r in legs if "corr_z_theta" in r]
    v = [r["corr_v_omega"] for r in legs if "corr_v_omega" in r]

    def q(x: Any, p: float) -> float:
        return float(np.percentile(x, p)) if len(x) else float("nan")

    return {
        "n_legs": len(legs), "precision": prec, "recall": rec, "f1": 2 * prec * rec / max(prec + rec, 1e-12),
        "theta_err_median_deg": q(th, 50), "theta_err_p95_deg": q(th, 95),
        "omega_err_median_pct": q(om, 50), "omega_err_p95_pct": q(om, 95),
        "rl_theta_err_median_pp": q([r["Theta"] for r in rl], 50), "rl_theta_err_max_pp": q([r["Theta"] for r in rl],
                                                                                           100),
        "rl_omega_err_median_pp": q([r["Omega"] for r in rl], 50), "rl_omega_err_max_pp": q([r["Omega"] for r in rl],
                                                                                           100),
        "updrs_exact": float(np.mean(exact)) if exact else float("nan"),
        "updrs_within_one": float(np.mean(within)) if within else float("nan"),
        "corr_z_theta_range": [q(z, 0), q(z, 100)], "corr_v_omega_range": [q(v, 0), q(v, 100)],
        "corr_z_theta_median": q(z, 50), "corr_v_omega_median": q(v, 50),
    }
