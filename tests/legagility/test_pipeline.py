"""Leg agility on small simulated sessions: alignment, segmentation, variables, rules and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from inertia.core.stream import Channel, SensorStream
from inertia.legagility import analyze_session, session_truth, simulate_session
from inertia.legagility.features import decrement_onset
from inertia.legagility.pipeline import leg_kinematics
from inertia.legagility.results import SessionResult
from inertia.legagility.session_io import read_thigh, write_session
from inertia.legagility.updrs import UpdrsScorer, score_leg


@pytest.fixture(scope="module")
def pd_session():
    return simulate_session("pd-updrs1", 7)


def _matched(est, tru):
    te = np.array([r.t_P for r in est.repetitions])
    tt = np.array([r.t_P for r in tru.repetitions])
    return te.size == tt.size and bool(np.all(np.abs(te - tt) < 0.3))


def test_theta_follows_the_true_hip_flexion_for_any_mounting(pd_session):
    for leg in (pd_session.left, pd_session.right):
        k = leg_kinematics(leg.stream())
        err = np.rad2deg(np.abs(k.theta - leg.theta_true))
        assert np.median(err) < 0.5 and err.max() < 3.0
        femur_true = np.array([0.0, 0.0, 1.0])  # thigh frame: towards the hip
        from inertia.core.rotations import rotate_inverse
        f = rotate_inverse(leg.mount, femur_true)
        assert np.dot(f, k.alignment["femur_axis"]) > 0.98


def test_session_matches_its_truth(pd_session):
    est = analyze_session(pd_session.left.stream(), pd_session.right.stream())
    tru = session_truth(pd_session)
    for side in ("left", "right"):
        e, t = getattr(est, side), getattr(tru, side)
        assert _matched(e, t)
        th = np.abs([a.Theta_deg - b.Theta_deg for a, b in zip(e.repetitions, t.repetitions, strict=True)])
        om = np.abs([a.Omega_deg_s / b.Omega_deg_s - 1 for a, b in zip(e.repetitions, t.repetitions, strict=True)])
        assert np.median(th) <= 1.5 and np.median(om) <= 0.05
        assert e.updrs.score == t.updrs.score == 1
    assert abs(est.right_left_difference_pct["Omega"] - tru.right_left_difference_pct["Omega"]) <= 3
    assert tru.right_left_difference_pct["Omega"] < -15  # Table 4.2's subject B: right leg about 19 % slower
    back = SessionResult.from_json(est.to_json())
    assert back.left.repetitions[0].t_P == est.left.repetitions[0].t_P


def test_dot_export_reads_back_and_truth_has_the_analyze_keys(tmp_path):
    sim = simulate_session("healthy", 3)
    paths = write_session(sim, tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        left, name = read_thigh(paths["left"])
    assert name == "left" and abs(left.rate - 1e6 / 16667) < 1e-9
    np.testing.assert_allclose(left["left.gyr"], sim.left.gyr, atol=1e-5)
    truth = SessionResult.from_json(paths["truth"])
    rep = truth.to_dict()["left"]["repetitions"][0]
    assert {"t_S", "t_P", "t_E", "Theta_deg", "Omega_deg_s"} <= set(rep)
    assert truth.left.updrs.score == 0


@pytest.mark.parametrize("preset,score", [("updrs2", 2), ("updrs3", 3), ("updrs4", 4)])
def test_presets_give_their_scores(preset, score):
    sim = simulate_session(preset, 11)
    tru = session_truth(sim)
    est = analyze_session(sim.left.stream(), sim.right.stream())
    assert tru.left.updrs.score == tru.right.updrs.score == score
    assert est.left.updrs.score == score, est.left.updrs.rule


def test_hesitation_is_not_a_new_repetition():
    sim = simulate_session("pd-updrs1", 2)
    est = analyze_session(sim.left.stream(), None)
    assert len(est.left.repetitions) == 10
    assert est.left.variables["hesitations"] == 1
    assert any("right leg is missing" in i for i in est.issues)


def _stream(leg, gyr_scale=1.0, start=0):
    return SensorStream(leg.time[start:], {"t.acc": Channel(leg.acc[start:], "m/s^2", "sensor", kind="acc"),
                                           "t.gyr": Channel(leg.gyr[start:] * gyr_scale, "rad/s", "sensor",
                                                            kind="gyr")}, rate=1e6 / 16667)


def test_bad_input_is_reported(pd_session):
    leg = pd_session.left
    deg = analyze_session(_stream(leg, np.rad2deg(1.0)), None).left
    assert any("deg/s labelled rad/s" in i for i in deg.issues) and len(deg.repetitions) == 10
    i_mid = int(np.searchsorted(leg.time, leg.trajectory.t_S[0] + 0.3))
    mid = analyze_session(_stream(leg, start=i_mid), None).left
    assert any("mid-movement" in i for i in mid.issues) and any("expected" in i for i in mid.issues)
    still = SensorStream(leg.time, {"t.acc": Channel(np.tile(leg.acc[:1], (leg.time.size, 1)), "m/s^2", "sensor"),
                                    "t.gyr": Channel(np.zeros((leg.time.size, 3)), "rad/s", "sensor")},
                         rate=1e6 / 16667)
    none = analyze_session(still, None).left
    assert none.repetitions == [] and none.updrs is None
    assert any("not on a moving thigh" in i for i in none.issues)


def test_rules_and_manual_labels(pd_session):
    assert decrement_onset(np.array([30, 31, 30, 30, 29, 20, 18, 17, 16, 15.0])) == 6
    v = {"n_repetitions": 10, "Theta_mean_deg": 25.0, "decrement_onset": 0, "slowing_ratio": 1.0, "hesitations": 0,
         "interruptions": 3, "freezing": 0}
    assert score_leg(v).score == 2 and score_leg(v).rule.startswith("interruptions")
    assert score_leg({**v, "interruptions": 0, "freezing": 1}).score == 3
    tr = pd_session.left.trajectory
    labels = list(zip(tr.t_S, tr.t_P, tr.t_E, strict=True))[:10]
    from inertia.legagility.analyze import analyze_leg
    res = analyze_leg(leg_kinematics(pd_session.left.stream()), labels)
    assert [r.t_S for r in res.repetitions] == list(tr.t_S)


def test_trainable_scorer_learns_the_rules():
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(15, 30, 80), rng.uniform(40, 100, 80), np.zeros(80), np.ones(80),
                         np.zeros(80), rng.integers(0, 8, 80), np.zeros(80)])
    y = np.array([0 if i == 0 else 1 if i <= 2 else 2 if i <= 5 else 3 for i in X[:, 5]])
    est = UpdrsScorer().fit(X, y)
    assert est.score(X, y) > 0.9


def test_one_recording_holding_both_thighs_and_madgwick(pd_session):
    left, right = pd_session.left, pd_session.right
    n = min(left.time.size, right.time.size)
    both = SensorStream(left.time[:n], {
        "a.acc": Channel(left.acc[:n], "m/s^2", "sensor", kind="acc"),
        "a.gyr": Channel(left.gyr[:n], "rad/s", "sensor", kind="gyr"),
        "b.acc": Channel(right.acc[:n], "m/s^2", "sensor", kind="acc"),
        "b.gyr": Channel(right.gyr[:n], "rad/s", "sensor", kind="gyr")}, rate=1e6 / 16667)
    res = analyze_session(both, both, left_sensor="a", right_sensor="b", method="madgwick")
    assert res.left.sensor == "a" and res.right.sensor == "b"
    assert len(res.left.repetitions) == 10 and res.metadata["method"] == "madgwick"
    tru = session_truth(pd_session)
    assert _matched(res.left, tru.left)


def test_heel_marker_agrees_with_the_thigh_as_the_thesis_reports(pd_session):
    from inertia.legagility.optical import compare_optical, heel_amplitudes

    leg = pd_session.left
    k = leg_kinematics(leg.stream())
    opt = compare_optical(k.time, k.theta, k.omega, leg.heel_time - leg.time[0], leg.heel_pos[:, 2])
    assert opt.corr_z_theta >= 0.98 and opt.corr_v_omega >= 0.93  # thesis ch. 4.3.1: 0.98-0.99, 0.93-0.98
    assert abs(opt.lag_s) < 0.05
    tr = leg.trajectory
    amp = heel_amplitudes(leg.heel_time, leg.heel_pos[:, 2], tr.t_S, tr.t_P, tr.t_E)
    # the heel rises by thigh length x sin(theta) (shank kept vertical): 0.43 m x sin(Theta)
    expected = 0.43 * np.sin(np.deg2rad(np.array(tr.amplitude_deg)))
    np.testing.assert_allclose(amp.A, expected, rtol=0.02)
    assert all(s > 0 for s in amp.S)


def test_evaluation_protocol_scores_a_few_sessions():
    from inertia.legagility.protocols.simulated import evaluate_simulated, match_peaks

    assert match_peaks(np.array([1.0, 2.0, 5.0]), np.array([1.1, 2.5, 4.0])) == [(0, 0)]
    res = evaluate_simulated(2, 1000)
    assert res.summary["n_legs"] == 4 and res.summary["f1"] > 0.95
