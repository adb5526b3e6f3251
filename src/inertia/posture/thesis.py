"""The thesis's protocol (ch. 2.5) and the honest cross-user protocol on simulated sessions.

- :func:`thesis_protocol`: parameters chosen on the evaluated sessions themselves, as the thesis does (averaged over
  the five users): per movement (Table 2.2, a lower bound) and globally over all eight movements (Table 2.3);
  static PE of the global choice; precision vs accuracy (fig. 2.6) of the global choice.
- :func:`cross_user_protocol`: leave one user out: the configuration is chosen on the other users' sessions
  and the held-out user is scored with it; each family's headline is its best variant chosen on the training
  users.

PE values are returned in cm (``_cm``), as the thesis's tables.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.stream import SensorStream
from inertia.posture._fusion import FusionParams, run_fusion
from inertia.posture._smoother import smooth_fusion
from inertia.posture.evaluate import Config, SessionArrays, arrays_from_sessions, evaluate_config, search

__all__ = ["ACCURACY_GRID_M", "FUSION_GRID", "FUSION_VARIANTS", "cross_user_protocol", "fusion_errors",
           "FIXED_LAG", "precision_curve", "session_arrays", "thesis_protocol"]

ACCURACY_GRID_M = np.round(np.arange(0.0, 0.41, 0.01), 2)
"""Accuracies (m) at which fig. 2.6's precision is evaluated."""

FAMILIES = ("deterministic", "probabilistic")
Pairs = list[tuple[SensorStream, SensorStream]]
Progress = Callable[[str], None]


def session_arrays(pairs: Pairs) -> tuple[list[SessionArrays], list[SessionArrays]]:
    """Target 1 and target 2 arrays of every (training, online) pair."""
    return [arrays_from_sessions(t, o, 1) for t, o in pairs], [arrays_from_sessions(t, o, 2) for t, o in pairs]


def precision_curve(errors_m: NDArray[np.float64], grid_m: NDArray[np.float64] = ACCURACY_GRID_M
                    ) -> NDArray[np.float64]:
    """Precision (fraction of errors <= accuracy) at each accuracy of ``grid_m`` (fig. 2.6)."""
    e = np.sort(np.asarray(errors_m, dtype=np.float64))
    return np.searchsorted(e, grid_m, side="right") / max(len(e), 1)


def _groups(s: SessionArrays, kind: str) -> list[int]:
    return [i for i, k in enumerate(s.kinds) if k == kind]


def _choose(pe: NDArray[np.float64], users: list[int], groups: list[int]) -> int:
    return int(np.argmin(pe[:, users][:, :, groups].mean(axis=(1, 2))))


def _elbows(S1: list[SessionArrays], cfg: Config, mode: str) -> list[NDArray[np.float64]]:
    return [evaluate_config(s, cfg, mode)[1] for s in S1]


class _Family:
    """Both targets' search tables of one family and mode, with the elbow dependence of target 2."""

    def __init__(self, S1: list[SessionArrays], S2: list[SessionArrays], family: str, mode: str) -> None:
        self.S1, self.S2, self.family, self.mode = S1, S2, family, mode
        self.cfg1, self.pe1, _ = search(S1, family, mode)
        self._cache: dict[Any, tuple[list[Config], NDArray[np.float64]]] = {}

    def target2(self, elbows: list[NDArray[np.float64]] | None, key: Any) -> tuple[list[Config], NDArray[np.float64]]:
        if self.mode == "radio_only":
            key = "radio"
        if key not in self._cache:
            cfg, pe, _ = search(self.S2, self.family, self.mode, None if self.mode == "radio_only" else elbows)
            self._cache[key] = (cfg, pe)
        return self._cache[key]

    def choose_global(self, users: list[int]) -> tuple[int, int, list[Config], NDArray[np.float64]]:
        dyn = _groups(self.S1[0], "dynamic")
        c1 = _choose(self.pe1, users, dyn)
        cfg2, pe2 = self.target2(_elbows(self.S1, self.cfg1[c1], self.mode), ("global", c1))
        return c1, _choose(pe2, users, dyn), cfg2, pe2


