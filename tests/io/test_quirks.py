"""One collector for what readers tolerate (``io._quirks.Quirks``) and one ``drop_repeated_times``; no reader warns
or appends a quirk by hand."""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import numpy as np
import pytest

import inertia.io
from inertia.core.errors import FileFormatError, InertiaWarning
from inertia.io._checks import note_missing
from inertia.io._quirks import Quirks, drop_repeated_times


def test_a_note_warns_once_naming_the_file_and_is_recorded(tmp_path):
    q = Quirks(tmp_path / "walk.csv", notes=["from the column file"])
    with pytest.warns(InertiaWarning) as rec:
        q.note("first")
        q.note("second")
        q.note("first")  # the same again: neither warned nor recorded twice
    assert [str(w.message) for w in rec] == ["walk.csv: first", "walk.csv: second"]
    assert q.as_metadata() == ["from the column file", "first", "second"] and len(q) == 3
    meta = q.as_metadata()
    meta.append("x")
    assert list(q) == ["from the column file", "first", "second"]  # a copy


def test_recorded_without_a_warning_and_extend(tmp_path):
    q = Quirks(None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q.note("a documented fallback", warn=False)
        q.extend(["warned elsewhere", "a documented fallback"])
    assert q.as_metadata() == ["a documented fallback", "warned elsewhere"]


def test_note_missing_goes_through_the_collector(tmp_path):
    q = Quirks(tmp_path / "x.xdf")
    words = r"^x.xdf: NaN \(missing\) samples kept in 2 channel\(s\): a.acc 3, c.gyr 1$"
    with pytest.warns(InertiaWarning, match=words):
        note_missing(q, {"a.acc": 3, "b.mag": 0, "c.gyr": 1})
    note_missing(q, {"a.acc": 0})  # nothing missing: nothing noted
    assert len(q) == 1


@pytest.mark.parametrize(("time", "dropped", "where"), [
    ([0.0, 0.1, 0.1, 0.2], [2], r"line\(s\) 5"),
    ([0.0, 0.1, 0.2, 0.2], [3], r"line\(s\) 6"),
    ([0.0, 0.0, 0.0, 0.1, 0.1], [1, 2, 4], r"line\(s\) 4, 5, 7"),
])
def test_repeated_time_stamps_are_dropped_and_noted_with_lines(tmp_path, time, dropped, where):
    q = Quirks(tmp_path / "t.csv")
    with pytest.warns(InertiaWarning, match=f"t.csv: {len(dropped)} repeated time stamp\\(s\\); kept the first row and "
                                            f"dropped the later one at {where}$"):
        dup = drop_repeated_times(q, time, first_line=3, what="row")
    assert dup.tolist() == dropped and len(q) == 1
    kept = np.delete(np.asarray(time), dup)
    assert np.all(np.diff(kept) > 0)


def test_repeated_time_stamps_by_sample_with_context_and_identical_rows(tmp_path):
    q = Quirks(tmp_path / "r.xdf")
    rows = np.array([[1.0], [1.0], [2.0], [5.0], [np.nan], [np.nan]])
    words = (r"stream imu: 3 repeated time stamp\(s\); kept the first sample and dropped the later one at "
             r"sample\(s\) 1, 3, 5 \(2 identical to the sample before\)")
    with pytest.warns(InertiaWarning, match=words):
        dup = drop_repeated_times(q, [0, 0, 1, 1, 2, 2], context="stream imu: ", rows=rows)
    assert dup.tolist() == [1, 3, 5]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert drop_repeated_times(q, [0.0, 1.0, 2.0]).size == 0 and drop_repeated_times(q, []).size == 0


@pytest.mark.parametrize(("time", "kw", "words", "line"), [
    ([0.0, 0.2, 0.1], {"first_line": 3}, "time goes back from 0.2 s to 0.1 s at row 2", 5),
    ([0.0, np.nan, 0.1], {"first_line": 3}, "time must be a finite number, got nan at row 1", 4),
    ([0.0, np.inf], {}, "time must be a finite number, got inf at row 1", None),
    ([0.0, 0.1, 0.1], {"first_line": 3, "refuse": True}, "time stamp 0.1 s repeats the previous row's", 5),
    ([1.0, 0.5], {"hint": "; try X"}, r"time goes back .* in time order\); try X", None),
])
def test_time_that_cannot_be_kept_is_refused_with_its_place(tmp_path, time, kw, words, line):
    q = Quirks(tmp_path / "t.csv")
    with pytest.raises(FileFormatError, match=words) as ei:
        drop_repeated_times(q, time, what="row", field="Time", **kw)
    assert ei.value.line == line and ei.value.field == "Time" and len(q) == 0


def _calls(tree: ast.AST) -> list[str]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            base = node.func.value
            name = base.id if isinstance(base, ast.Name) else getattr(base, "attr", "")
            out.append(f"{name}.{node.func.attr}")
    return out


@pytest.mark.parametrize("module", sorted(p.name for p in Path(inertia.io.__file__).parent.glob("*.py")
                                          if p.name not in ("_quirks.py", "__init__.py")))
def test_no_reader_warns_or_notes_by_hand(module):
    """Every warning and quirk of a reader goes through Quirks (a warning without its note, or a note without its
    warning, is what the copies got wrong)."""
    tree = ast.parse((Path(inertia.io.__file__).parent / module).read_text())
    calls = _calls(tree)
    assert "warnings.warn" not in calls
    assert "quirks.append" not in calls and "quirks.extend" not in calls


@pytest.mark.parametrize("values", [[0.0, 2.0, 1.0], [0.0, 1.0, 1.0], [5.0, 4.5]])
def test_time_errors_print_plain_numbers(values):
    """A numpy scalar's repr (``np.float64(2.0)``) never reaches a message (it did in three time checks)."""
    from inertia.io._text import check_increasing

    with pytest.raises(FileFormatError) as ei:
        check_increasing("f.csv", np.asarray(values), first_line=2, field="t")
    assert "np." not in str(ei.value) and repr(values[-1]) in str(ei.value)
    with pytest.raises(FileFormatError) as ei:
        drop_repeated_times(Quirks("f.csv"), values, refuse=True)
    assert "np." not in str(ei.value) and repr(values[-1]) in str(ei.value)
