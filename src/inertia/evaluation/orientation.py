"""Orientation benchmark protocol on BROAD (and RepoIMU T-stick when its reader is available).

Items come through :mod:`inertia.datasets` (``list_items``/``load_item``), methods through the orientation
registry (:func:`inertia.orientation.api.run_batch`) and the vectorised Madgwick pass, the ``tuned`` choice through
:func:`inertia.evaluation.crossval.nested_cross_validate` (tpcp). Reporting lives in ``benchmarks/orientation.py``
and the CLI.

Protocol (one run, same trials for every method):

- **Metric**: BROAD's own (:mod:`inertia.orientation.metrics`): total/heading/inclination RMSE (deg) of
  ``q_est ⊗ q_ref⁻¹`` over the ``movement`` samples, NaN reference rows left out and counted. 9D estimates are
  compared as they are (BROAD's reference is ENU, every method returns ENU by one fixed rotation). 6D estimates
  and the accelerometer-only tilt have no observable heading: they are compared on inclination only
  (their total/heading entries are ``None``).
- **Groups**: means over ``all`` trials present, ``undisturbed`` and ``disturbed`` (from the file names /
  trials.json), recomputed over the trials present (this copy of BROAD holds 17 of the 39).
- **Settings**: ``default`` (vqf: the package defaults; madgwick: beta = 0.1, Madgwick's own default),
  ``broad_tagp`` (madgwick only: beta = 0.12, BROAD's published tuned value, for the comparison with its
  published figures) and ``tuned``: two-fold cross-validation. Trials are split into folds A and B alternately
  within each group (by trial number); parameters are chosen on A (lowest mean total RMSE, inclination RMSE for
  6D) and applied to B, and vice versa, so every ``tuned`` figure comes from parameters that never saw that trial.
- **Throughput**: samples/s of each method on one trial (single stream, this machine), next to the wall time.

Madgwick runs in the ``original_c`` variant (BROAD's C code with the magnetometer factor-2 slip) as ``madgwick``
and in the fixed variant as ``madgwick_fixed``; the ``ahrs`` package (fixed variant) is timed for comparison.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from inertia.core.errors import DatasetError
from inertia.core.results import ResultMixin
from inertia.core.stream import SensorStream
from inertia.datasets import Item, list_items, load_item
from inertia.evaluation.crossval import ItemDataset, nested_cross_validate
from inertia.evaluation.folds import FoldRule, alternating_within_groups
from inertia.orientation.metrics import broad_errors

__all__ = ["BenchmarkResult", "MethodResult", "TrialScore", "folds", "run_benchmark"]

MADGWICK_BETAS = (0.01, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12, 0.15, 0.20, 0.30)
VQF_TAU_ACC = (1.5, 3.0, 6.0)
VQF_TAU_MAG = (5.0, 9.0, 18.0, 36.0)
GROUPS = ("all", "undisturbed", "disturbed")


@dataclass
class TrialScore(ResultMixin):
    """One method/setting on one trial: RMSEs (deg; ``None`` where not comparable) and the bookkeeping."""

    total_rmse_deg: float | None
    heading_rmse_deg: float | None
    inclination_rmse_deg: float
    params: dict[str, Any]
    samples_used: int
    reference_nan: int
    estimate_nan_ranges: list[list[int]] = field(default_factory=list)


@dataclass
class MethodResult(ResultMixin):
    """One method at one setting over the benchmark."""

    method: str
    setting: str
    dimensions: str
    description: str
    trials: dict[str, TrialScore]
    means: dict[str, dict[str, float | None]]
    throughput_samples_per_s: float | None = None
    tuning: dict[str, Any] | None = None


@dataclass
class BenchmarkResult(ResultMixin):
    """The whole benchmark: per method/setting results, the trial split, timing and notes."""

    dataset: str
    data_dir: str
    trials: dict[str, str]
    methods: dict[str, MethodResult]
    folds: dict[str, list[str]]
    wall_time_s: float
    throughput_samples_per_s: dict[str, float]
    repoimu: dict[str, Any]
    notes: list[str]

    def table(self) -> list[dict[str, Any]]:
        """Rows ``{key, method, setting, dims, group means..., throughput}`` for printing."""
        rows = []
        for key, m in self.methods.items():
            row: dict[str, Any] = {"key": key, "method": m.method, "setting": m.setting, "dims": m.dimensions}
            for g in GROUPS:
                for metric in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
                    row[f"{g}.{metric}"] = m.means[g][metric]
            row["throughput"] = m.throughput_samples_per_s
            rows.append(row)
        return rows


def _f(x: float) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def folds(trials: dict[str, str]) -> tuple[list[str], list[str]]:
    """Split trial names into folds A and B alternately within each group (sorted by name = by trial number)."""
    assign = alternating_within_groups(trials)
    return [n for n, f in assign.items() if f == 0], [n for n, f in assign.items() if f == 1]


def _dataset_root(path: Path, sub: str) -> Path:
    """The dataset's root whether ``path`` is the root or its ``sub`` folder."""
    return path.parent if path.name == sub and not (path / sub).is_dir() else path


