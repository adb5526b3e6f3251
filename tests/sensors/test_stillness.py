"""Still-segment statistics: Allan deviation against closed forms, density recovery, still detection."""

from __future__ import annotations

import json

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.sensors.noise import ChannelNoise
from inertia.sensors.stillness import (
    NoiseStatistics,
    allan_deviation,
    detect_still,
    noise_statistics,
    still_runs,
)


def test_still_runs():
    m = np.array([0, 1, 1, 0, 1, 1, 1, 0, 1], dtype=bool)
    assert still_runs(m) == [(1, 3), (4, 7), (8, 9)]
    assert still_runs(m, min_length=3) == [(4, 7)]


def test_allan_deviation_of_white_noise_and_random_walk():
    rate = 200.0
    rng = np.random.default_rng(0)
    sigma = 0.5
    x = sigma * rng.standard_normal(400_000)
    taus, ad = allan_deviation(x, rate, [0.05, 0.5, 5.0])
    np.testing.assert_allclose(ad, sigma / np.sqrt(rate * taus), rtol=0.06)
    # rate random walk K: ADEV(τ) = K sqrt(τ/3)
    k = 0.01
    rw = np.cumsum(k * np.sqrt(1 / rate) * rng.standard_normal(400_000))
    taus, ad = allan_deviation(rw, rate, [10.0, 50.0])
    np.testing.assert_allclose(ad, k * np.sqrt(taus / 3), rtol=0.35)
    # too long a tau is NaN, not a made-up number
    _, ad = allan_deviation(x[:100], rate, [10.0])
    assert np.isnan(ad[0])


@pytest.mark.parametrize("signal", ["white", "random_walk", "white_plus_drift"])
def test_allan_deviation_matches_allantools_when_installed(signal):
    allantools = pytest.importorskip(
        "allantools", reason="the allantools cross-check needs the crosscheck extra: pip install -e '.[crosscheck]'")
    rng = np.random.default_rng(1)
    x = {"white": rng.standard_normal(20_000),
         "random_walk": np.cumsum(rng.standard_normal(20_000)) * 1e-2,
         "white_plus_drift": rng.standard_normal(20_000) + np.linspace(0.0, 3.0, 20_000)}[signal]
    taus, ad = allan_deviation(x, 100.0, [0.05, 0.1, 1.0, 10.0])
    _t2, ad2, *_ = allantools.oadev(x, rate=100.0, data_type="freq", taus=taus)
    np.testing.assert_allclose(ad, ad2, rtol=1e-6)


def test_noise_statistics_recovers_the_model():
    rate = 285.7
    nd = np.array([0.004, 0.002, 0.006])
    y = np.column_stack([ChannelNoise(noise_density=d).apply(np.zeros(60_000), rate, rng=i) for i, d in enumerate(nd)])
    y += [0.1, -0.2, 9.8]
    mask = np.ones(y.shape[0], dtype=bool)
    mask[20_000:21_000] = False  # two runs
    st = noise_statistics(y, rate, mask, unit="rad/s")
    assert st.runs == 2 and st.samples == 59_000
    np.testing.assert_allclose(st.noise_density, nd, rtol=0.05)
    np.testing.assert_allclose(st.std, nd * np.sqrt(rate / 2), rtol=0.03)
    np.testing.assert_allclose(st.mean, [0.1, -0.2, 9.8], atol=1e-3)
    back = NoiseStatistics.from_json(st.to_json())
    assert back.runs == 2 and np.allclose(back.std, st.std)
    json.loads(st.to_json())
    with pytest.raises(ValidationError):
        noise_statistics(y[:100], rate)


def test_detect_still():
    rate = 100.0
    n = 3000
    rng = np.random.default_rng(2)
    gyr = 0.003 * rng.standard_normal((n, 3))
    acc = np.tile([0, 0, 9.81], (n, 1)) + 0.05 * rng.standard_normal((n, 3))
    t = np.arange(n) / rate
    moving = (t > 10) & (t < 20)
    gyr[moving] += np.column_stack([np.sin(3 * t[moving]), np.zeros(moving.sum()), np.zeros(moving.sum())])
    acc[moving] += 2.0 * np.sin(5 * t[moving])[:, None]
    still = detect_still(gyr, acc, rate)
    assert still[(t < 9) | (t > 21)].mean() > 0.95
    assert still[(t > 10.5) & (t < 19.5)].mean() < 0.05


@pytest.mark.realdata
def test_broad_still_noise_matches_the_fitted_preset():
    """BROAD's rest phases vs virtual still signals at the BROAD-fitted model (docs/sensors.md, check b)."""
    import scipy.io as sio

    from inertia.core import rotations as R
    from inertia.sensors.noise import BROAD_AKTOS
    from inertia.sensors.synthesize import synthesize_segment
    from tests.conftest import dataset_dir

    f = dataset_dir("broad") / "data_mat" / "03_undisturbed_slow_rotation_C.mat"
    if not f.exists():
        pytest.skip(f"{f.name} not in the data home")
    m = sio.loadmat(f)
    rate = float(np.ravel(m["sampling_rate"])[0])
    still = ~np.ravel(m["movement"]).astype(bool) & detect_still(m["imu_gyr"], m["imu_acc"], rate)
    t = np.arange(0, 30.0 + 1e-9, 1 / 30)
    v = synthesize_segment(t, np.zeros((t.size, 3)), np.broadcast_to(R.from_ypr([0.3, 0.1, 0.0]), (t.size, 4)),
                           rate, noise=BROAD_AKTOS, seed=0, channels=("acc", "gyr", "mag"))
    for ch in ("gyr", "acc", "mag"):
        real = noise_statistics(m[f"imu_{ch}"], rate, still)
        virt = noise_statistics(getattr(v, ch), rate)
        np.testing.assert_allclose(np.mean(virt.noise_density), np.mean(real.noise_density), rtol=0.2, err_msg=ch)
        np.testing.assert_allclose(np.mean(virt.std), np.mean(real.std), rtol=0.2, err_msg=ch)
