"""The per-seed summary of the frozen calibration against Table 2.3's bands."""

from __future__ import annotations

import pytest

from inertia.core.errors import ValidationError
from inertia.posture.calibration import spread_summary


def _scan(seed: int, det: float, prob: float) -> dict:
    fam = lambda v: {"target1_pe_cm": v / 2, "target2_pe_cm": 1.5 * v, "average_pe_cm": v}  # noqa: E731
    return {"seed": seed, "parameter": "fading_db", "rows": [{"fading_db": 3.5, "deterministic": fam(det),
                                                              "probabilistic": fam(prob)}]}


def test_spread_counts_seeds_inside_the_20_percent_bands():
    s = spread_summary([_scan(0, 9.1, 12.0), _scan(1, 8.0, 9.5), _scan(2, 11.0, 14.0)])
    det, prob = s["families"]["deterministic"], s["families"]["probabilistic"]
    assert det["seeds_within_band"] == 2 and prob["seeds_within_band"] == 2  # 11.0 > 10.92; 9.5 < 9.6
    assert det["mean_cm"] == pytest.approx((9.1 + 8.0 + 11.0) / 3)
    assert prob["band_cm"] == pytest.approx([9.6, 14.4])
    assert s["rows"][1]["probabilistic"]["relative_error"] == pytest.approx(-2.5 / 12)
    assert det["target2_worse_every_seed"]
    with pytest.raises(ValidationError, match="one value"):
        spread_summary([{"seed": 0, "parameter": "fading_db", "rows": []}])
