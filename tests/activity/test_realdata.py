"""Real data: the threshold classifier on DSADS (trained on p1-p3, tested on p4) and HAPT (one held-out user).

Reference figures: the thesis reports F1w about 0.85 with 5 nodes on OPPORTUNITY; DSADS's scripted, 5-minute
activities are easier, and the floors below are the figures of docs/activity.md's leave-one-subject-out run
rounded down (a regression in features or training drops them).
"""

from __future__ import annotations

import pytest
from tests.conftest import dataset_dir

from inertia.activity.model import test_model, train_model
from inertia.activity.protocols.data import load_dsads, load_hapt

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


def test_dsads_held_out_subject():
    root = dataset_dir("dsads")
    recs = load_dsads(root)
    model = train_model(recs[:3], ["torso", "right_leg", "left_leg"], dataset="dsads")
    rep = test_model(model, recs[3:])
    assert rep.subjects == ["4"]
    assert rep.per_class["walk"]["f1"] > 0.95 and rep.per_class["sit"]["f1"] > 0.9
    assert rep.f1_weighted > 0.8


def test_hapt_held_out_user_with_and_without_null():
    root = dataset_dir("hapt")
    model = train_model(load_hapt(root, [1, 2, 3, 4, 5]), dataset="hapt")
    rep = test_model(model, load_hapt(root, [6]))
    assert rep.n_null > 0 and rep.f1_weighted_with_null < rep.f1_weighted
    assert rep.f1_weighted > 0.6
