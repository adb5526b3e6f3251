"""The pipeline on the real thigh IMUs of qmt-fullbody (a walk and knee tracking, not a leg-agility task): it runs
and says what it found, and gives no UPDRS score to a movement that is not the seated task."""

from __future__ import annotations

import warnings

import pytest

from inertia.datasets import present_datasets

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


def test_qmt_thighs_report_what_they_found():
    if "qmt-fullbody" not in present_datasets():
        pytest.skip("dataset qmt-fullbody is absent from the data home (INERTIA_DATA)")
    from inertia.legagility.protocols.qmt import run_qmt_thighs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the DOT files' DeviceTag quirks, reported by the reader
        rows = run_qmt_thighs()
    assert {r["sensor"] for r in rows} == {"upper_leg_left", "upper_leg_right", "femur"}
    for r in rows:
        assert r["issues"], r
        assert r["updrs"] is None, r
        assert any("not a" in i or "no valid repetitions" in i for i in r["issues"]), r
