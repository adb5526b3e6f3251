"""Cross-subject and within-subject experiments of thesis ch. 3.3.2 on labelled recordings (any dataset).

For every node configuration (a non-empty subset of nodes; features by the thesis's rule) and algorithm (the
threshold classifier and the baselines of :mod:`inertia.activity.baselines`), the weighted F1 per test subject.
Main axes are found from the training subjects' standing samples only. The 'best' configuration is chosen inside
the training folds: an inner leave-one-subject-out over the training subjects scores every configuration, the
best mean inner F1w is kept, and the outer test subject is scored once with it (nested). Only the threshold
classifier's choice is nested; the baselines are reported on the same chosen nodes.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from inertia.activity._threshold import ThresholdClassifier
from inertia.activity.baselines import BASELINES, baseline, hold
from inertia.activity.features import FeatureTable, NodeFeatures, feature_table, main_axis, thesis_kinds
from inertia.activity.metrics import f1_weighted
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["ExperimentResult", "configurations", "run_experiment"]


@dataclass
class ExperimentResult(ResultMixin):
    """F1w per (algorithm, configuration, test subject), and the nested choices.

    Attributes
    ----------
    protocol
        ``"loso"`` or ``"within"``.
    configurations
        Configuration name (``"torso+left_leg"``) -> its nodes.
    scores
        ``scores[algorithm][configuration][subject]`` = weighted F1 (null excluded).
    scores_with_null
        The same with null as a class.
    nested
        Per nesting (``"best"``, ``"best_max3"``): ``{subject: {"configuration": ..., "<algorithm>": F1w}}``.
    notes
        What was done, in words (data, axes found, grids).
    """

    protocol: str = "loso"
    configurations: dict[str, list[str]] = field(default_factory=dict)
    scores: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    scores_with_null: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    nested: dict[str, dict[str, dict[str, str | float]]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def mean(self, algorithm: str, configuration: str) -> float:
        """Mean F1w over test subjects (NaN when the pair was not run)."""
        v = list(self.scores[algorithm][configuration].values())
        return float(np.mean(v)) if v else float("nan")

    def best(self, algorithm: str) -> str:
        """The configuration of the best mean F1w (an a-posteriori view: the nested choice is in ``nested``)."""
        run = [c for c in self.scores[algorithm] if self.scores[algorithm][c]]
        return max(run, key=lambda c: self.mean(algorithm, c))


def configurations(nodes: Sequence[str], max_nodes: int | None = None) -> dict[str, list[str]]:
    """Every non-empty subset of ``nodes`` (at most ``max_nodes``), named by its nodes joined with ``+``."""
    out = {}
    for k in range(1, (max_nodes or len(nodes)) + 1):
        for c in itertools.combinations(nodes, k):
            out["+".join(c)] = list(c)
    return out


def _node_features(train: Sequence, nodes: Sequence[str],
                   kinds_of: Mapping[str, tuple[str, ...]] | None = None) -> list[NodeFeatures]:
    out = []
    for n in nodes:
        kinds = kinds_of[n] if kinds_of is not None and n in kinds_of else thesis_kinds(n)
        stand = np.concatenate([r.acc[n][r.labels == "stand"] for r in train])
        axis = main_axis(stand) if stand.size else "x"
        out.append(NodeFeatures(n, kinds, axis))
    return out


def _tables(recs: Sequence, nf: list[NodeFeatures], window_s: float | None) -> list[FeatureTable]:
    return [feature_table(r.acc, r.rate_hz, nf, labels=r.labels, subject=r.subject, baseline_window_s=window_s)
            for r in recs]


def _thr_columns(table: FeatureTable, nodes: Sequence[str]) -> list[int]:
    return [i for i, nm in enumerate(table.names) if nm.split(".")[0] in nodes]


def _fit_thresholds(train: FeatureTable, configs: dict[str, list[str]], params: dict) -> dict[str, ThresholdClassifier]:
    base = ThresholdClassifier(rate_hz=train.rate_hz, feature_kinds=train.kinds, null_label="", **params)
    fitted = base.fit_configurations(train.values, train.labels, [_thr_columns(train, c) for c in configs.values()],
                                     groups=train.subject)
    return dict(zip(configs, fitted, strict=True))


def _predict_thr(model: ThresholdClassifier, t: FeatureTable) -> np.ndarray:
    p = model.predict(t.values)
    return np.array(["" if v is None or v == "" else str(v) for v in p])


def _base_x(t: FeatureTable, nodes: Sequence[str], algo: str) -> np.ndarray:
    key = "har" if algo == "hgb" else "mean"
    return np.column_stack([t.extra[f"{n}.{key}"] for n in nodes])


def run_experiment(recordings: Sequence, *, protocol: str = "loso", nodes: Sequence[str] | None = None,
                   algorithms: Sequence[str] = ("threshold", *BASELINES), window_s: float = 1.0,
                   step_s: float = 0.5, train_step_s: float = 0.5, threshold_params: dict | None = None,
                   nested: bool = True,
                   train_fraction: float = 0.5, progress: Callable[[int, int], None] | None = None,
                   configs: Mapping[str, Sequence[str]] | None = None,
                   kinds: Mapping[str, tuple[str, ...]] | None = None,
                   folds: Sequence[tuple[str, Sequence, Sequence]] | None = None) -> ExperimentResult:
    """Run the configurations x algorithms experiment on labelled recordings (one per subject).

    Parameters
    ----------
    recordings
        :class:`~inertia.activity.protocols.data.LabelledRecording`-like objects (``subject``, ``rate_hz``,
        ``acc`` per node, ``labels``), one per subject.
    protocol
        ``"loso"`` (leave one subject out, nested choice of the best configuration) or ``"within"`` (each
        subject: train on the first ``train_fraction`` of each activity's samples, test on the rest).
    nodes
        The nodes to combine (default: every node of the first recording).
    window_s, step_s, train_step_s
        Baselines' window length, hop of the test windows and of the training windows (s). The gradient
        boosting baseline runs on the configuration of every node only (its cost is 100x the others').
    threshold_params
        Extra parameters of :class:`ThresholdClassifier` (e.g. reduced grids).
    progress
        ``progress(done, total)`` after each outer fold.
    configs
        The node configurations to run, name -> nodes (default: every non-empty subset of ``nodes``).
    kinds
        Features per node (``{"n13": ("dev",)}``); nodes not given follow :func:`thesis_kinds`.
    folds
        Explicit outer folds ``(name, train recordings, test recordings)``, scored under ``name``; ``protocol`` is
        then only the result's label. The nested choice runs over the training recordings (leave one out), and
        the threshold classifier's separations are whole training recordings when there are at least 3.
    """
    say = progress or (lambda _d, _t: None)
    if folds is None and protocol not in ("loso", "within"):
        raise ValidationError(f"protocol must be 'loso' or 'within', got {protocol!r}")
    recs = list(recordings)
    if not recs and folds:
        recs = list(folds[0][1]) + list(folds[0][2])
    if not recs:
        raise ValidationError("no recordings")
    nodes = list(nodes or recs[0].acc)
    if configs is None:
        configs = configurations(nodes)
    else:
        configs = {str(k): list(v) for k, v in configs.items()}
        bad = sorted({n for v in configs.values() for n in v} - set(nodes))
        if bad or not configs or not all(configs.values()):
            raise ValidationError(f"configurations must be non-empty lists of the nodes {nodes}; unknown: {bad}")
    res = ExperimentResult(protocol, configs)
    params = dict(threshold_params or {})
    for a in algorithms:
        res.scores[a] = {c: {} for c in configs}
        res.scores_with_null[a] = {c: {} for c in configs}
    if folds is not None:
        named = [(str(nm), list(tr), list(te)) for nm, tr, te in folds]
        if not named or not all(tr and te for _, tr, te in named):
            raise ValidationError("every fold needs training and test recordings")
    elif protocol == "loso":
        if len(recs) < 2:
            raise ValidationError("leave-one-subject-out needs recordings of at least 2 subjects")
        named = [(test.subject, [r for r in recs if r is not test], [test]) for test in recs]
    else:
        named = [(r.subject, *_within_split(r, train_fraction)) for r in recs]
    say(0, len(named))
    for k, (subj, train, test) in enumerate(named):
        nf = _node_features(train, nodes, kinds)
        res.notes.append(f"fold {subj}: main axes " + ", ".join(f"{f.node} {f.axis}" for f in nf if "p" in f.kinds))
        tr = FeatureTable.concat(_tables(train, nf, window_s))
        te = FeatureTable.concat(_tables(test, nf, window_s))
        preds: dict[str, dict[str, np.ndarray]] = {}
        if "threshold" in algorithms:
            models = _fit_thresholds(tr, configs, params)
            preds["threshold"] = {c: _predict_thr(m, te) for c, m in models.items()}
        hop = max(1, round(step_s * tr.rate_hz))
        tr_hop = max(1, round(train_step_s * tr.rate_hz))
        tr_idx = np.flatnonzero((np.arange(tr.n) % tr_hop == 0) & (tr.labels != ""))
        te_idx = np.arange(0, te.n, hop)
        for algo in algorithms:
            if algo == "threshold":
                continue
            preds[algo] = {}
            for c, cn in configs.items():
                if algo == "hgb" and len(cn) != len(nodes):
                    continue
                xtr = _base_x(tr, cn, algo)[tr_idx]
                fin = np.isfinite(xtr).all(axis=1)  # a lost sample (NaN) at a window's centre: left out
                est = baseline(algo).fit(xtr[fin], tr.labels[tr_idx][fin])
                xte = _base_x(te, cn, algo)[te_idx]
                ok = np.isfinite(xte).all(axis=1)
                p = np.full(te_idx.size, "", dtype=f"<U{max(1, max(map(len, est.classes_)))}")
                if ok.any():
                    p[ok] = est.predict(xte[ok])  # windows centred on a lost sample are null
                preds[algo][c] = hold(p, te_idx, te.n)
        for algo, byc in preds.items():
            for c, p in byc.items():  # hgb: the all-node configuration only
                res.scores[algo][c][subj] = f1_weighted(te.labels, p)
                res.scores_with_null[algo][c][subj] = f1_weighted(te.labels, p, with_null=True)
        if nested and (protocol == "loso" or folds is not None) and "threshold" in algorithms and len(train) >= 2:
            inner = {c: [] for c in configs}
            for itest in train:
                itrain = [r for r in train if r is not itest]
                inf = _node_features(itrain, nodes, kinds)
                itr = FeatureTable.concat(_tables(itrain, inf, None))
                ite = FeatureTable.concat(_tables([itest], inf, None))
                for c, m in _fit_thresholds(itr, configs, params).items():
                    inner[c].append(f1_weighted(ite.labels, _predict_thr(m, ite)))
            for tag, limit in (("best", len(nodes)), ("best_max3", 3)):
                cands = [c for c in configs if len(configs[c]) <= limit]
                if not cands:
                    continue
                best = max(cands, key=lambda c: (np.mean(inner[c]), -len(configs[c])))
                row: dict[str, str | float] = {"configuration": best, "inner_f1_weighted": float(np.mean(inner[best]))}
                for algo in preds:
                    if subj in res.scores[algo][best]:
                        row[algo] = res.scores[algo][best][subj]
                res.nested.setdefault(tag, {})[subj] = row
        say(k + 1, len(named))
    return res


def _within_split(r, fraction: float) -> tuple[list, list]:
    """Train on the first ``fraction`` of every labelled episode, test on the rest (both kept in time order)."""
    lab = r.labels
    change = np.flatnonzero(lab[1:] != lab[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [lab.size]])
    first = np.zeros(lab.size, dtype=bool)
    for b, e in zip(starts, ends, strict=True):
        first[b: b + round((e - b) * fraction)] = True

    def part(mask):
        return type(r)(r.subject, r.rate_hz, {n: a[mask] for n, a in r.acc.items()}, lab[mask])

    return [part(first)], [part(~first)]
