"""A trained activity model: its nodes' feature configuration and a fitted threshold classifier, as readable JSON.

The JSON lists, for each activity, its features, thresholds with their units (p: ``1``, dev: ``m/s^2``),
refinement lengths (s) and priority, and the subjects, dataset and sampling rate it was trained on.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.activity._threshold import ThresholdClassifier
from inertia.activity.features import CUTOFF_HZ, DEV_WINDOW_S, NodeFeatures, feature_table
from inertia.core.atomic import write_text
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.units import check_plausible

__all__ = ["FORMAT", "ActivityModel"]

FORMAT = "inertia.activity.threshold/1"
UNITS = {"p": "1", "dev": "m/s^2"}


class ActivityModel:
    """Nodes + fitted :class:`ThresholdClassifier`; classifies a recording's accelerations.

    Parameters
    ----------
    nodes
        The feature configuration (one :class:`NodeFeatures` per node, in column order).
    classifier
        The fitted classifier over those columns.
    trained_on
        ``{"dataset": ..., "subjects": [...]}``.
    cutoff_hz, dev_window_s
        Feature extraction settings (Hz, s).
    """

    def __init__(self, nodes: Sequence[NodeFeatures], classifier: ThresholdClassifier,
                 trained_on: Mapping[str, Any] | None = None, cutoff_hz: float = CUTOFF_HZ,
                 dev_window_s: float = DEV_WINDOW_S) -> None:
        self.nodes = list(nodes)
        self.classifier = classifier
        self.trained_on = dict(trained_on or {})
        self.cutoff_hz = cutoff_hz
        self.dev_window_s = dev_window_s

    @property
    def rate_hz(self) -> float:
        """The training sampling rate (Hz)."""
        return float(self.classifier.rate_hz)

    def feature_names(self) -> list[str]:
        """Column names."""
        return [n for nf in self.nodes for n in nf.names()]

    def classify(self, acc: Mapping[str, ArrayLike], rate_hz: float) -> tuple[NDArray[np.str_], list[str]]:
        """Per-sample labels (``"null"`` where nothing is detected) and notes on what was handled.

        ``acc`` maps the model's node names to ``(n, 3)`` m/s^2 at ``rate_hz``. A rate other than the training
        rate is resampled (linear interpolation) to it and the labels come back at the training rate (a note says
        so). An accelerometer whose magnitude says g instead of m/s^2 is refused (:class:`UnitError`). NaN samples
        get no features and are labelled null (the note counts them).
        """
        notes: list[str] = []
        missing = [nf.node for nf in self.nodes if nf.node not in acc]
        if missing:
            raise ValidationError(f"the recording has no node(s) {', '.join(missing)} the model needs "
                                  f"(model nodes: {', '.join(nf.node for nf in self.nodes)}; recording: "
                                  f"{', '.join(acc)}); map names with --nodes REC=MODEL")
        data = {nf.node: np.asarray(acc[nf.node], dtype=np.float64) for nf in self.nodes}
        for n, a in data.items():
            check_plausible(a, "m/s^2", name=f"{n}.acc")
        if abs(rate_hz - self.rate_hz) > 1e-9:
            n0 = next(iter(data.values())).shape[0]
            t_old = np.arange(n0) / rate_hz
            t_new = np.arange(0.0, t_old[-1] + 1e-12, 1.0 / self.rate_hz)
            data = {k: np.column_stack([np.interp(t_new, t_old, v[:, j]) for j in range(3)]) for k, v in data.items()}
            notes.append(f"resampled from {rate_hz} Hz to the model's {self.rate_hz} Hz (linear); labels at "
                         f"{self.rate_hz} Hz")
        table = feature_table(data, self.rate_hz, self.nodes, cutoff_hz=self.cutoff_hz,
                              dev_window_s=self.dev_window_s)
        bad = ~np.isfinite(table.values).all(axis=1)
        if bad.any():
            notes.append(f"{int(bad.sum())} samples with missing data (NaN) labelled null")
        pred = self.classifier.predict(table.values)
        out = np.array(["null" if v is None or v == "" else str(v) for v in pred])
        out[bad] = "null"
        return out, notes

    # ------------------------------------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """The readable JSON form."""
        c = self.classifier
        names = self.feature_names()
        acts = {}
        for a, cls in enumerate(c.classes_):
            comb = c.combination_[a]
            acts[str(cls)] = {
                "features": [names[f] for f in comb["features"]],
                "thresholds": {names[f]: {"low": float(c.thresholds_[a, f, 0]), "high": float(c.thresholds_[a, f, 1]),
                                          "unit": UNITS[c.feature_kinds_[f]]} for f in comb["features"]},
                "r_p_percent": comb["r_p"], "r_dev_percent": comb["r_dev"],
                "refinement_s": dict(zip(("l1", "l2", "l3"), (float(v) / c.rate_hz for v in c.refinement_[a]),
                                         strict=True)),
                "priority": float(c.priority_[a]),
            }
        return {"format": FORMAT, "rate_hz": self.rate_hz, "trained_on": self.trained_on,
                "priority_metric": c.priority_metric_, "training_scores": c.training_scores_,
                "features": {"cutoff_hz": self.cutoff_hz, "dev_window_s": self.dev_window_s,
                             "nodes": [{"node": nf.node, "kinds": list(nf.kinds), "axis": nf.axis,
                                        "offset_m_s2": list(nf.offset), "gain": list(nf.gain)} for nf in self.nodes],
                             "columns": names},
                "activities": acts}

    def save(self, path: str | PathLike[str]) -> None:
        """Write the JSON (atomically)."""
        write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "model") -> ActivityModel:
        """Rebuild a model from :meth:`to_dict`'s form."""
        if d.get("format") != FORMAT:
            raise FileFormatError(where, f"not an activity model (format {d.get('format')!r}, expected {FORMAT!r})",
                                  field="format")
        try:
            fz = d["features"]
            nodes = [NodeFeatures(n["node"], tuple(n["kinds"]), n["axis"], tuple(n["offset_m_s2"]), tuple(n["gain"]))
                     for n in fz["nodes"]]
            names = [nm for nf in nodes for nm in nf.names()]
            kinds = [k for nf in nodes for k in nf.kinds]
            acts = d["activities"]
            rate = float(d["rate_hz"])
            clf = ThresholdClassifier(rate_hz=rate, feature_kinds=kinds, null_label="")
            clf.classes_ = np.array(sorted(acts))
            clf.n_features_in_ = len(names)
            clf.feature_kinds_ = kinds
            A, F = len(acts), len(names)
            clf.thresholds_ = np.full((A, F, 2), np.nan)
            clf.refinement_ = np.zeros((A, 3), dtype=np.int64)
            clf.priority_ = np.zeros(A)
            clf.combination_ = []
            for a, name in enumerate(clf.classes_):
                spec = acts[name]
                feats = [names.index(f) for f in spec["features"]]
                for f in spec["features"]:
                    t = spec["thresholds"][f]
                    clf.thresholds_[a, names.index(f)] = (t["low"], t["high"])
                clf.refinement_[a] = [round(spec["refinement_s"][k] * rate) for k in ("l1", "l2", "l3")]
                clf.priority_[a] = spec["priority"]
                clf.combination_.append({"features": feats, "r_p": spec["r_p_percent"], "r_dev": spec["r_dev_percent"],
                                         "mean_f1": float("nan")})
            clf.priority_metric_ = d["priority_metric"]
            clf.training_scores_ = dict(d.get("training_scores", {}))
        except (KeyError, TypeError, ValueError) as e:
            raise FileFormatError(where, f"incomplete activity model: {e}", field=str(e)) from None
        return cls(nodes, clf, d.get("trained_on"), float(fz["cutoff_hz"]), float(fz["dev_window_s"]))

    @classmethod
    def load(cls, path: str | PathLike[str]) -> ActivityModel:
        """Read a model written by :meth:`save`."""
        from pathlib import Path

        p = Path(path)
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except OSError as e:
            raise FileFormatError(p, f"cannot read: {e.strerror}") from None
        except json.JSONDecodeError as e:
            raise FileFormatError(p, f"not JSON: {e.msg}", line=e.lineno) from None
        return cls.from_dict(d, str(p))


