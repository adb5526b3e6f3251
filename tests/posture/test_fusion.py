"""The fusion filter: exact state restore, gyro-aided tracking, outlier rejection."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.posture._chain import direction
from inertia.posture._fusion import ArmFusionFilter, FusionParams, FusionState, run_fusion
from inertia.posture.features import G


def _arm(n: int = 300, rate: float = 30.0, seed: int = 0):
    """A horizontal sweep of a straight arm (heading 0 -> 90 deg, pitch 0) with exact acc/gyr, noisy radio."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    psi = np.linspace(0, np.pi / 2, n)
    rate_z = np.gradient(psi, t)
    acc = np.tile([0.0, 0.0, G], (n, 2, 1))
    gyr = np.zeros((n, 2, 3))
    gyr[:, :, 2] = rate_z[:, None]
    lengths, dist = np.array([0.3, 0.25]), np.array([0.15, 0.125])
    u = direction(psi, np.zeros(n))
    truth = np.stack([dist[0] * u, lengths[0] * u + dist[1] * u], axis=1)
    radio = truth + rng.normal(0, 0.03, truth.shape)
    return t, acc, gyr, radio, truth, lengths, dist


def test_state_restores_exactly():
    t, acc, gyr, radio, _, lengths, dist = _arm()
    full, _, _ = run_fusion(t, acc, gyr, radio, lengths, dist)
    f = ArmFusionFilter(lengths, dist)
    for i in range(150):
        f.update(float(t[i] - t[max(i - 1, 0)]), acc[i], gyr[i], radio[i])
    saved = FusionState.from_json(f.state.to_json())
    g = ArmFusionFilter(lengths, dist)
    g.state = saved
    rest = [g.update(float(t[i] - t[i - 1]), acc[i], gyr[i], radio[i])[0] for i in range(150, 300)]
    np.testing.assert_array_equal(np.array(rest), full[150:])


def test_gyro_aided_fusion_beats_the_raw_radio_and_rejects_outliers():
    t, acc, gyr, radio, truth, lengths, dist = _arm(seed=1)
    bad = radio.copy()
    bad[5::25, :, :2] *= -1.0  # gross radio outliers: the mirrored horizontal position
    est, _, st = run_fusion(t, acc, gyr, bad, lengths, dist)
    err_f = np.linalg.norm(est - truth, axis=-1).mean()
    err_r = np.linalg.norm(bad - truth, axis=-1).mean()
    assert err_f < 0.5 * err_r and err_f < 0.02
    assert st.n_rejected >= 10
    with pytest.raises(ValidationError):
        FusionParams(gate=0.0)


def test_smoother_ends_where_the_filter_ends_and_beats_it_on_noisy_radio():
    from inertia.posture._smoother import smooth_fusion

    t, acc, gyr, _, truth, lengths, dist = _arm(seed=2)
    noisy = truth + np.random.default_rng(5).normal(0, 0.08, truth.shape)
    p = FusionParams(sigma_radio_m=0.08)
    filt, _, _ = run_fusion(t, acc, gyr, noisy, lengths, dist, p)
    smooth, sj = smooth_fusion(t, acc, gyr, noisy, lengths, dist, p)
    np.testing.assert_allclose(smooth[-1, 0], filt[-1, 0], atol=1e-12)  # RTS: the last state is the filter's
    np.testing.assert_allclose(sj[:, 0], 0.0)
    e_f = np.linalg.norm(filt - truth, axis=-1).mean()
    e_s = np.linalg.norm(smooth - truth, axis=-1).mean()
    assert e_s < 0.8 * e_f
    with pytest.raises(ValidationError, match="per segment"):
        smooth_fusion(t, acc, gyr, noisy, lengths[:1], dist, p)


def test_fixed_lag_spans_the_filter_and_the_full_smoother():
    from inertia.posture._smoother import smooth_fusion

    t, acc, gyr, _, truth, lengths, dist = _arm(n=120, seed=3)
    noisy = truth + np.random.default_rng(6).normal(0, 0.08, truth.shape)
    filt, _, _ = run_fusion(t, acc, gyr, noisy, lengths, dist)
    full, _ = smooth_fusion(t, acc, gyr, noisy, lengths, dist)
    np.testing.assert_allclose(smooth_fusion(t, acc, gyr, noisy, lengths, dist, lag=0)[0][:, 0], filt[:, 0],
                               atol=1e-12)
    np.testing.assert_allclose(smooth_fusion(t, acc, gyr, noisy, lengths, dist, lag=500)[0], full, atol=1e-12)
    with pytest.raises(ValidationError, match="lag"):
        smooth_fusion(t, acc, gyr, noisy, lengths, dist, lag=-1)
