"""Windows.to_pandas: one row per window, with subject and feature columns when given."""

from __future__ import annotations

import numpy as np
import pytest

from inertia import Channel, Interval, SensorStream, ValidationError
from inertia.core.windows import sliding_windows


def _windows():
    n = 400
    acc = np.random.default_rng(0).normal(size=(n, 3))
    acc[130] = np.nan
    s = SensorStream.regular(100.0, {"wrist.acc": Channel(acc, "m/s^2", kind="acc")}, t0=2.0,
                             intervals=[Interval(2.0, 3.495, "walk"), Interval(3.5, 6.0, "sit")])
    return sliding_windows(s, 1.0, 0.5)


def test_one_row_per_window_with_times_labels_and_validity():
    w = _windows()
    df = w.to_pandas()
    assert len(df) == len(w) == 7 and df.index.name == "window"
    assert list(df.columns) == ["start_s", "stop_s", "start_index", "label", "label_fraction", "valid"]
    np.testing.assert_allclose(df["start_s"], 2.0 + 0.5 * np.arange(7))
    np.testing.assert_allclose(df["stop_s"], 2.99 + 0.5 * np.arange(7))
    assert list(df["label"]) == ["walk", "walk", "walk", "sit", "sit", "sit", "sit"]
    assert list(df["valid"]) == [True, False, False, True, True, True, True]  # sample 130 lies in windows 1, 2
    assert df.attrs["inertia.windows"] == {"rate_hz": 100.0, "window_samples": 100, "step_samples": 50}


def test_subject_and_feature_columns():
    w = _windows()
    rms = np.sqrt(np.nanmean(w.data["wrist.acc"] ** 2, axis=1))  # (n_windows, 3)
    df = w.to_pandas(subject="S07", features={"acc_rms": rms, "n_nan": np.isnan(w.data["wrist.acc"]).sum((1, 2))})
    assert list(df.columns[6:]) == ["subject", "acc_rms[0]", "acc_rms[1]", "acc_rms[2]", "n_nan"]
    assert set(df["subject"]) == {"S07"}
    np.testing.assert_array_equal(df["acc_rms[2]"].to_numpy(), rms[:, 2])
    assert list(df["n_nan"]) == [0, 3, 3, 0, 0, 0, 0]


@pytest.mark.parametrize(("features", "match"), [
    ({"f": np.zeros(3)}, r"feature 'f' must have shape \(7,\) or \(7, k\)"),
    ({"f": np.zeros((7, 2, 2))}, r"feature 'f' must have shape"),
    ({"label": np.zeros(7)}, r"feature column 'label' is already a column"),
])
def test_features_of_the_wrong_shape_or_name_are_refused(features, match):
    with pytest.raises(ValidationError, match=match):
        _windows().to_pandas(features=features)
