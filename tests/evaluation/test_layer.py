"""Fold rules, the protocol (through inertia.datasets), result tables and the benchmark's two-fold choice."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from inertia.core.errors import ValidationError
from inertia.evaluation import FoldRule, Protocol, ResultTable, alternating_within_groups
from inertia.evaluation.orientation import TrialScore, _crossval, folds

SRC = Path(__file__).parents[2] / "src" / "inertia"


def test_leave_one_subject_out_holds_out_each_subject_once():
    facts = [{"subject": s} for s in (1, 1, 2, 3, 3)]
    cv, groups = FoldRule("leave_one_subject_out").splitter(list("abcde"), facts)
    tests = [sorted(te.tolist()) for _, te in cv.split(np.zeros((5, 1)), groups=groups)]
    assert tests == [[0, 1], [2], [3, 4]]


def test_leave_one_group_out_and_within_subject():
    facts = [{"subject": 1, "day": d} for d in ("x", "y", "x", "y")]
    cv, groups = FoldRule("leave_one_group_out", by="day").splitter(list("abcd"), facts)
    assert [te.tolist() for _, te in cv.split(np.zeros((4, 1)), groups=groups)] == [[0, 2], [1, 3]]
    facts = [{"subject": s} for s in (1, 1, 2, 2, 2)]
    cv, groups = FoldRule("within_subject", n_splits=2).splitter(list("abcde"), facts)
    assert groups is None
    assert [te.tolist() for _, te in cv.split(np.zeros((5, 1)))] == [[0, 2, 4], [1, 3]]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"kind": "k_fold"}, "not one of"),
    ({"kind": "predefined"}, "assignment"),
    ({"kind": "within_subject", "n_splits": 1}, "n_splits >= 2"),
])
def test_fold_rule_refusals_say_what_to_give(kwargs, message):
    with pytest.raises(ValidationError, match=message):
        FoldRule(**kwargs)


def test_one_subject_is_refused_for_leave_one_out():
    with pytest.raises(ValidationError, match="at least 2 values of 'subject'"):
        FoldRule().splitter(["a", "b"], [{"subject": 1}, {"subject": 1}])


def test_alternating_folds_match_broad_rule():
    groups = {"01_u": "undisturbed", "02_u": "undisturbed", "03_u": "undisturbed", "20_d": "disturbed",
              "21_d": "disturbed", "99_x": "other"}
    assert alternating_within_groups(groups) == {"01_u": 0, "02_u": 1, "03_u": 0, "20_d": 0, "21_d": 1, "99_x": 0}
    assert folds(groups) == (["01_u", "03_u", "20_d", "99_x"], ["02_u", "21_d"])


def _ts(v: float) -> TrialScore:
    return TrialScore(v, v, v, {}, 1, 0)


def test_benchmark_choice_is_made_on_the_other_fold():
    # point 1 is best on A, point 2 on B: tuning on the test fold would score 0.5 everywhere
    grid = {1: {"a1": _ts(0.5), "a2": _ts(0.5), "b1": _ts(3.0), "b2": _ts(3.0)},
            2: {"a1": _ts(2.0), "a2": _ts(2.0), "b1": _ts(0.5), "b2": _ts(0.5)}}
    out, chosen = _crossval(grid, ["a1", "a2"], ["b1", "b2"], "total_rmse_deg")
    assert {t: s.total_rmse_deg for t, s in out.items()} == {"b1": 3.0, "b2": 3.0, "a1": 2.0, "a2": 2.0}
    assert chosen == {"tuned_on_A": {"params": 1, "applied_to": ["b1", "b2"]},
                      "tuned_on_B": {"params": 2, "applied_to": ["a1", "a2"]}}
    assert _crossval(grid, ["a1"], [], "total_rmse_deg") == ({}, {"skipped": "needs trials in both folds"})


def test_protocol_lists_items_through_datasets(tmp_path):
    d = tmp_path / "broad" / "data_mat"
    d.mkdir(parents=True)
    for n in ("01_undisturbed_a", "02_undisturbed_b", "20_disturbed_c"):
        (d / f"{n}.mat").write_bytes(b"")
    proto = Protocol("broad", facts={"group": "undisturbed"}, folds=FoldRule("leave_one_group_out", by="trial"),
                     metric="total_rmse_deg", grid={"beta": [0.1]})
    chosen = proto.items(tmp_path)
    assert [it.key for it in chosen] == ["01_undisturbed_a", "02_undisturbed_b"]
    ds = proto.dataset_of(chosen)
    assert ds.index["item"].tolist() == ["01_undisturbed_a", "02_undisturbed_b"]
    _cv, groups = proto.splitter(chosen)
    assert groups.tolist() == ["1", "2"]


def test_result_table_round_trip_markdown_pandas_and_figure():
    t = ResultTable(["method", "rmse", "n"], [["vqf", 2.6981, 17], ["tilt", None, 3], ["x", float("nan"), 1]],
                    title="BROAD", units={"rmse": "deg"})
    back = ResultTable.from_json(t.to_json())
    assert back.rows[0] == ["vqf", 2.6981, 17] and math.isnan(back.rows[2][1]) and back.units == {"rmse": "deg"}
    md = t.to_markdown()
    assert "| method | rmse (deg) | n |" in md and "| vqf | 2.70 | 17 |" in md and "| tilt | – | 3 |" in md
    assert t.to_pandas().loc["vqf", "rmse"] == pytest.approx(2.6981)
    fig = t.plot("rmse")
    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel() == "rmse (deg)"
    with pytest.raises(ValidationError, match="no column 'total'"):
        t.plot("total")
    with pytest.raises(ValidationError, match="do not have 3 cells"):
        ResultTable(["a", "b", "c"], [[1, 2]])
    with pytest.raises(ValidationError, match="columns"):  # a field missing: named
        ResultTable.from_json(json.dumps({"rows": []}))


def test_orientation_loads_no_dataset_and_reads_no_file():
    bad = []
    for f in (SRC / "orientation").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            bad += [f"{f.name}: {m}" for m in mods if m.startswith(("inertia.datasets", "inertia.evaluation"))]
    assert bad == []
    assert not (SRC / "orientation" / "benchmark.py").exists()
    text = (SRC / "evaluation" / "orientation.py").read_text(encoding="utf-8")
    assert ".glob(" not in text and "rglob" not in text and "inertia.io.broad" not in text
