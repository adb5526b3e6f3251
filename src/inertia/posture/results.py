"""Result dataclasses of ``inertia.posture`` (JSON round trip through :class:`inertia.core.results.ResultMixin`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from inertia.core.results import ResultMixin

__all__ = ["FingerprintBenchmark", "FingerprintScore"]


@dataclass(frozen=True)
class FingerprintScore(ResultMixin):
    """One fingerprinting method on a test set.

    ``mean_error_m``/``median_error_m``: horizontal error in the dataset's coordinates (UJIIndoorLoc: EPSG:3857
    metres); ``mean_error_ground_m``: the same divided by the projection's local scale (ground metres);
    ``building_hit_rate``/``floor_hit_rate``: share of test rows whose building / (building, floor) the
    neighbours' weighted vote gets right; ``params``: the configuration used (chosen by cross-validation).
    """

    mean_error_m: float
    median_error_m: float
    mean_error_ground_m: float
    building_hit_rate: float
    floor_hit_rate: float
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class FingerprintBenchmark(ResultMixin):
    """The UJIIndoorLoc protocol's result: our kNN, our p-kNN and plain scikit-learn kNN on the validation file.

    ``sklearn_equal_max_diff_m``: largest position difference between our kNN and scikit-learn's
    ``KNeighborsRegressor`` on identical settings (``radio_map="rows"``, the same metric, k and Shepard weights),
    over the validation rows without a distance tie at the k-th neighbour (counted in ``counts``);
    ``counts``: rows without any access point, 0 dBm readings, reference positions, CV folds; ``cv``: each
    candidate's cross-validated mean error (m) on the training file.
    """

    knn: FingerprintScore
    pknn: FingerprintScore
    sklearn_knn: FingerprintScore
    sklearn_equal_max_diff_m: float
    counts: dict[str, Any] = field(default_factory=dict)
    cv: dict[str, Any] = field(default_factory=dict)
