"""Weighted F1 of ch. 3.2.1 against the printed formula; null excluded and as a class; the figures."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from inertia.activity.experiment import ExperimentResult
from inertia.activity.metrics import ClassificationReport, classification_report, f1_weighted
from inertia.activity.plots import plot_by_node_count, plot_configurations, plot_confusion


def test_weighted_f1_is_the_thesis_formula_without_null():
    t = np.array(["sit"] * 6 + ["walk"] * 4 + [""] * 3)
    p = np.array(["sit"] * 5 + ["walk"] + ["walk"] * 3 + ["null"] + ["walk"] * 3)
    # by hand: sit prec 1, rec 5/6; walk prec 3/4, rec 3/4 (null samples left out)
    f_sit = 2 * 1 * (5 / 6) / (1 + 5 / 6)
    f_walk = 0.75
    assert f1_weighted(t, p) == pytest.approx(0.6 * f_sit + 0.4 * f_walk)
    assert f1_weighted(t, p, with_null=True) < f1_weighted(t, p)  # the 3 null samples are all misclassified


def test_report_has_the_cli_keys_and_round_trips():
    t = np.array(["sit", "sit", "walk", "", "walk"])
    p = np.array(["sit", "walk", "walk", "walk", None], dtype=object)
    rep = classification_report(t, p, subjects=["1"] * 5)
    d = rep.summary()
    assert set(d) >= {"f1_weighted", "f1_weighted_with_null", "per_class", "confusion", "n_samples", "subjects"}
    assert d["per_class"]["sit"] == {"precision": 1.0, "recall": 0.5, "f1": pytest.approx(2 / 3), "support": 2}
    assert d["confusion"]["labels"] == ["sit", "walk", "null"] and rep.n_null == 1
    assert ClassificationReport.from_json(rep.to_json()) == rep
    assert isinstance(plot_confusion(rep), Figure)


def test_experiment_figures():
    res = ExperimentResult("loso", {"a": ["a"], "a+b": ["a", "b"]},
                           {"threshold": {"a": {"1": 0.5, "2": 0.7}, "a+b": {"1": 0.9, "2": 1.0}},
                            "lda": {"a": {"1": 0.4}, "a+b": {}}})
    assert res.best("threshold") == "a+b" and np.isnan(res.mean("lda", "a+b"))
    assert isinstance(plot_configurations(res), Figure) and isinstance(plot_by_node_count(res), Figure)


def test_rotational_noise_degrades_with_the_angle_and_gives_a_range(dsads_dir):
    from inertia.activity.plots import plot_robustness
    from inertia.activity.protocols.data import load_dsads
    from inertia.activity.robustness import admissible_range, rotational_noise

    recs = load_dsads(dsads_dir)
    res = rotational_noise(recs, ["torso", "right_leg"], [-90, -30, 0, 30, 90], axes=("z",),
                           threshold_params={"l1_grid_s": (0,), "l2_grid_s": (0, 1), "l3_grid_s": (0,)})
    f = res.f1_weighted["z"]
    assert f[2] > 0.9 and f[0] < f[2] and f[4] < f[2]  # a 90 deg rotation breaks the p-features
    lo, hi = admissible_range(res, "z", 0.7)
    assert lo <= 0 <= hi and (lo, hi) != (-90, 90)
    assert isinstance(plot_robustness(res), Figure)