def _pe_cm(pe: NDArray[np.float64], c: int, users: list[int], groups: list[int]) -> float:
    return float(pe[c, users][:, groups].mean() * 100)


def thesis_protocol(pairs: Pairs, progress: Progress | None = None) -> dict[str, Any]:
    """Tables 2.2 / 2.3, static PE and fig. 2.6 with parameters chosen on the evaluated sessions (the thesis's)."""
    S1, S2 = session_arrays(pairs)
    users = list(range(len(pairs)))
    dyn, sta = _groups(S1[0], "dynamic"), _groups(S1[0], "static")
    labels = S1[0].labels
    out: dict[str, Any] = {"users": [s.user for s in S1], "movements": [labels[g] for g in dyn]}
    for mode in ("radio_only", "hybrid"):
        res: dict[str, Any] = {}
        for fam in FAMILIES:
            if progress:
                progress(f"{mode} {fam}")
            f = _Family(S1, S2, fam, mode)
            c1, c2, cfg2, pe2 = f.choose_global(users)
            t1, t2 = _pe_cm(f.pe1, c1, users, dyn), _pe_cm(pe2, c2, users, dyn)
            err = np.concatenate([np.concatenate([evaluate_config(s, f.cfg1[c1], mode)[2][np.isin(s.group, dyn)]
                                                  for s in S1]),
                                  np.concatenate([evaluate_config(s2, cfg2[c2], mode, e)[2][np.isin(s2.group, dyn)]
                                                  for s2, e in zip(S2, _elbows(S1, f.cfg1[c1], mode),
                                                                   strict=True)])])
            # Table 2.2: each movement optimised on its own; target 2 on the elbows of target 1's choice there
            c1_g = {g: _choose(f.pe1, users, [g]) for g in dyn}
            comp = []
            for si, s in enumerate(S1):
                e = np.zeros((len(s.rss), 3))
                for g in dyn:
                    rows = s.group == g
                    e[rows] = evaluate_config(s, f.cfg1[c1_g[g]], mode)[1][rows]
                comp.append(e)
                del si
            cfg2g, pe2g = f.target2(comp, ("per_movement",))
            per_mov = []
            for g in dyn:
                c2g = _choose(pe2g, users, [g])
                per_mov.append({"movement": labels[g],
                                "target1": {"pe_cm": _pe_cm(f.pe1, c1_g[g], users, [g]), **f.cfg1[c1_g[g]].as_row()},
                                "target2": {"pe_cm": _pe_cm(pe2g, c2g, users, [g]), **cfg2g[c2g].as_row()}})
            res[fam] = {
                "table_2_3": {"target1": {"pe_cm": t1, **f.cfg1[c1].as_row()},
                              "target2": {"pe_cm": t2, **cfg2[c2].as_row()}, "average_pe_cm": (t1 + t2) / 2},
                "table_2_2": {"rows": per_mov, "average_pe_cm": float(np.mean(
                    [(r["target1"]["pe_cm"] + r["target2"]["pe_cm"]) / 2 for r in per_mov]))},
                "static_pe_cm": (_pe_cm(f.pe1, c1, users, sta) + _pe_cm(pe2, c2, users, sta)) / 2,
                "precision": precision_curve(err).tolist(),
            }
        out[mode] = res
    acc = []
    for s1, s2 in zip(S1, S2, strict=True):
        _, elbow, e1 = evaluate_config(s1, Config("deterministic", (1,), 1), "accelerometer_only")
        e2 = evaluate_config(s2, Config("deterministic", (1,), 1), "accelerometer_only", elbow)[2]
        acc.append([(e1[s1.group == g].mean() + e2[s2.group == g].mean()) / 2 * 100 for g in dyn])
    out["accelerometer_only"] = {"average_pe_cm": float(np.mean(acc)),
                                 "per_movement_pe_cm": np.mean(acc, axis=0).tolist()}
    out["accuracy_grid_m"] = ACCURACY_GRID_M.tolist()
    return out


