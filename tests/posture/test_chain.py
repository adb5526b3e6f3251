"""Accelerometer pitch (eqs. 2.5-2.7) and the recursive chain (eqs. 2.8-2.10)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inertia.core.errors import ValidationError
from inertia.posture._chain import direction, recursive_chain
from inertia.posture.features import G, low_pass, magnitude_gate, pitch_from_acc


def test_pitch_of_a_still_accelerometer_is_arcsin_of_its_x_reading():
    theta = np.deg2rad([-90, -30, 0, 45, 90])
    acc = G * np.column_stack([np.sin(theta), np.zeros(5), np.cos(theta)])  # x pitched by theta, gravity read +g up
    np.testing.assert_allclose(pitch_from_acc(acc), theta, atol=1e-12)
    # eq. 2.6: a moving device (|a| != g) is normalised, so the arcsin argument stays in [-1, 1]
    np.testing.assert_allclose(pitch_from_acc(1.7 * acc), theta, atol=1e-12)
    assert np.isnan(pitch_from_acc(np.full((1, 3), np.nan))).all()


def test_magnitude_gate_and_low_pass():
    acc = np.array([[0, 0, G], [0, 0, G + 2.0], [0, 0, G - 0.5]])
    assert magnitude_gate(acc, xi=1.0).tolist() == [True, False, True]
    t = np.arange(300) / 100.0
    x = np.column_stack([np.sin(2 * np.pi * 0.5 * t) + 0.5 * np.sin(2 * np.pi * 30 * t)] * 3)
    y = low_pass(x, 100.0, 5.0)
    assert np.abs(y - np.sin(2 * np.pi * 0.5 * t)[:, None])[30:-30].max() < 0.05
    with pytest.raises(ValidationError):
        low_pass(x, 100.0, 60.0)


@settings(max_examples=30, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5), st.floats(-np.pi, np.pi), st.floats(-1.5, 1.5),
       st.floats(0.2, 0.4), st.floats(0.2, 0.35))
def test_exact_radio_heading_and_pitch_recover_the_arm(h1, p1, h2, p2, l1, l2):
    d = np.array([l1 / 2, l2 / 2])
    elbow = l1 * direction(h1, p1)
    truth = np.stack([d[0] * direction(h1, p1), elbow + d[1] * direction(h2, p2)])[None]
    # a radio estimate anywhere on the right horizontal ray gives the same heading (eq. 2.8)
    radio = truth.copy()
    radio[0, 0, :2] *= 3.0
    radio[0, 1, :2] = elbow[:2] + 2.0 * (truth[0, 1, :2] - elbow[:2])
    est = recursive_chain(radio, np.array([[p1, p2]]), [l1, l2], d)
    np.testing.assert_allclose(est.sensors, truth, atol=1e-9)
    np.testing.assert_allclose(est.joints[0, 1], elbow, atol=1e-9)
    np.testing.assert_allclose(est.joints[0, 2], elbow + l2 * direction(h2, p2), atol=1e-9)


def test_device_at_its_own_distance_and_joint_at_the_segment_length():
    # the text's meaning of eqs. 2.9-2.10: D at the sensor distance, B at the segment length (not swapped)
    est = recursive_chain(np.array([[[0.0, 1.0, 0.0], [0.0, 2.0, 0.0], [0.0, 3.0, 0.0]]]), np.zeros((1, 3)),
                          [0.30, 0.25, 0.08], [0.15, 0.125, 0.04])
    np.testing.assert_allclose(est.sensors[0, :, 1], [0.15, 0.425, 0.59])
    np.testing.assert_allclose(est.joints[0, :, 1], [0.0, 0.30, 0.55, 0.63])
    with pytest.raises(ValidationError):
        recursive_chain(np.zeros((1, 2, 3)), np.zeros((1, 2)), [0.3], [0.15, 0.1])
