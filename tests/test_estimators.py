"""Learners are scikit-learn estimators: found by walking the package, checked by scikit-learn's own suite."""

from __future__ import annotations

import importlib
import pkgutil

import numpy as np
import pytest
from sklearn.base import BaseEstimator, clone
from sklearn.utils.estimator_checks import parametrize_with_checks

import inertia
from inertia.activity import ThresholdClassifier
from inertia.core.errors import ValidationError
from inertia.orientation.calibration import SensorToSegment

# learners left out of parametrize_with_checks, with the reason (see each class's docstring)
NOT_ROW_LEARNERS = {
    "inertia.orientation.calibration.SensorToSegment": "fit takes a static pose and a functional movement of "
    "different lengths, and apply() maps orientations: no X rows to predict or transform",
    "inertia.reconstruct.learned.PeerNetwork": "its targets are (n, J, 4) quaternion arrays (segment orientations), "
    "not a 1D/2D y, and fitting needs PyTorch (the 'learned' extra)",
}
# learners whose rows are a time series declare the checks they cannot pass through expected_failed_checks
_NULL = ("predict labels a sample where no activity is detected with null_label (None by default): the output mixes "
         "the classes and None, which scikit-learn's check cannot compare or sort")
EXPECTED_FAILED: dict[type, dict[str, str]] = {
    ThresholdClassifier: {
        "check_fit_score_takes_y": _NULL,
        "check_supervised_y_2d": _NULL,
        "check_estimators_nan_inf": "NaN rows are gaps of a recording: they are never detected (labelled null), "
                                    "not refused",
        "check_classifiers_train": "a time-series learner: rows are consecutive samples and the refinement acts on "
                                   "run lengths, so i.i.d. shuffled blobs are not its input (and undetected rows are "
                                   "null)",
        "check_classifiers_train(readonly_memmap=True)": "as check_classifiers_train",
        "check_classifiers_train(readonly_memmap=True,X_dtype=float32)": "as check_classifiers_train",
    },
}


def _learners() -> dict[str, type]:
    """Public classes of inertia with a ``fit`` method (re-exports included)."""
    found: dict[str, type] = {}
    for info in pkgutil.walk_packages(inertia.__path__, "inertia."):
        if any(p.startswith("_") for p in info.name.split(".")) or info.name.startswith("inertia.cli"):
            continue
        for name, obj in vars(importlib.import_module(info.name)).items():
            if (not name.startswith("_") and isinstance(obj, type) and obj.__module__.startswith("inertia")
                    and callable(getattr(obj, "fit", None))):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found


def _row_learners() -> list[BaseEstimator]:
    return [cls() for q, cls in sorted(_learners().items()) if q not in NOT_ROW_LEARNERS]


def test_every_learner_is_a_scikit_learn_estimator():
    learners = _learners()
    assert "inertia.orientation.calibration.SensorToSegment" in learners
    assert [q for q, c in learners.items() if not issubclass(c, BaseEstimator)] == []
    assert set(NOT_ROW_LEARNERS) <= set(learners), "a left-out learner no longer exists: drop its entry"


@parametrize_with_checks(_row_learners(), expected_failed_checks=lambda est: EXPECTED_FAILED.get(type(est), {}))
def test_scikit_learn_checks(estimator, check):
    check(estimator)


def _static(up: np.ndarray, n: int = 50, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return 9.81 * up / np.linalg.norm(up) + 0.01 * rng.standard_normal((n, 3))


def _functional(axis: np.ndarray, n: int = 80, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.outer(np.sin(np.linspace(0, 6, n)), axis / np.linalg.norm(axis)) + 0.01 * rng.standard_normal((n, 3))


@pytest.mark.parametrize(("params", "fit_args"), [
    ({"vertical_axis": "z"}, (np.array([0.0, 0.0, 1.0]), None)),
    ({"vertical_axis": "-y", "functional_axis": "x", "functional_sign_hint": [1.0, 0.0, 0.0]},
     (np.array([0.0, -1.0, 0.2]), np.array([1.0, 0.1, 0.0]))),
])
def test_sensor_to_segment_follows_the_estimator_conventions(params, fit_args):
    est = SensorToSegment(**params)
    assert est.get_params() == {**SensorToSegment().get_params(), **params}  # stored untouched
    if "functional_sign_hint" in params:
        assert est.get_params()["functional_sign_hint"] is params["functional_sign_hint"]
    up, axis = fit_args
    fitted = est.fit(_static(up), None if axis is None else _functional(axis))
    assert fitted is est
    assert est.q_segment_to_sensor_.shape == (4,) and est.heading_determined_ is (axis is not None)
    twin = clone(est)
    assert twin.get_params() == est.get_params() and not hasattr(twin, "q_segment_to_sensor_")
    q = twin.fit(_static(up), None if axis is None else _functional(axis)).q_segment_to_sensor_
    np.testing.assert_array_equal(q, est.q_segment_to_sensor_)  # deterministic
    # the vertical segment axis maps onto the measured up direction
    from inertia.core import rotations
    e = np.zeros(3)
    e["xyz".index(params["vertical_axis"][-1])] = -1.0 if params["vertical_axis"].startswith("-") else 1.0
    got = rotations.rotate(est.q_segment_to_sensor_, e)
    np.testing.assert_allclose(got, up / np.linalg.norm(up), atol=0.01)


@pytest.mark.parametrize(("params", "match"), [({"vertical_axis": "w"}, "axis must be x, y or z"),
                                               ({"vertical_axis": "x", "functional_axis": "x"}, "must differ")])
def test_sensor_to_segment_checks_its_parameters_in_fit(params, match):
    est = SensorToSegment(**params)  # constructing never checks (scikit-learn's convention)
    with pytest.raises(ValidationError, match=match):
        est.fit(_static(np.array([1.0, 0.0, 0.0])), _functional(np.array([0.0, 1.0, 0.0])))
