"""Bad input to a trained model: wrong or missing node, g instead of m/s^2, another rate, NaN gaps."""

from __future__ import annotations

import numpy as np
import pytest

from inertia.activity.model import ActivityModel, train_model
from inertia.activity.protocols.data import load_dsads
from inertia.core.errors import UnitError, ValidationError


@pytest.fixture(scope="module")
def trained(dsads_dir):
    recs = load_dsads(dsads_dir)
    return train_model(recs[:2], ["torso", "right_leg"], dataset="dsads"), recs[2]


def test_missing_node_names_the_nodes(trained):
    model, rec = trained
    with pytest.raises(ValidationError, match="no node.*right_leg.*--nodes"):
        model.classify({"torso": rec.acc["torso"], "thigh": rec.acc["right_leg"]}, 25.0)


def test_acceleration_in_g_is_refused(trained):
    model, rec = trained
    with pytest.raises(UnitError):
        model.classify({n: rec.acc[n] / 9.80665 for n in ("torso", "right_leg")}, 25.0)


def test_nan_gaps_are_null_and_counted_and_other_rates_resampled(trained):
    model, rec = trained
    acc = {n: rec.acc[n].copy() for n in ("torso", "right_leg")}
    acc["torso"][100:150] = np.nan
    labels, notes = model.classify(acc, 25.0)
    assert (labels[100:150] == "null").all() and any("50 samples" in n for n in notes)
    labels2, notes2 = model.classify({n: rec.acc[n] for n in ("torso", "right_leg")}, 50.0)
    assert any("resampled from 50.0 Hz" in n for n in notes2) and abs(labels2.size - rec.n / 2) <= 1


def test_a_model_file_that_is_not_one(tmp_path):
    from inertia.core.errors import FileFormatError

    p = tmp_path / "x.json"
    p.write_text('{"format": "something"}')
    with pytest.raises(FileFormatError, match="not an activity model"):
        ActivityModel.load(p)
