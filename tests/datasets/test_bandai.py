"""The Bandai-Namco naming in ``inertia.datasets.bandai``: file names, label JSON + cfg lists, and the motion with
its labels (the body model reads no dataset's names)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from inertia.core.errors import InertiaWarning
from inertia.datasets.bandai import bandai_labels, parse_bandai_name, read_bandai_motion
from inertia.datasets.layout import list_items
from inertia.io._quirks import Quirks
from tests.io.test_bvh import THREE_CH

BVH = THREE_CH.replace(" nan ", " 0 ")


@pytest.mark.parametrize(("stem", "labels"), [
    ("dataset-2_raise-up-both-hands_youthful_012", {"dataset": "dataset-2", "content": "raise-up-both-hands",
                                                    "task": "raise-up-both-hands", "style": "youthful", "take": 12}),
    ("dataset-1_walk_normal_001", {"dataset": "dataset-1", "content": "walk", "task": "walk", "style": "normal",
                                   "take": 1}),
    ("walk01", {}),
    ("dataset-1_walk_normal", {}),
    ("dataset-1_walk_normal_x01", {}),
])
def test_parse_bandai_name(stem, labels):
    assert parse_bandai_name(stem) == labels


def _part(tmp_path: Path) -> Path:
    root = tmp_path / "bandai-namco-motion" / "Bandai-Namco-Research-Motiondataset-1"
    (root / "data").mkdir(parents=True)
    (root / "cfg").mkdir()
    (root / "cfg" / "content_label.txt").write_text("dataset-1_walk\ndataset-1_walk-back\n")
    (root / "cfg" / "style_label.txt").write_text("dataset-1_normal\ndataset-1_not-confident\n")
    return root


def test_labels_from_json_cfg_and_name(tmp_path):
    p = _part(tmp_path) / "data" / "dataset-1_walk-back_not-confident_003.bvh"
    p.write_text(BVH)
    p.with_suffix(".json").write_text(json.dumps({"content": 1, "style": 1}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = read_bandai_motion(p)
    assert m.labels == {"dataset": "dataset-1", "content": "walk-back", "task": "walk-back",
                        "style": "not-confident", "take": 3, "content_id": 1, "style_id": 1}
    assert m.n_frames == 3 and m.rate == 30.0


@pytest.mark.parametrize(("json_text", "words", "content"), [
    (json.dumps({"content": 0, "style": 1}), "content id 0 is 'walk' in cfg/content_label.txt but the file name "
                                             "says 'walk-back'; kept the JSON's", "walk"),
    ("{not json", "label file dataset-1_walk-back_not-confident_003.json unreadable", "walk-back"),
    ("[1, 2]", "is not a JSON object", "walk-back"),
])
def test_a_label_file_quirk_is_warned_and_noted(tmp_path, json_text, words, content):
    p = _part(tmp_path) / "data" / "dataset-1_walk-back_not-confident_003.bvh"
    p.write_text(BVH)
    p.with_suffix(".json").write_text(json_text)
    with pytest.warns(InertiaWarning, match=words):
        m = read_bandai_motion(p)
    assert m.labels["content"] == content
    assert any(words in q for q in m.metadata["quirks"])  # with the body model's own quirks
    assert any("Frame Time" in q for q in m.metadata["quirks"])


def test_labels_without_cfg_keep_the_ids(tmp_path):
    p = tmp_path / "dataset-1_bow_old_002.bvh"
    p.write_text(BVH)
    p.with_suffix(".json").write_text(json.dumps({"content": 5, "style": 2, "extra": "x"}))
    q = Quirks(p)
    assert bandai_labels(p, q) == {"dataset": "dataset-1", "content": "bow", "task": "bow", "style": "old",
                                   "take": 2, "content_id": 5, "style_id": 2, "extra": "x"}
    assert len(q) == 0


def test_the_layout_lists_items_with_the_same_parser(tmp_path):
    root = _part(tmp_path)
    for stem in ("dataset-1_walk_normal_001", "dataset-1_walk-back_not-confident_012", "odd-name"):
        (root / "data" / f"{stem}.bvh").write_text(BVH)
    facts = {it.key: it.facts for it in list_items("bandai-namco-motion", root.parent)}
    assert facts == {"1/dataset-1_walk-back_not-confident_012": {"part": 1, "content": "walk-back",
                                                                 "style": "not-confident", "take": 12},
                     "1/dataset-1_walk_normal_001": {"part": 1, "content": "walk", "style": "normal", "take": 1},
                     "1/odd-name": {"part": 1}}
