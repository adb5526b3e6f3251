"""Orientation benchmark on BROAD (+ RepoIMU T-stick when its reader is importable): prints the result JSON.

Usage (from the worktree root)::

    PYTHONPATH=src python benchmarks/orientation.py --broad $INERTIA_DATA/broad [--repoimu DIR] \
        [--json OUT.json] [--markdown OUT.md] [--check]

The plain baseline is ``accel_inclination`` (accelerometer-only tilt, no filter). ``--check`` exits non-zero
when a target is missed: vqf online/offline 9D default within 0.05 deg of the package figures measured in the same
run (2.70/2.41 deg on the 17 trials of the data home) and madgwick (original C variant, beta = 0.12) within
0.3 deg of BROAD's published mean on the trials present.

``wrapper_overhead`` in the JSON: the cost of ``estimate_orientation`` over calling vqf directly on the first BROAD
trial, online (``vqf.VQF(Ts).updateBatch``) and offline (``vqf.offlineVQF``), best of 5 each, same trial, same
(default) parameters, timed alternately in the same run. ``ratio``: against the direct call on arrays made
C-contiguous beforehand (what vqf requires; it refuses others), so every copy the wrapper makes counts against it;
``ratio_vs_direct_with_copy``: against the direct call that first makes the stream's arrays (column-major, as the
BROAD reader gives them) C-contiguous itself, as it must. ``cpu``: the same best-of-``repeats`` in process CPU
time (``time.process_time``, every thread of the process), measured on the same calls: on a machine shared with
other jobs the wall times also count the time the process waited for a core, the CPU times much less so.
``--overhead-only`` measures just that.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from inertia.evaluation.orientation import BenchmarkResult, run_benchmark


def published_madgwick(broad: Path, trials: dict[str, str]) -> dict[str, float]:
    d = json.loads((broad / "results_madgwick_average_rmse.json").read_text())["trials"]
    out = {}
    for g in ("all", "undisturbed", "disturbed"):
        names = [n for n, grp in trials.items() if g == "all" or grp == g]
        out[g] = float(np.mean([d[n]["tagp_parameters"]["total_rmse_deg"] for n in names]))
    return out


def package_vqf(broad: Path, trials: list[str]) -> dict[str, float]:
    """The vqf package called directly (no inertia code in the loop), BROAD's metric written out here again."""
    import scipy.io
    from vqf import VQF, offlineVQF

    def total_rmse(q, ref, mov):
        w = q[:, 0] * ref[:, 0] + np.sum(q[:, 1:] * ref[:, 1:], axis=1)  # w of q ⊗ ref⁻¹
        e = 2 * np.arccos(np.clip(np.abs(w / np.linalg.norm(q, axis=1) / np.linalg.norm(ref, axis=1)), 0, 1))
        return float(np.rad2deg(np.sqrt(np.nanmean(e[mov] ** 2))))

    on, off = [], []
    for n in trials:
        d = scipy.io.loadmat(broad / "data_mat" / f"{n}.mat")
        g, a, m = (np.ascontiguousarray(d[k]) for k in ("imu_gyr", "imu_acc", "imu_mag"))
        ts = 1.0 / float(d["sampling_rate"].item())
        mov = d["movement"].ravel().astype(bool)
        on.append(total_rmse(VQF(ts).updateBatch(g, a, m)["quat9D"], d["opt_quat"], mov))
        off.append(total_rmse(offlineVQF(g, a, m, ts)["quat9D"], d["opt_quat"], mov))
    return {"online_9d": float(np.mean(on)), "offline_9d": float(np.mean(off))}


