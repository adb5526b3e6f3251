"""Activity classification (thesis ch. 3): the trained threshold classifier, its features, baselines and metrics."""

from inertia.activity._threshold import OnlineThreshold, ThresholdClassifier
from inertia.activity.experiment import ExperimentResult, configurations, run_experiment
from inertia.activity.features import (
    FeatureTable,
    NodeFeatures,
    calibrate,
    dev_feature,
    feature_table,
    lowpass,
    main_axis,
    p_feature,
    thesis_kinds,
)
from inertia.activity.metrics import ClassificationReport, classification_report, f1_weighted
from inertia.activity.model import ActivityModel, train_model

__all__ = ["ActivityModel", "ClassificationReport", "ExperimentResult", "FeatureTable", "NodeFeatures",
           "OnlineThreshold", "ThresholdClassifier", "calibrate", "classification_report", "configurations",
           "dev_feature", "f1_weighted", "feature_table", "lowpass", "main_axis", "p_feature", "run_experiment",
           "thesis_kinds", "train_model"]