def _load_broad(data_dir: Path) -> dict[str, SensorStream]:
    """Every BROAD trial (``NN_<group>_*.mat`` of ``data_mat``) read through :mod:`inertia.datasets`."""
    root = _dataset_root(data_dir, "data_mat")
    found = [it for it in list_items("broad", root) if "group" in it.facts]
    if not found:
        raise DatasetError(f"no BROAD trials (NN_*.mat) in {root / 'data_mat'}")
    out = {}
    for it in found:
        s = load_item(it)
        out[s.metadata["name"]] = s
    return out


def _score(q: np.ndarray, s: SensorStream, params: dict[str, Any], nine_d: bool) -> TrialScore:
    e = broad_errors(q, s["opt.quat"], s["trial.movement"])
    return TrialScore(
        total_rmse_deg=_f(e.total_rmse_deg) if nine_d else None,
        heading_rmse_deg=_f(e.heading_rmse_deg) if nine_d else None,
        inclination_rmse_deg=float(e.inclination_rmse_deg),
        params=params, samples_used=e.samples_used, reference_nan=e.reference_nan,
        estimate_nan_ranges=[list(r) for r in e.estimate_nan_ranges],
    )


def _means(scores: dict[str, TrialScore], groups: dict[str, str]) -> dict[str, dict[str, float | None]]:
    out: dict[str, dict[str, float | None]] = {}
    for g in GROUPS:
        names = [n for n in scores if g == "all" or groups[n] == g]
        out[g] = {"n_trials": len(names)}  # type: ignore[dict-item]
        for metric in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"):
            vals = [getattr(scores[n], metric) for n in names]
            out[g][metric] = None if not vals or any(v is None for v in vals) else float(np.mean(vals))
    return out


def _crossval(grid_scores: dict[Any, dict[str, TrialScore]], fa: list[str], fb: list[str], key: str
              ) -> tuple[dict[str, TrialScore], dict[str, Any]]:
    """Choose on fold A the grid point with the lowest mean ``key`` and score fold B with it, and vice versa.

    The choice is tpcp's nested ``GridSearch`` (:func:`nested_cross_validate`) over the per-trial scores already
    computed for every grid point (the Madgwick grid runs as one vectorised pass), so nothing is chosen on the
    fold it scores.
    """
    if not fa or not fb:
        return {}, {"skipped": "needs trials in both folds"}
    names = fa + fb
    cv, _ = FoldRule("predefined", assignment={**dict.fromkeys(fa, 0), **dict.fromkeys(fb, 1)}).splitter(names, [])
    res = nested_cross_validate(_lookup_pipeline(grid_scores), ItemDataset(names), {"point": list(grid_scores)},
                                lambda p, d: getattr(p.safe_run(d).score_, key), cv, metric=key)
    best = {tuple(sorted(f.test)): f.chosen["point"] for f in res.folds}
    out: dict[str, TrialScore] = {}
    chosen: dict[str, Any] = {}
    for name, evaluate in (("A", fb), ("B", fa)):
        point = best[tuple(sorted(evaluate))]
        chosen[f"tuned_on_{name}"] = {"params": point if not isinstance(point, tuple) else list(point),
                                      "applied_to": evaluate}
        for t in evaluate:
            out[t] = grid_scores[point][t]
    return out, chosen