def wrapper_overhead(broad: Path, repeats: int = 5) -> dict[str, dict[str, float]]:
    """Best-of-``repeats`` wall time (s) of vqf called directly vs through ``estimate_orientation`` on the first
    BROAD trial, online and offline, and their ratio (the wrapper's own cost: validation, gap scans, the still-phase
    unit check, copies, channel building)."""
    import time
    import warnings

    from vqf import VQF, offlineVQF

    from inertia.core.errors import InertiaWarning
    from inertia.io.broad import read_broad_trial
    from inertia.orientation import estimate_orientation

    d = broad / "data_mat" if (broad / "data_mat").is_dir() else broad
    path = sorted(d.glob("[0-9][0-9]_*.mat"))[0]
    s = read_broad_trial(path)
    g, a, m = (np.ascontiguousarray(s[k]) for k in ("imu.gyr", "imu.acc", "imu.mag"))
    ts = 1.0 / float(s.rate)

    def c(k: str) -> np.ndarray:
        return np.ascontiguousarray(s[k])

    calls = {
        "online": (lambda: VQF(ts).updateBatch(g, a, m),
                   lambda: VQF(ts).updateBatch(c("imu.gyr"), c("imu.acc"), c("imu.mag")),
                   lambda: estimate_orientation(s, "vqf", sensor="imu")),
        "offline": (lambda: offlineVQF(g, a, m, ts, None),
                    lambda: offlineVQF(c("imu.gyr"), c("imu.acc"), c("imu.mag"), ts, None),
                    lambda: estimate_orientation(s, "vqf", sensor="imu", offline=True)),
    }
    out: dict[str, dict[str, float]] = {}
    keys = ("direct_s", "direct_with_copy_s", "inertia_s")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        for mode, (direct, direct_copy, ours) in calls.items():
            best = dict.fromkeys(keys, np.inf)
            cpu = dict.fromkeys(keys, np.inf)
            for _ in range(repeats):
                for key, fn in zip(keys, (direct, direct_copy, ours), strict=True):
                    c0, t0 = time.process_time(), time.perf_counter()
                    fn()
                    best[key] = min(best[key], time.perf_counter() - t0)
                    cpu[key] = min(cpu[key], time.process_time() - c0)
            out[mode] = {**best, "ratio": best["inertia_s"] / best["direct_s"],
                         "ratio_vs_direct_with_copy": best["inertia_s"] / best["direct_with_copy_s"],
                         "cpu": {**cpu, "ratio": cpu["inertia_s"] / cpu["direct_s"]}}
    return {"trial": path.stem, "samples": int(s.n), "repeats": repeats, **out}  # type: ignore[dict-item]