FUSION_VARIANTS = {"filter": True, "fixed_lag": True, "smoother": False}
"""The fusion family's variants and whether each is online: the EKF (:mod:`inertia.posture._fusion`, causal, packet
by packet), its fixed-lag smoothing (:data:`FIXED_LAG` packets of look-ahead per segment: online with latency) and
its offline Rauch-Tung-Striebel smoothing over the whole recording (:mod:`inertia.posture._smoother`)."""

FIXED_LAG = 15
"""Look-ahead of the fixed-lag variant, packets per segment (0.5 s at 30 packets/s; the wrist's estimate 1 s late)."""


def fusion_errors(s1: SessionArrays, s2: SessionArrays, cfg1: Config, cfg2: Config,
                  params: FusionParams | None = None, variant: str = "filter"
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-packet errors (m) of the fusion ``variant`` for both targets, its radio inputs from ``cfg1``/``cfg2``."""
    r1 = evaluate_config(s1, cfg1, "radio_only")[0]
    r2 = evaluate_config(s2, cfg2, "radio_only")[0]
    args = (s1.time, np.stack([s1.acc, s2.acc], 1), np.stack([s1.gyr, s2.gyr], 1), np.stack([r1, r2], 1),
            s1.segment_lengths, s1.sensor_distances, params)
    if variant == "filter":
        sens = run_fusion(*args)[0]
    elif variant == "smoother":
        sens = smooth_fusion(*args)[0]
    elif variant == "fixed_lag":
        sens = smooth_fusion(*args, lag=FIXED_LAG)[0]
    else:
        raise ValidationError(f"fusion variant must be one of {sorted(FUSION_VARIANTS)}, got {variant!r}")
    return np.linalg.norm(sens[:, 0] - s1.truth, axis=1), np.linalg.norm(sens[:, 1] - s2.truth, axis=1)


FUSION_GRID = {"sigma_radio_m": (0.03, 0.06, 0.12, 0.24), "gyro_noise_rad_s": (0.02, 0.05, 0.15)}
"""The fusion filter's noise parameters the cross-user protocol chooses among, on the training users of each fold."""


def _fusion_candidates(base: FusionParams | None, grid: dict[str, tuple[float, ...]]) -> list[FusionParams]:
    b = base or FusionParams()
    return [dataclasses.replace(b, sigma_radio_m=r, gyro_noise_rad_s=g) for r in grid["sigma_radio_m"]
            for g in grid["gyro_noise_rad_s"]]


def _mean_groups(e: NDArray[np.float64], s: SessionArrays, groups: list[int]) -> list[float]:
    return [float(e[s.group == g].mean() * 100) for g in groups]


def cross_user_protocol(pairs: Pairs, progress: Progress | None = None,
                        fusion: FusionParams | None = None,
                        fusion_grid: dict[str, tuple[float, ...]] | None = None) -> dict[str, Any]:
    """Leave one user out: configurations chosen on the other users, scored on the held-out one (cm).

    The fusion family takes its radio positions from the deterministic hybrid configuration chosen on the training
    users of each fold; for each variant of :data:`FUSION_VARIANTS` (the online filter, its fixed-lag smoothing,
    the offline smoother) the noise parameters are chosen on the same training users among :data:`FUSION_GRID`
    (around ``fusion``, default :class:`FusionParams`; ``fusion_grid`` replaces it), never on the held-out user;
    the family's headline is the variant with the lower mean PE on the training users.
    """
    fgrid = FUSION_GRID if fusion_grid is None else fusion_grid
    cands = _fusion_candidates(fusion, fgrid)
    cache: dict[tuple[Any, int, int, str], tuple[NDArray[np.float64], NDArray[np.float64]]] = {}

    def fusion_run(cfg1: Config, cfg2: Config, u: int, ci: int, var: str
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        key = ((cfg1, cfg2), u, ci, var)
        if key not in cache:
            cache[key] = fusion_errors(S1[u], S2[u], cfg1, cfg2, cands[ci], var)
        return cache[key]

    S1, S2 = session_arrays(pairs)
    n = len(pairs)
    dyn, sta = _groups(S1[0], "dynamic"), _groups(S1[0], "static")
    labels = S1[0].labels
    out: dict[str, Any] = {}
    fusion_folds: dict[str, list[dict[str, Any]]] = {v: [] for v in FUSION_VARIANTS}
    for mode in ("radio_only", "hybrid"):
        fam_res: dict[str, Any] = {}
        for fam in FAMILIES:
            if progress:
                progress(f"cross-user {mode} {fam}")
            f = _Family(S1, S2, fam, mode)
            folds = []
            for u in range(n):
                train = [v for v in range(n) if v != u]
                c1, c2, cfg2, pe2 = f.choose_global(train)
                if mode == "hybrid" and fam == "deterministic":
                    for var in FUSION_VARIANTS:
                        if progress:
                            progress(f"fusion {var} fold {u + 1}/{n}")

                        def train_pe(ci: int, c1: int = c1, c2: int = c2, cfg2: list[Config] = cfg2,
                                     train: list[int] = train, cfg1: list[Config] = f.cfg1, var: str = var) -> float:
                            errs = [fusion_run(cfg1[c1], cfg2[c2], v, ci, var) for v in train]
                            return float(np.mean([np.mean(_mean_groups(e1, S1[v], dyn)) + np.mean(
                                _mean_groups(e2, S2[v], dyn)) for v, (e1, e2) in zip(train, errs, strict=True)]) / 2)

                        tpe = {ci: train_pe(ci) for ci in range(len(cands))}
                        best_ci = min(tpe, key=tpe.get)
                        e1, e2 = fusion_run(f.cfg1[c1], cfg2[c2], u, best_ci, var)
                        fusion_folds[var].append({"test_user": S1[u].user, "params": cands[best_ci].to_dict(),
                                                  "train_pe_cm": tpe[best_ci], "t1": _mean_groups(e1, S1[u], dyn),
                                                  "t2": _mean_groups(e2, S2[u], dyn),
                                                  "s1": _mean_groups(e1, S1[u], sta),
                                                  "s2": _mean_groups(e2, S2[u], sta)})
                folds.append({
                    "test_user": S1[u].user, "target1": {**f.cfg1[c1].as_row()}, "target2": {**cfg2[c2].as_row()},
                    "train_pe_cm": (_pe_cm(f.pe1, c1, train, dyn) + _pe_cm(pe2, c2, train, dyn)) / 2,
                    "pe_cm_target1": _pe_cm(f.pe1, c1, [u], dyn), "pe_cm_target2": _pe_cm(pe2, c2, [u], dyn),
                    "per_movement_cm": [(_pe_cm(f.pe1, c1, [u], [g]) + _pe_cm(pe2, c2, [u], [g])) / 2 for g in dyn],
                    "static_pe_cm": (_pe_cm(f.pe1, c1, [u], sta) + _pe_cm(pe2, c2, [u], sta)) / 2})
            t1 = float(np.mean([x["pe_cm_target1"] for x in folds]))
            t2 = float(np.mean([x["pe_cm_target2"] for x in folds]))
            fam_res[fam] = {"average_pe_cm": (t1 + t2) / 2, "target1_pe_cm": t1, "target2_pe_cm": t2,
                            "train_pe_cm": float(np.mean([x["train_pe_cm"] for x in folds])),
                            "static_pe_cm": float(np.mean([x["static_pe_cm"] for x in folds])),
                            "per_movement_cm": dict(zip([labels[g] for g in dyn],
                                                        np.mean([x["per_movement_cm"] for x in folds], 0).tolist(),
                                                        strict=True)),
                            "folds": folds}
        # the family's headline: its variant with the lower mean PE on the training users (never the test user)
        best = min(FAMILIES, key=lambda fm: fam_res[fm]["train_pe_cm"])
        out[mode] = {"average_pe_cm": fam_res[best]["average_pe_cm"], "chosen_variant": best, **fam_res}
    acc = []
    for s1, s2 in zip(S1, S2, strict=True):
        _, elbow, e1 = evaluate_config(s1, Config("deterministic", (1,), 1), "accelerometer_only")
        e2 = evaluate_config(s2, Config("deterministic", (1,), 1), "accelerometer_only", elbow)[2]
        acc.append({"dyn": [(e1[s1.group == g].mean() + e2[s2.group == g].mean()) / 2 * 100 for g in dyn],
                    "sta": [(e1[s1.group == g].mean() + e2[s2.group == g].mean()) / 2 * 100 for g in sta],
                    "t1": float(np.mean([e1[s1.group == g].mean() for g in dyn]) * 100),
                    "t2": float(np.mean([e2[s2.group == g].mean() for g in dyn]) * 100)})
    out["accelerometer_only"] = {
        "average_pe_cm": float(np.mean([a["dyn"] for a in acc])),
        "target1_pe_cm": float(np.mean([a["t1"] for a in acc])),
        "target2_pe_cm": float(np.mean([a["t2"] for a in acc])),
        "static_pe_cm": float(np.mean([a["sta"] for a in acc])),
        "per_movement_cm": dict(zip([labels[g] for g in dyn], np.mean([a["dyn"] for a in acc], 0).tolist(),
                                    strict=True)),
        "note": "no parameters: pitch with a constant heading (the trained postures' mean horizontal direction)"}
    fus: dict[str, Any] = {}
    for var, ff in fusion_folds.items():
        t1 = float(np.mean([x["t1"] for x in ff]))
        t2 = float(np.mean([x["t2"] for x in ff]))
        fus[var] = {"average_pe_cm": (t1 + t2) / 2, "target1_pe_cm": t1, "target2_pe_cm": t2,
                    "online": FUSION_VARIANTS[var], "train_pe_cm": float(np.mean([x["train_pe_cm"] for x in ff])),
                    "static_pe_cm": float(np.mean([x["s1"] + x["s2"] for x in ff])),
                    "per_movement_cm": dict(zip([labels[g] for g in dyn], np.mean(
                        [(np.array(x["t1"]) + np.array(x["t2"])) / 2 for x in ff], 0).tolist(), strict=True)),
                    "params": [x["params"] for x in ff]}
    best = min(fus, key=lambda v: fus[v]["train_pe_cm"])
    out["fusion"] = {"average_pe_cm": fus[best]["average_pe_cm"], "chosen_variant": best, **fus,
                     "grid": {k: list(v) for k, v in fgrid.items()},
                     "radio_input": "deterministic hybrid configuration chosen on the training users"}
    return out


def evaluation_report(pairs: Pairs, thesis: bool = True, progress: Progress | None = None) -> dict[str, Any]:
    """``inertia posture evaluate``'s JSON: the cross-user protocol per family with its breakdown, and (``thesis``)
    the thesis's own protocol under ``"thesis"``."""
    cu = cross_user_protocol(pairs, progress)
    fams = ("radio_only", "accelerometer_only", "hybrid", "fusion")

    def best(k: str) -> dict[str, Any]:
        return cu[k][cu[k]["chosen_variant"]] if "chosen_variant" in cu[k] else cu[k]

    rep: dict[str, Any] = {k: cu[k] for k in fams}
    rep["per_movement"] = {k: best(k)["per_movement_cm"] for k in fams}
    rep["per_target"] = {k: {"target1_pe_cm": best(k)["target1_pe_cm"], "target2_pe_cm": best(k)["target2_pe_cm"]}
                         for k in fams}
    rep["static"] = {k: best(k)["static_pe_cm"] for k in fams}
    rep["dynamic"] = {k: best(k)["average_pe_cm"] for k in fams}
    rep["params"] = {"protocol": "leave one user out; configuration chosen on the other users' dynamic movements",
                     "users": [t.metadata["user"]["name"] for t, _ in pairs],
                     "simulator_version": pairs[0][1].metadata.get("simulator_version"),
                     "seed": pairs[0][1].metadata.get("seed"),
                     "hybrid_folds": {fm: [{"test_user": f["test_user"], "target1": f["target1"],
                                            "target2": f["target2"]} for f in cu["hybrid"][fm]["folds"]]
                                      for fm in FAMILIES},
                     "fusion": {v: cu["fusion"][v]["params"] for v in FUSION_VARIANTS}}
    if thesis:
        rep["thesis"] = thesis_protocol(pairs, progress)
    return rep
