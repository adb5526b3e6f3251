"""Features of ch. 3.2.2: p-feature, dev-feature (eqs. 3.1-3.2 against a plain loop), low-pass, main axis."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.activity.features import (
    NodeFeatures,
    dev_feature,
    feature_table,
    gain_from_static,
    lowpass,
    main_axis,
    p_feature,
    thesis_kinds,
)
from inertia.core.errors import ValidationError


def _acc(n=200, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([0.0, 9.81, 0.0]) + rng.standard_normal((n, 3))


def test_dev_feature_is_eq_3_1_with_the_mean_of_the_window_and_cut_borders():
    a = _acc(60)
    rate, window = 10.0, 0.6  # s = 3, L = 7
    got = dev_feature(a, rate, window)
    norm = np.linalg.norm(a, axis=1)
    for i in range(60):
        w = norm[max(0, i - 3): i + 4]
        mu = w.sum() / w.size  # eq. 3.2 as the text means it (not the printed L - 1)
        assert got[i] == pytest.approx(np.sqrt(np.sum((w - mu) ** 2) / (w.size - 1)), rel=1e-9)


def test_dev_feature_marks_gaps_and_is_si():
    a = _acc(50)
    a[20] = np.nan
    d = dev_feature(a, 10.0, 0.6)
    assert np.isnan(d[20]) and np.isfinite(d[19]) and np.isfinite(d[21])
    still = np.tile([0.0, 0.0, 9.81], (50, 1))
    assert np.allclose(dev_feature(still, 10.0), 0.0, atol=1e-6)


def test_p_feature_is_the_normalised_main_axis_component():
    a = np.array([[0.0, 3.0, 4.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(p_feature(a, "z"), [0.8, 0.0])
    np.testing.assert_allclose(p_feature(a, "-y"), [-0.6, 0.0])
    with pytest.raises(ValidationError, match="main axis"):
        p_feature(a, "w")


def test_main_axis_and_gain_from_a_static_period():
    st = np.tile([0.3, -9.7, 0.5], (40, 1))
    assert main_axis(st) == "-y"
    assert gain_from_static(st) * np.linalg.norm(st[0]) == pytest.approx(9.80665)


def test_lowpass_restarts_after_a_gap_and_keeps_nan():
    x = np.ones((100, 1))
    x[50:55] = np.nan
    y = lowpass(x, 25.0)
    assert np.isnan(y[50:55]).all()
    np.testing.assert_allclose(y[~np.isnan(y[:, 0])], 1.0, atol=1e-12)  # steady state from each run's start
    with pytest.raises(ValidationError, match="cutoff"):
        lowpass(x, 8.0, cutoff_hz=5.0)


def test_thesis_rule_and_feature_table():
    assert thesis_kinds("torso") == ("p", "dev") and thesis_kinds("right_leg") == ("p", "dev")
    assert thesis_kinds("left_arm") == ("dev",)
    t = feature_table({"torso": _acc(), "left_arm": _acc(seed=1)}, 25.0,
                      [NodeFeatures("torso", ("p", "dev"), "y"), NodeFeatures("left_arm", ("dev",))],
                      labels=["sit"] * 200, subject="1", baseline_window_s=1.0)
    assert t.names == ["torso.p", "torso.dev", "left_arm.dev"] and t.kinds == ["p", "dev", "dev"]
    assert t.values.shape == (200, 3) and t.extra["torso.mean"].shape == (200, 3)
    assert np.all(np.abs(t.values[:, 0]) <= 1)
    with pytest.raises(ValidationError, match="no acceleration for node"):
        feature_table({"torso": _acc()}, 25.0, [NodeFeatures("thigh")])
