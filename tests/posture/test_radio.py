"""The virtual body-area radio (inertia.sensors.radio)."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.core.errors import ValidationError
from inertia.sensors.radio import RadioLink, RadioModel, Torso, cm3_path_loss, cm4_path_loss, link_rss, multipath_field


def test_path_loss_models_use_the_cited_parameters():
    # IEEE 802.15.6 CM3 at 2.4 GHz: 6.6 log10(d / mm) + 36.1 dB
    np.testing.assert_allclose(cm3_path_loss([0.1, 1.0]), [6.6 * 2 + 36.1, 6.6 * 3 + 36.1])
    np.testing.assert_allclose(cm4_path_loss([1.0, 10.0]), [40.2, 60.2])


def test_multipath_is_static_smooth_and_has_the_stated_std():
    rng = np.random.default_rng
    x = np.random.default_rng(0).uniform(-1, 1, (4000, 3))
    f = np.stack([multipath_field(x, 4.0, 0.15, rng(s)) for s in range(40)])
    assert abs(f.std() - 4.0) < 0.4
    np.testing.assert_array_equal(multipath_field(x[:5], 4.0, 0.15, rng(3)), multipath_field(x[:5], 4.0, 0.15, rng(3)))
    near = np.stack([multipath_field(np.array([[0, 0, 0], [0.01, 0, 0], [0.5, 0, 0]]), 4.0, 0.15, rng(s))
                     for s in range(300)])
    assert np.corrcoef(near[:, 0], near[:, 1])[0, 1] > 0.95 > 0.3 > abs(np.corrcoef(near[:, 0], near[:, 2])[0, 1])


def test_link_rss_quantised_seeded_shadowed_and_lossy():
    t = np.arange(600) / 30.0
    x = np.tile([0.3, 0.0, 0.0], (600, 1))
    model = RadioModel(packet_loss=0.1, fading_db=2.0)
    link = RadioLink("A2", "T1", (-2.0, 0.0, 0.0), on_body=False)
    a = link_rss(link, x, t, model, np.random.default_rng(1), np.random.default_rng(2), Torso(center=(-0.18, 0.0)))
    b = link_rss(link, x, t, model, np.random.default_rng(1), np.random.default_rng(2), Torso(center=(-0.18, 0.0)))
    np.testing.assert_array_equal(a, b)
    ok = np.isfinite(a)
    assert 0.05 < (~ok).mean() < 0.15 and np.all(a[ok] == np.round(a[ok]))
    free = link_rss(link, x, t, model, np.random.default_rng(1), np.random.default_rng(2), None)
    assert np.nanmean(free) - np.nanmean(a) == pytest.approx(15.0, abs=0.5)  # torso between: shadowing
    with pytest.raises(ValidationError):
        RadioModel(fading_db=-1.0)