def _lookup_pipeline(table: dict[Any, dict[str, TrialScore]]) -> Any:
    """A tpcp pipeline whose ``point`` parameter selects a grid point of the precomputed per-trial ``table``."""
    from tpcp import Pipeline

    class GridLookup(Pipeline):
        def __init__(self, point: Any = None, table: dict[Any, dict[str, TrialScore]] | None = None) -> None:
            self.point = point
            self.table = table

        def run(self, datapoint: ItemDataset) -> GridLookup:
            self.score_ = self.table[self.point][datapoint.item]  # type: ignore[index]
            return self

    return GridLookup(next(iter(table)), table)


def _vqf(g: np.ndarray, a: np.ndarray, m: np.ndarray | None, rate: float, offline: bool,
         params: dict[str, Any] | None = None) -> np.ndarray:
    """vqf through the method registry, with ``estimate_orientation``'s restart after NaN/implausible gaps."""
    from inertia.orientation.api import run_batch

    return run_batch("vqf", g, a, m, rate, {**(params or {}), "offline": offline})[0].quat


def _throughput(fn: Callable[[], Any], n: int) -> float:
    t0 = time.perf_counter()
    fn()
    return float(n / (time.perf_counter() - t0))


@dataclass
class _Run:
    """What every stage of one benchmark run shares: the trials, their folds and the results so far."""

    streams: dict[str, SensorStream]
    quick: bool
    say: Callable[[str], None]
    notes: list[str]
    methods: dict[str, MethodResult] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.groups = {n: str(s.metadata.get("group")) for n, s in self.streams.items()}
        self.fa, self.fb = folds(self.groups)
        self.rate = next(iter(self.streams.values())).rate
        self.imu = {n: (np.asarray(s["imu.gyr"]), np.asarray(s["imu.acc"]), np.asarray(s["imu.mag"]))
                    for n, s in self.streams.items()}

    def add(self, key: str, method: str, setting: str, dims: str, desc: str, scores: dict[str, TrialScore],
            tuning: dict[str, Any] | None = None) -> None:
        """Keep one method/setting's per-trial scores and their group means (a note when nothing ran)."""
        if not scores:
            self.notes.append(f"{key}: not run ({(tuning or {}).get('skipped', 'no trials')})")
            return
        scores = dict(sorted(scores.items()))
        self.methods[key] = MethodResult(method, setting, dims, desc, scores, _means(scores, self.groups), None,
                                         tuning)


def _select_trials(data_dir: Path, trials: Sequence[str] | None, notes: list[str]) -> dict[str, SensorStream]:
    """The BROAD trials to run: all present or ``trials``, without those lacking a movement-phase reference."""
    streams = _load_broad(data_dir)
    if trials is not None:
        missing = sorted(set(trials) - set(streams))
        if missing:
            raise DatasetError(f"trials not in {data_dir}: {', '.join(missing)}")
        streams = {k: streams[k] for k in trials}
    for name, s in list(streams.items()):
        if not np.any(np.all(np.isfinite(s["opt.quat"]), axis=1) & s["trial.movement"]):
            notes.append(f"{name}: no reference samples in the movement phase; skipped")
            del streams[name]
    return streams


