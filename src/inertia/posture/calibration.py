"""Calibration of the virtual radio's free parameter against the thesis's Table 2.3 (ch. 2.5).

The thesis's own method under its own protocol (hybrid recursive estimation, parameters optimised globally on the
evaluated sessions, averaged over five users) is run on the preset for each candidate value of one free parameter
of :class:`inertia.sensors.radio.RadioModel` (the temporal fading std ``fading_db`` by default); the chosen value
minimises ``|det - 9.1| / 9.1 + |prob - 12| / 12`` (average PE over both targets, cm). The result is frozen into
the defaults and :data:`inertia.posture.simulate.SIMULATOR_VERSION` by hand, before anything else is judged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from inertia.core.errors import ValidationError
from inertia.posture.simulate import ThesisPreset, simulate_user
from inertia.posture.thesis import _Family, _groups, session_arrays

__all__ = ["BAND", "TABLE_2_3_CM", "calibration_scan", "spread_summary"]

BAND = 0.20
"""The calibration's tolerance: each Table 2.3 average within 20 % of the thesis's."""

TABLE_2_3_CM = {"deterministic": (4.2, 14.0), "probabilistic": (6.1, 17.9)}
"""Table 2.3: PE (cm) of target 1 and target 2, deterministic and probabilistic (averages 9.1 and 12 cm)."""


def calibration_scan(values: Sequence[float], parameter: str = "fading_db", seed: int = 2014, n_users: int = 5,
                     progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
    """Table 2.3's figures on the preset for each value of ``parameter``; returns rows and the best value."""
    rows = []
    for i, v in enumerate(values):
        preset = ThesisPreset(radio=dataclasses.replace(ThesisPreset().radio, **{parameter: float(v)}))
        pairs = [simulate_user(preset, u, seed) for u in range(n_users)]
        S1, S2 = session_arrays(pairs)
        dyn = _groups(S1[0], "dynamic")
        row: dict[str, Any] = {parameter: float(v)}
        for fam, (want1, want2) in TABLE_2_3_CM.items():
            f = _Family(S1, S2, fam, "hybrid")
            c1, c2, _, pe2 = f.choose_global(list(range(n_users)))
            t1, t2 = float(f.pe1[c1][:, dyn].mean() * 100), float(pe2[c2][:, dyn].mean() * 100)
            row[fam] = {"target1_pe_cm": t1, "target2_pe_cm": t2, "average_pe_cm": (t1 + t2) / 2,
                        "relative_error": abs((t1 + t2) / 2 - (want1 + want2) / 2) / ((want1 + want2) / 2)}
        row["score"] = row["deterministic"]["relative_error"] + row["probabilistic"]["relative_error"]
        rows.append(row)
        if progress:
            progress(i + 1, len(values))
    best = min(rows, key=lambda r: r["score"])
    return {"parameter": parameter, "seed": seed, "users": n_users, "rows": rows, "best": best[parameter],
            "table_2_3_cm": TABLE_2_3_CM}


def spread_summary(scans: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Whether the frozen calibration holds in distribution: one :func:`calibration_scan` result per seed (each
    at one value, the frozen one) -> per seed and family the average PE (cm), its relative error against Table 2.3
    and whether it lies within :data:`BAND`; per family the mean, sample std, min and max over the seeds and the
    number of seeds inside the band; and whether target 2 is worse than target 1 on every seed."""
    rows, fams = [], {}
    for scan in scans:
        if len(scan["rows"]) != 1:
            raise ValidationError(f"seed {scan['seed']}: expected a scan at one value, got {len(scan['rows'])}")
        r = scan["rows"][0]
        row: dict[str, Any] = {"seed": scan["seed"], scan["parameter"]: r[scan["parameter"]]}
        for fam, (w1, w2) in TABLE_2_3_CM.items():
            v = r[fam]["average_pe_cm"]
            want = (w1 + w2) / 2
            row[fam] = {"average_pe_cm": v, "relative_error": (v - want) / want,
                        "within_band": bool(abs(v - want) <= BAND * want),
                        "target2_worse": bool(r[fam]["target2_pe_cm"] > r[fam]["target1_pe_cm"])}
        rows.append(row)
    for fam, (w1, w2) in TABLE_2_3_CM.items():
        v = np.array([row[fam]["average_pe_cm"] for row in rows])
        fams[fam] = {"thesis_cm": (w1 + w2) / 2, "band_cm": [(w1 + w2) / 2 * (1 - BAND), (w1 + w2) / 2 * (1 + BAND)],
                     "mean_cm": float(v.mean()), "std_cm": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                     "min_cm": float(v.min()), "max_cm": float(v.max()),
                     "seeds_within_band": int(sum(row[fam]["within_band"] for row in rows)),
                     "mean_relative_error": float((v.mean() - (w1 + w2) / 2) / ((w1 + w2) / 2)),
                     "target2_worse_every_seed": bool(all(row[fam]["target2_worse"] for row in rows))}
    return {"seeds": [row["seed"] for row in rows], "rows": rows, "families": fams, "band": BAND}