def train_model(recordings: Sequence[Any], nodes: Sequence[str] | None = None, *, dataset: str = "",
                params: Mapping[str, Any] | None = None) -> ActivityModel:
    """Train an :class:`ActivityModel` on labelled recordings (``subject``, ``rate_hz``, ``acc``, ``labels``).

    Features follow the thesis's rule per node (:func:`~inertia.activity.features.thesis_kinds`); main axes come
    from the recordings' ``"stand"`` samples (:func:`~inertia.activity.features.main_axis`); the separations are
    the subjects when there are at least 3 of them (see :meth:`ThresholdClassifier.fit`).
    """
    from inertia.activity.features import FeatureTable, main_axis, thesis_kinds

    recs = list(recordings)
    if not recs:
        raise ValidationError("no recordings to train on")
    rates = {float(r.rate_hz) for r in recs}
    if len(rates) != 1:
        raise ValidationError(f"recordings at different rates {sorted(rates)} Hz: resample them to one rate first")
    names = list(nodes or recs[0].acc)
    nf = []
    for n in names:
        stand = np.concatenate([r.acc[n][r.labels == "stand"] for r in recs])
        nf.append(NodeFeatures(n, thesis_kinds(n), main_axis(stand) if stand.size else "x"))
    table = FeatureTable.concat([feature_table(r.acc, r.rate_hz, nf, labels=r.labels, subject=r.subject)
                                 for r in recs])
    clf = ThresholdClassifier(rate_hz=rates.pop(), feature_kinds=table.kinds, null_label="", **dict(params or {}))
    clf.fit(table.values, table.labels, groups=table.subject)
    return ActivityModel(nf, clf, {"dataset": dataset, "subjects": [r.subject for r in recs]})


def test_model(model: ActivityModel, recordings: Sequence[Any]) -> Any:
    """The :class:`~inertia.activity.metrics.ClassificationReport` of ``model`` on labelled recordings."""
    from inertia.activity.metrics import classification_report

    true, pred, subj = [], [], []
    for r in recordings:
        p, _ = model.classify(r.acc, r.rate_hz)
        n = min(p.size, r.labels.size)
        true.append(r.labels[:n])
        pred.append(p[:n])
        subj.append(np.full(n, r.subject))
    return classification_report(np.concatenate(true), np.concatenate(pred), np.concatenate(subj))


test_model.__test__ = False  # type: ignore[attr-defined]  # not a pytest test