def run_benchmark(
    broad_dir: str | Path,
    *,
    repoimu_dir: str | Path | None = None,
    trials: Sequence[str] | None = None,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
) -> BenchmarkResult:
    """Run every method on the BROAD trials in ``broad_dir`` (its root or its ``data_mat``); see the module docstring.

    Parameters
    ----------
    broad_dir
        BROAD's folder (its root or ``data_mat``), read through :mod:`inertia.datasets`.
    repoimu_dir
        RepoIMU's folder (its root or ``TStick``); ``None``: RepoIMU not run.
    trials
        Restrict to these trial names (default: all present).
    quick
        Smaller grids (for tests).
    progress
        Called with a short message per stage (the library never prints).

    Returns
    -------
    BenchmarkResult
        RMSEs in degrees, throughput in samples/s, wall time in s.
    """
    say = progress or (lambda _m: None)
    t_start = time.perf_counter()
    data_dir = Path(broad_dir)
    notes: list[str] = []
    r = _Run(_select_trials(data_dir, trials, notes), quick, say, notes)
    _run_vqf(r)
    _run_madgwick(r)
    _run_tilt(r)
    thr = _run_throughput(r)
    repo = _repoimu(repoimu_dir, say) if repoimu_dir is not None else {"status": "not requested"}
    return BenchmarkResult(
        dataset="BROAD", data_dir=str(data_dir), trials=r.groups, methods=r.methods, folds={"A": r.fa, "B": r.fb},
        wall_time_s=float(time.perf_counter() - t_start), throughput_samples_per_s=thr, repoimu=repo, notes=notes,
    )


def _run_vqf(r: _Run) -> None:
    """vqf online/offline x 9D/6D: package defaults, and (tauAcc, tauMag) chosen on the other fold."""
    tau_acc = (3.0,) if r.quick else VQF_TAU_ACC
    tau_mag = (9.0,) if r.quick else VQF_TAU_MAG
    for offline in (False, True):
        mode = "offline" if offline else "online"
        for nine_d in (True, False):
            dims = "9D" if nine_d else "6D"
            r.say(f"vqf {mode} {dims}")
            grid = [(ta, tm) for ta in tau_acc for tm in (tau_mag if nine_d else (None,))]
            grid_scores: dict[Any, dict[str, TrialScore]] = {}
            for ta, tm in grid:
                p = {"tauAcc": ta} if tm is None else {"tauAcc": ta, "tauMag": tm}
                grid_scores[(ta, tm)] = {
                    n: _score(_vqf(g, a, m if nine_d else None, r.rate, offline, p), r.streams[n],
                              {"offline": offline, **p}, nine_d)
                    for n, (g, a, m) in r.imu.items()
                }
            default = {n: _score(_vqf(g, a, m if nine_d else None, r.rate, offline), r.streams[n],
                                 {"offline": offline, "params": "package defaults"}, nine_d)
                       for n, (g, a, m) in r.imu.items()}
            key_m = "total_rmse_deg" if nine_d else "inclination_rmse_deg"
            r.add(f"vqf_{mode}_{dims.lower()}", "vqf", "default", dims, f"vqf {mode} {dims}, package defaults", default)
            tuned, chosen = _crossval(grid_scores, r.fa, r.fb, key_m)
            r.add(f"vqf_{mode}_{dims.lower()}_tuned", "vqf", "tuned", dims,
                  f"vqf {mode} {dims}, (tauAcc, tauMag) chosen on the other fold from {grid}", tuned, chosen)


