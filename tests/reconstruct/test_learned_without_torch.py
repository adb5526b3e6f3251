"""Without PyTorch (the README's install, or Python 3.12/3.13) the learned peer's module imports, its inputs are
computed, and training says which extra to install."""

from __future__ import annotations

import sys

import pytest

from inertia.core.errors import ValidationError
from inertia.reconstruct import ideal_features, learned
from tests.reconstruct.conftest import varied_motion


def test_without_torch_the_inputs_work_and_training_names_the_extra(monkeypatch, db):
    monkeypatch.setitem(sys.modules, "torch", None)  # import torch raises ImportError
    assert not learned.have_torch()
    x = learned.peer_inputs(ideal_features(varied_motion(42, 10)))
    assert x.shape[1] == len(learned.input_names())
    with pytest.raises(ValidationError, match=r"inertia\[learned\]"):
        learned.train_peer(db, network=learned.PeerNetwork(max_epochs=1))