def markdown(res: BenchmarkResult, cmd: str) -> str:
    def f(x):
        return "–" if x is None else f"{x:.2f}"

    lines = [f"BROAD, {len(res.trials)} trials, RMSE in degrees (BROAD's metric), produced by `{cmd}`", "",
             "| method | setting | dims | total (all) | heading (all) | inclination (all) | total undist. | "
             "total dist. | incl. undist. | incl. dist. | samples/s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m_key, m in res.methods.items():
        a, u, d = m.means["all"], m.means["undisturbed"], m.means["disturbed"]
        thr = m.throughput_samples_per_s
        lines.append(f"| {m_key} | {m.setting} | {m.dimensions} | {f(a['total_rmse_deg'])} | "
                     f"{f(a['heading_rmse_deg'])} | {f(a['inclination_rmse_deg'])} | {f(u['total_rmse_deg'])} | "
                     f"{f(d['total_rmse_deg'])} | {f(u['inclination_rmse_deg'])} | {f(d['inclination_rmse_deg'])} | "
                     f"{'–' if thr is None else f'{thr:,.0f}'} |")
    return "\n".join(lines) + "\n"


def markdown_repoimu(repo: dict) -> str:
    """The RepoIMU T-stick table (means over all trials and over the unsaturated ones) and the per-trial facts."""
    if repo.get("status") != "ok":
        return f"RepoIMU: {repo.get('status')} ({repo.get('reason', '')})\n"

    def f(x):
        return "–" if x is None else f"{x:.2f}"

    g = repo["groups"]
    mk = repo["marker_to_imu"]
    lines = [f"RepoIMU T-stick, {len(g['all'])} trials ({len(g['unsaturated'])} unsaturated), RMSE in degrees. "
             f"Rule: {repo['rule']}", "",
             f"Marker-to-IMU rotation (pooled fit): {mk['angle_deg']:.2f} deg, rotation vector "
             f"({', '.join(f'{v:.2f}' for v in mk['rotvec_deg'])}) deg, residual {mk['residual_rad_s']:.3f} rad/s "
             f"over {mk['samples']:,} samples.", "",
             "| method | incl. all (mean / median / max) | incl. unsat. (mean / median / max) | incl. unsat., raw "
             "reference | total unsat. (heading aligned once) | heading unsat. | total all | heading all |",
             "|---|---|---|---|---|---|---|---|"]
    for k, m in repo["methods"].items():
        a, u = m["means"]["all"], m["means"]["unsaturated"]
        lines.append(f"| {k} | {f(a['inclination_rmse_deg'])} / {f(a.get('inclination_rmse_median_deg'))} / "
                     f"{f(a.get('inclination_rmse_max_deg'))} | {f(u['inclination_rmse_deg'])} / "
                     f"{f(u.get('inclination_rmse_median_deg'))} / {f(u.get('inclination_rmse_max_deg'))} | "
                     f"{f(u['inclination_rmse_raw_reference_deg'])} | {f(u['total_rmse_deg'])} | "
                     f"{f(u['heading_rmse_deg'])} | {f(a['total_rmse_deg'])} | {f(a['heading_rmse_deg'])} |")
    lines += ["", "| trial | gyro saturated samples | reference jumps > 20 deg | reference NaN | world tilt (deg) | "
                  "vqf_offline_6d incl. | vqf_online_9d total (aligned) |", "|---|---|---|---|---|---|---|"]
    for n, t in repo["trials"].items():
        lines.append(f"| {n} | {t['gyro_saturated_samples']} | {t['reference_jumps_over_20deg']} | "
                     f"{t['reference_nan']} | {t['alignment']['world_tilt_deg']:.2f} | "
                     f"{f(repo['methods']['vqf_offline_6d']['trials'][n]['inclination_rmse_deg'])} | "
                     f"{f(repo['methods']['vqf_online_9d']['trials'][n]['total_rmse_deg'])} |")
    if repo.get("skipped"):
        lines += ["", "Skipped: " + "; ".join(f"{k}: {v}" for k, v in repo["skipped"].items())]
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--broad", type=Path, required=True)
    ap.add_argument("--repoimu", type=Path)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--markdown", type=Path)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--overhead-only", action="store_true", help="only the wrapper-overhead measurement")
    args = ap.parse_args()
    if args.overhead_only:
        print(json.dumps({"wrapper_overhead": wrapper_overhead(args.broad)}, indent=2))
        return 0
    overhead = wrapper_overhead(args.broad)
    res = run_benchmark(args.broad, repoimu_dir=args.repoimu)
    pub = published_madgwick(args.broad, res.trials)
    pkg = package_vqf(args.broad, list(res.trials))
    ours = {k: res.methods[k].means["all"]["total_rmse_deg"] for k in ("vqf_online_9d", "vqf_offline_9d")}
    mg = res.methods["madgwick_beta0.12"].means
    checks = {
        "vqf_online_9d_vs_package": {"ours": ours["vqf_online_9d"], "package": pkg["online_9d"]},
        "vqf_offline_9d_vs_package": {"ours": ours["vqf_offline_9d"], "package": pkg["offline_9d"]},
        "madgwick_beta0.12_vs_published": {g: {"ours": mg[g]["total_rmse_deg"], "published": pub[g]}
                                           for g in ("all", "undisturbed", "disturbed")},
    }
    ok = (abs(ours["vqf_online_9d"] - pkg["online_9d"]) < 0.05 and abs(ours["vqf_offline_9d"] - pkg["offline_9d"])
          < 0.05 and abs(mg["all"]["total_rmse_deg"] - pub["all"]) <= 0.3)
    out = res.to_dict()
    out["targets"] = {**checks, "met": ok}
    out["wrapper_overhead"] = overhead
    text = json.dumps(out, indent=2, default=float)
    if args.json:
        args.json.write_text(text, encoding="utf-8")
    if args.markdown:
        cmd = "PYTHONPATH=src python benchmarks/orientation.py --broad " + str(args.broad)
        if args.repoimu:
            cmd += " --repoimu " + str(args.repoimu)
        text_md = markdown(res, cmd)
        if args.repoimu:
            text_md += "\n" + markdown_repoimu(res.repoimu)
        args.markdown.write_text(text_md, encoding="utf-8")
    print(text)
    return 0 if (ok or not args.check) else 1


if __name__ == "__main__":
    sys.exit(main())