def _run_madgwick(r: _Run) -> None:
    """Madgwick original C / fixed 9D and 6D over the beta grid, in one vectorised pass over trials x betas."""
    from inertia.orientation.methods.madgwick import madgwick_many

    betas = (0.10, 0.12) if r.quick else MADGWICK_BETAS
    r.say(f"madgwick grid: {len(r.imu)} trials x {len(betas)} betas x (original_c 9D, fixed 9D, 6D)")
    names = list(r.imu)
    mg: dict[tuple[str, bool], dict[float, dict[str, TrialScore]]] = {}
    jobs: list[tuple[str, float, str, bool]] = [(n, b, v, True) for n in names for b in betas
                                                 for v in ("original_c", "fixed")]
    jobs += [(n, b, "fixed", False) for n in names for b in betas]

    def keep(i: int, q: np.ndarray) -> None:
        n, b, variant, nine_d = jobs[i]
        key = (variant if nine_d else "6d", nine_d)
        mg.setdefault(key, {}).setdefault(b, {})[n] = _score(
            q, r.streams[n], {"beta": b, "variant": variant if nine_d else "imu"}, nine_d)

    n9 = sum(1 for j in jobs if j[3])
    madgwick_many([r.imu[n] for n in names], r.rate, [j[1] for j in jobs[:n9]], [j[2] for j in jobs[:n9]],
                  recording_index=[names.index(j[0]) for j in jobs[:n9]], dtype=np.float32, reduce=keep)
    madgwick_many([(r.imu[n][0], r.imu[n][1], None) for n in names], r.rate, [j[1] for j in jobs[n9:]],
                  [j[2] for j in jobs[n9:]], recording_index=[names.index(j[0]) for j in jobs[n9:]],
                  dtype=np.float32, reduce=lambda i, q: keep(i + n9, q))
    for (variant, nine_d), grid_scores_m in mg.items():
        dims = "9D" if nine_d else "6D"
        base = {"original_c": "madgwick", "fixed": "madgwick_fixed", "6d": "madgwick_6d"}[variant]
        desc = {"original_c": "Madgwick MARG, original C variant (BROAD's, magnetometer factor-2 slip)",
                "fixed": "Madgwick MARG, fixed magnetometer reference (as ahrs)",
                "6d": "Madgwick IMU (no magnetometer)"}[variant]
        r.add(base, "madgwick", "default", dims, f"{desc}, beta = 0.1", grid_scores_m[0.10])
        if 0.12 in grid_scores_m:
            r.add(f"{base}_beta0.12", "madgwick", "broad_tagp", dims, f"{desc}, beta = 0.12 (BROAD's published TAGP)",
                grid_scores_m[0.12])
        if not r.quick:
            tuned, chosen = _crossval(grid_scores_m, r.fa, r.fb,
                                      "total_rmse_deg" if nine_d else "inclination_rmse_deg")
            r.add(f"{base}_tuned", "madgwick", "tuned", dims, f"{desc}, beta chosen on the other fold from {betas}",
                tuned, chosen)



def _run_tilt(r: _Run) -> None:
    """The accelerometer-only inclination (the plain baseline)."""
    from inertia.orientation.methods.inclination import tilt_quaternions

    r.say("accel_inclination")
    r.add("accel_inclination", "accel_inclination", "default", "tilt",
        "accelerometer-only tilt (thesis eqs. 2.5-2.7), no parameters",
        {n: _score(tilt_quaternions(a), r.streams[n], {}, False) for n, (g, a, m) in r.imu.items()})
    r.notes.append("accel_inclination has no parameters: no tuned setting")



def _run_throughput(r: _Run) -> dict[str, float]:
    """Samples/s of each method on the first trial (single stream, this machine); also set on each result."""
    from inertia.orientation.methods.inclination import tilt_quaternions
    from inertia.orientation.methods.madgwick import madgwick_ahrs, madgwick_batch

    r.say("throughput")
    n0 = next(iter(r.imu))
    g, a, m = r.imu[n0]
    nn = g.shape[0]
    k = min(nn, 3000)
    thr = {
        "vqf_online_9d": _throughput(lambda: _vqf(g, a, m, r.rate, False), nn),
        "vqf_offline_9d": _throughput(lambda: _vqf(g, a, m, r.rate, True), nn),
        "vqf_online_6d": _throughput(lambda: _vqf(g, a, None, r.rate, False), nn),
        "vqf_offline_6d": _throughput(lambda: _vqf(g, a, None, r.rate, True), nn),
        "madgwick": _throughput(lambda: madgwick_batch(g, a, m, r.rate, 0.1), nn),
        "madgwick_6d": _throughput(lambda: madgwick_batch(g, a, None, r.rate, 0.1), nn),
        "madgwick_ahrs_package(first 3000 samples)": _throughput(
            lambda: madgwick_ahrs(g[:k], a[:k], m[:k], r.rate, 0.1), k),
        "accel_inclination": _throughput(lambda: tilt_quaternions(a), nn),
    }
    thr["madgwick_fixed"] = thr["madgwick"]
    for key, mres in r.methods.items():
        base = key.replace("_tuned", "").replace("_beta0.12", "")
        mres.throughput_samples_per_s = thr.get(base)

    return thr


