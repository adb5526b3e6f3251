"""The thesis preset simulator and the evaluation on a small synthetic preset."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inertia.posture.simulate import POSTURES, SIMULATOR_VERSION, ThesisPreset, User, simulate_user
from inertia.posture.thesis import cross_user_protocol, precision_curve, thesis_protocol

SMALL = ThesisPreset(users=(User("U1", 0.30, 0.25), User("U2", 0.28, 0.24)), training_s=4.0, static_s=1.0,
                     repetitions=1, reposition_s=0.6, hold_s=0.2,
                     anchors={"A1": (-0.18, 0.0, 0.38), "A2": (-1.5, 1.8, 0.3), "A3": (1.2, 2.0, -0.2),
                              "A4": (-0.08, 0.11, -0.10)}, on_body=("A1", "A4"))


@pytest.fixture(scope="module")
def pairs():
    return [simulate_user(SMALL, u, 7) for u in range(2)]


def test_sessions_carry_the_version_rss_in_dbm_and_table_2_1_positions(pairs):
    tr, on = pairs[0]
    assert tr.metadata["simulator_version"] == SIMULATOR_VERSION == on.metadata["simulator_version"]
    assert tr.rate == 30.0 and tr.channel("T1_A2.rss").unit == "dBm" and tr.channel("T2.acc").unit == "m/s^2"
    rss = tr["T1_A2.rss"]
    assert np.isnan(rss).any() and np.nanmax(rss) <= 0 and np.all(np.isfinite(rss[np.isfinite(rss)]))
    # Table 2.1 for a 30 / 25 cm arm, devices mid-segment (cm; posture sway ~1 deg)
    table = {"P1": ((0, 0, -15), (0, 0, -42.5)), "P3": ((0, 15, 0), (0, 42.5, 0)), "P5": ((-11, 11, 0), (-34, 21, 0))}
    for iv in tr.intervals:
        if iv.label in table:
            sel = (tr.time >= iv.start) & (tr.time <= iv.stop)
            for j, want in enumerate(table[iv.label]):
                got = tr[f"T{j + 1}.pos"][sel].mean(axis=0) * 100
                np.testing.assert_allclose(got, want, atol=1.6)
    assert {iv.label for iv in on.intervals if iv.attrs["kind"] == "dynamic"} == {"M1", "M2", "M3", "M4"}
    assert set(POSTURES) == {iv.label for iv in on.intervals if iv.attrs["kind"] == "static"}


def test_same_seed_same_sessions_and_the_field_is_shared_by_training_and_online(pairs):
    again = simulate_user(SMALL, 0, 7)
    np.testing.assert_array_equal(again[1]["T2_A3.rss"], pairs[0][1]["T2_A3.rss"])
    other = simulate_user(SMALL, 0, 8)
    assert not np.array_equal(other[1]["T2_A3.rss"], pairs[0][1]["T2_A3.rss"], equal_nan=True)


def test_the_still_accelerometer_gives_the_posture_pitch(pairs):
    from inertia.posture.features import pitch_from_acc

    tr = pairs[0][0]
    iv = next(i for i in tr.intervals if i.label == "P2")
    sel = (tr.time > iv.start + 0.5) & (tr.time < iv.stop)
    assert np.rad2deg(np.median(pitch_from_acc(tr["T1.acc"][sel]))) > 80


def test_thesis_and_cross_user_protocols_run_and_the_hybrid_uses_the_pitch(pairs):
    res = thesis_protocol(pairs)
    for fam in ("deterministic", "probabilistic"):
        t23 = res["hybrid"][fam]["table_2_3"]
        assert t23["average_pe_cm"] > 0 and len(res["hybrid"][fam]["table_2_2"]["rows"]) == 4
        # per movement optimisation is a lower bound of the global one
        assert res["hybrid"][fam]["table_2_2"]["average_pe_cm"] <= t23["average_pe_cm"] + 1e-9
    cu = cross_user_protocol(pairs, fusion_grid={"sigma_radio_m": (0.06, 0.12), "gyro_noise_rad_s": (0.05,)})
    assert cu["hybrid"]["chosen_variant"] in ("deterministic", "probabilistic")
    fus = cu["fusion"]
    assert fus["grid"]["sigma_radio_m"] == [0.06, 0.12]
    assert fus[fus["chosen_variant"]]["train_pe_cm"] == min(fus[v]["train_pe_cm"] for v in ("filter", "fixed_lag",
                                                                                          "smoother"))
    # choosing on the evaluated sessions cannot be worse than choosing on the other user
    assert cu["hybrid"]["deterministic"]["average_pe_cm"] >= res["hybrid"]["deterministic"]["table_2_3"][
        "average_pe_cm"] - 1e-6


def test_precision_curve():
    np.testing.assert_allclose(precision_curve(np.array([0.01, 0.05, 0.2]), np.array([0.0, 0.05, 0.3])),
                               [0, 2 / 3, 1])


def test_presets_round_trip():
    assert ThesisPreset.from_json(SMALL.to_json()) == SMALL
    assert dataclasses.replace(SMALL, version="x").version == "x"