REPOIMU_GYRO_RANGE = 7.3
"""rad/s: a T-stick sample with a gyroscope axis at or above this is taken as saturated. The gyroscope output of
every RepoIMU T-stick file peaks at 7.34-7.43 rad/s (420-426 deg/s) while the Vicon rates reach 16 rad/s there."""
REPOIMU_WINDOW_S = 1.0
"""s: the rest window at the start of each T-stick trial used to level the reference and to align heading once."""
REPOIMU_RULE = (
    "reference: Vicon quaternion (sensor-to-Vicon-world; identity at the first sample) rotated from the marker to "
    "the IMU frame by one fixed rotation fitted on all T-stick trials pooled (gyroscope vs Vicon angular velocity, "
    "saturated samples left out), then levelled by the accelerometer during the first 1 s of rest of each trial "
    "(same reference for every method). Inclination: BROAD's inclination error against it, every method. "
    "Heading: aligned once (constant offset, circular mean over the first 1 s) for every method with a heading "
    "(not accel_inclination); total/heading after that alignment. Default parameters only (no tuning on RepoIMU). "
    "Every sample counts (no movement annotation); NaN reference rows are left out and counted."
)


def _repoimu_keep(it: Item, read: Callable[[Path], SensorStream], streams: dict[str, SensorStream],
                  skipped: dict[str, str]) -> None:
    """Read one T-stick item into ``streams``, or say in ``skipped`` why it is not benchmarked."""
    import warnings

    from inertia.core.errors import InertiaWarning

    f = it.path
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InertiaWarning)  # quirks are in metadata["quirks"]
            s = read(f)
    except Exception as exc:  # a file the reader refuses is reported, not fatal
        skipped[f.name] = f"reader refused it: {exc}"
        return
    ok = np.all(np.isfinite(np.asarray(s["opt.quat"])), axis=1) if "opt.quat" in s else np.zeros(1, bool)
    if s.rate is None:
        skipped[f.name] = "irregular time stamps (pendulum); not benchmarked"
    elif not ok.any():
        skipped[f.name] = "no reference (the Vicon quaternion is all zeros)"
    else:
        streams[f.stem] = s


def _repoimu(repo_dir: str | Path, say: Callable[[str], None]) -> dict[str, Any]:
    """RepoIMU T-stick: every method at its default parameters against the aligned Vicon reference.

    See :data:`REPOIMU_RULE` and :mod:`inertia.orientation.alignment`. Pendulum files (irregular time stamps) and
    files without a reference (static) are listed as skipped. Means over ``all`` trials and over the trials
    whose gyroscope never reaches :data:`REPOIMU_GYRO_RANGE` (``unsaturated``)."""
    try:
        from inertia.io.repoimu import read_repoimu
    except ImportError as exc:
        return {"status": "skipped", "reason": f"inertia.io.repoimu is not importable ({exc}); the RepoIMU reader "
                                                "lives on branch io-binary"}
    from inertia.core import rotations
    from inertia.orientation.alignment import align_heading_once, align_reference, fit_marker_to_imu
    from inertia.orientation.methods.inclination import tilt_quaternions
    from inertia.orientation.methods.madgwick import madgwick_batch

    root = _dataset_root(Path(repo_dir), "TStick")
    tdir = root / "TStick"
    out: dict[str, Any] = {"status": "ok", "rule": REPOIMU_RULE, "trials": {}, "skipped": {}}
    streams: dict[str, SensorStream] = {}
    for it in list_items("repoimu", root):
        if it.facts.get("rig") == "tstick":
            _repoimu_keep(it, read_repoimu, streams, out["skipped"])
    if not streams:
        out["status"] = "skipped"
        out["reason"] = f"no T-stick trial with a reference in {tdir}"
        return out
    say("repoimu: marker-to-IMU rotation")
    fit = fit_marker_to_imu([(np.asarray(s["imu.gyr"]), np.asarray(s["opt.quat"]), s.time) for s in streams.values()],
                            max_gyr=REPOIMU_GYRO_RANGE)
    out["marker_to_imu"] = {"quat": fit.quat, "angle_deg": float(np.rad2deg(rotations.angle_between(
        rotations.identity(), np.asarray(fit.quat)))), "rotvec_deg": np.rad2deg(rotations.to_rotvec(
            np.asarray(fit.quat))).tolist(), "residual_rad_s": fit.residual, "samples": fit.samples}
    keys = ("vqf_online_9d", "vqf_online_6d", "vqf_offline_9d", "vqf_offline_6d", "madgwick", "madgwick_fixed",
            "madgwick_6d", "accel_inclination")
    per_method: dict[str, dict[str, Any]] = {k: {} for k in keys}
    for name, s in streams.items():
        say(f"repoimu {name}")
        g, a, m = (np.asarray(s[c]) for c in ("imu.gyr", "imu.acc", "imu.mag"))
        q_raw = np.asarray(s["opt.quat"])
        ref = align_reference(q_raw, a, g, s.time, window_s=REPOIMU_WINDOW_S, marker_to_imu=fit.quat)
        steps = np.rad2deg(rotations.angle_between(q_raw[:-1], q_raw[1:]))
        info = {"samples": int(s.time.size), "reference_nan": int((~np.all(np.isfinite(q_raw), axis=1)).sum()),
                "gyro_saturated_samples": int(np.any(np.abs(g) >= REPOIMU_GYRO_RANGE, axis=1).sum()),
                "reference_jumps_over_20deg": int(np.sum(steps > 20.0)), "alignment": ref.summary()}
        info["saturated"] = info["gyro_saturated_samples"] > 0
        ests = {
            "vqf_online_9d": _vqf(g, a, m, s.rate, False),
            "vqf_online_6d": _vqf(g, a, None, s.rate, False),
            "vqf_offline_9d": _vqf(g, a, m, s.rate, True),
            "vqf_offline_6d": _vqf(g, a, None, s.rate, True),
            "madgwick": madgwick_batch(g, a, m, s.rate, 0.1, variant="original_c"),
            "madgwick_fixed": madgwick_batch(g, a, m, s.rate, 0.1, variant="fixed"),
            "madgwick_6d": madgwick_batch(g, a, None, s.rate, 0.1),
            "accel_inclination": tilt_quaternions(a),
        }
        for k, q in ests.items():
            e_raw = broad_errors(q, q_raw)
            e = broad_errors(q, ref.quat)
            row: dict[str, Any] = {"inclination_rmse_deg": _f(e.inclination_rmse_deg),
                                   "inclination_rmse_raw_reference_deg": _f(e_raw.inclination_rmse_deg),
                                   "samples_used": e.samples_used, "reference_nan": e.reference_nan,
                                   "total_rmse_deg": None, "heading_rmse_deg": None, "heading_offset_deg": None}
            if k != "accel_inclination":
                h = align_heading_once(q, ref.quat, s.time, window_s=REPOIMU_WINDOW_S)
                eh = broad_errors(h.quat, ref.quat)
                row.update(total_rmse_deg=_f(eh.total_rmse_deg), heading_rmse_deg=_f(eh.heading_rmse_deg),
                           heading_offset_deg=h.offset_deg)
            per_method[k][name] = row
        out["trials"][name] = info
    groups = {"all": list(streams), "unsaturated": [n for n in streams if not out["trials"][n]["saturated"]]}
    metrics = ("inclination_rmse_deg", "inclination_rmse_raw_reference_deg", "total_rmse_deg", "heading_rmse_deg")
    out["methods"] = {}
    for k, rows in per_method.items():
        means: dict[str, Any] = {}
        for gname, names in groups.items():
            means[gname] = {"n_trials": len(names)}
            for metric in metrics:
                vals = [rows[n][metric] for n in names]
                means[gname][metric] = (None if not vals or any(v is None for v in vals) else float(np.mean(vals)))
                if metric == "inclination_rmse_deg" and means[gname][metric] is not None:
                    means[gname]["inclination_rmse_median_deg"] = float(np.median(vals))
                    means[gname]["inclination_rmse_max_deg"] = float(np.max(vals))
        out["methods"][k] = {"trials": rows, "means": means}
    out["groups"] = groups
    return out
