"""Loaders with fake readers (the real ones are written in parallel): which reader gets which files, filters,
HAPT labels per experiment, Bandai labels; plus the item listing of the real data home (no reader needed)."""

from __future__ import annotations

import json
import sys
import types
from dataclasses import dataclass, field

import pytest

from inertia.core.errors import DatasetError
from inertia.datasets import loaders
from inertia.datasets.layout import bvh_frame_count, count_lines
from tests.conftest import dataset_dir


def fake_module(monkeypatch, name, **functions):
    mod = types.ModuleType(name)
    for k, v in functions.items():
        setattr(mod, k, v)
    monkeypatch.setitem(sys.modules, name, mod)
    return mod


def touch(path, text="x\n"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_dsads_iterates_every_segment_in_order_with_filters(tmp_path, monkeypatch):
    for a in (1, 9):
        for p in (1, 2):
            for s in (1, 2, 3):
                touch(tmp_path / "dsads" / "data" / f"a{a:02d}" / f"p{p}" / f"s{s:02d}.txt")
    touch(tmp_path / "dsads" / "data" / "a01" / "p1" / "notes.txt")  # not a segment
    calls = []
    fake_module(monkeypatch, "inertia.io.dsads", read_dsads_segment=lambda path: calls.append(path) or path.name)
    out = list(loaders.iter_dsads(tmp_path))
    assert len(out) == 12 and len(calls) == 12
    assert [c.relative_to(tmp_path / "dsads" / "data").as_posix() for c in calls][:3] == [
        "a01/p1/s01.txt", "a01/p1/s02.txt", "a01/p1/s03.txt"]
    calls.clear()
    assert len(list(loaders.iter_dsads(tmp_path, activity=9, subject=[2]))) == 3
    assert all("a09/p2" in c.as_posix() for c in calls)
    its = loaders.items("dsads", tmp_path, segment=2)
    assert [it.key for it in its] == ["a01/p1/s02", "a01/p2/s02", "a09/p1/s02", "a09/p2/s02"]
    assert its[0].facts == {"activity": 1, "subject": 1, "segment": 2}


def test_absent_dataset_raises_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match="inertia datasets fetch dsads"):
        list(loaders.iter_dsads(tmp_path))


def test_missing_reader_fails_only_when_loading(tmp_path, monkeypatch):
    touch(tmp_path / "dsads" / "data" / "a01" / "p1" / "s01.txt")
    monkeypatch.setitem(sys.modules, "inertia.io.dsads", None)  # as if the module did not exist
    assert len(loaders.items("dsads", tmp_path)) == 1
    with pytest.raises(ImportError):
        next(loaders.iter_dsads(tmp_path))


@dataclass
class FakeHaptLabel:
    experiment: int
    user: int
    activity: int
    start: int
    stop: int


def test_hapt_gets_acc_gyro_and_its_own_labels(tmp_path, monkeypatch):
    raw = tmp_path / "hapt" / "RawData"
    for exp, user in ((1, 1), (2, 1), (3, 2)):
        touch(raw / f"acc_exp{exp:02d}_user{user:02d}.txt")
        touch(raw / f"gyro_exp{exp:02d}_user{user:02d}.txt")
    touch(raw / "labels.txt", "1 1 5 250 1232\n1 1 7 1233 1392\n2 1 4 10 20\n3 2 1 5 9\n")
    read_labels_calls = []

    def read_hapt_labels(path):
        read_labels_calls.append(path)
        return [FakeHaptLabel(*map(int, line.split())) for line in path.read_text().splitlines()]

    def read_hapt_recording(acc, gyro=None, labels=None):
        return {"acc": acc.name, "gyro": gyro.name, "labels": labels}

    fake_module(monkeypatch, "inertia.io.hapt", read_hapt_labels=read_hapt_labels,
                read_hapt_recording=read_hapt_recording)
    out = list(loaders.iter_hapt(tmp_path))
    assert [o["acc"] for o in out] == ["acc_exp01_user01.txt", "acc_exp02_user01.txt", "acc_exp03_user02.txt"]
    assert out[0]["gyro"] == "gyro_exp01_user01.txt"
    assert [(lab.experiment, lab.activity) for lab in out[0]["labels"]] == [(1, 5), (1, 7)]
    assert [lab.activity for lab in out[2]["labels"]] == [1]
    assert len(read_labels_calls) == 1  # labels.txt read once for all experiments
    assert [o["acc"] for o in loaders.iter_hapt(tmp_path, user=1, experiment=2)] == ["acc_exp02_user01.txt"]


def test_bandai_uses_motion_from_bvh_and_adds_labels(tmp_path, monkeypatch):
    data = tmp_path / "bandai-namco-motion" / "Bandai-Namco-Research-Motiondataset-2" / "data"
    touch(data / "dataset-2_walk-turn-left_not-confident_003.bvh",
          "HIERARCHY\nMOTION\nFrames:\t7\nFrame Time: 0.0333\n")
    touch(data / "dataset-2_walk-turn-left_not-confident_003.json", json.dumps({"content": 1, "style": 6}))
    part1 = tmp_path / "bandai-namco-motion" / "Bandai-Namco-Research-Motiondataset-1"
    touch(part1 / "data" / "dataset-1_bow_old_001.bvh")

    @dataclass
    class FakeMotion:
        source: str
        labels: dict = field(default_factory=dict)

        metadata: dict = field(default_factory=dict)

        @classmethod
        def from_bvh(cls, path, *, scale, labels):  # labels: what the dataset's names say (datasets.bandai)
            return cls(str(path), {**labels, "style": "from-body-model"})

    fake_module(monkeypatch, "inertia.body.motion", Motion=FakeMotion)
    monkeypatch.setitem(sys.modules, "inertia.body", types.ModuleType("inertia.body"))
    motions = list(loaders.iter_bandai(tmp_path))
    assert [m.source.rsplit("/", 1)[1] for m in motions] == ["dataset-1_bow_old_001.bvh",
                                                              "dataset-2_walk-turn-left_not-confident_003.bvh"]
    m = motions[1]
    assert m.labels["content"] == "walk-turn-left" and m.labels["take"] == 3 and m.labels["part"] == 2
    assert m.labels["style"] == "from-body-model"  # what the reader gave is never overridden by the item's facts
    assert m.labels["content_id"] == 1 and m.labels["style_id"] == 6
    assert len(list(loaders.iter_bandai(tmp_path, part=1))) == 1
    assert bvh_frame_count(data / "dataset-2_walk-turn-left_not-confident_003.bvh") == 7


def test_other_loaders_call_their_readers(tmp_path, monkeypatch):
    touch(tmp_path / "broad" / "data_mat" / "24_disturbed_tapping_A.mat")
    touch(tmp_path / "broad" / "data_mat" / "01_undisturbed_slow_rotation_A.mat")
    touch(tmp_path / "broad" / "data_mat" / "trials.json", "{}")
    touch(tmp_path / "repoimu" / "TStick" / "TStick_Test02_Trial1.csv")
    touch(tmp_path / "repoimu" / "Pendulum" / "Pendulum_Test02a_Trial1_Segment_3.csv")
    touch(tmp_path / "ujiindoorloc" / "trainingData.csv", "h\n1\n2\n")
    touch(tmp_path / "ujiindoorloc" / "validationData.csv", "h\n1")
    touch(tmp_path / "qmt-fullbody" / "full_body_example_data.mat")
    touch(tmp_path / "qmt-fullbody" / "imt-dot" / "head_chest" / "head.csv")
    fake_module(monkeypatch, "inertia.io.broad", read_broad_trial=lambda p: ("broad", p.name))
    fake_module(monkeypatch, "inertia.io.repoimu", read_repoimu=lambda p: ("repoimu", p.name))
    fake_module(monkeypatch, "inertia.io.ujiindoorloc", read_ujiindoorloc=lambda p: ("uji", p.name))
    fake_module(monkeypatch, "inertia.io.qmt", read_qmt_fullbody=lambda p: ("qmt", p.name))
    fake_module(monkeypatch, "inertia.io.movella_dot", read_movella_dot_csv=lambda p: ("dot", p.name))
    assert list(loaders.iter_broad(tmp_path)) == [("broad", "01_undisturbed_slow_rotation_A.mat"),
                                                   ("broad", "24_disturbed_tapping_A.mat")]
    assert list(loaders.iter_broad(tmp_path, group="disturbed")) == [("broad", "24_disturbed_tapping_A.mat")]
    assert list(loaders.iter_repoimu(tmp_path, rig="pendulum")) == [
        ("repoimu", "Pendulum_Test02a_Trial1_Segment_3.csv")]
    assert loaders.items("repoimu", tmp_path, rig="pendulum")[0].facts == {
        "rig": "pendulum", "test": "02a", "trial": 1, "static": False, "segment": 3}
    assert list(loaders.iter_ujiindoorloc(tmp_path)) == [("uji", "trainingData.csv"), ("uji", "validationData.csv")]
    assert list(loaders.iter_qmt_fullbody(tmp_path)) == [("qmt", "full_body_example_data.mat"), ("dot", "head.csv")]
    assert list(loaders.iter_qmt_fullbody(tmp_path, kind="dot")) == [("dot", "head.csv")]
    assert count_lines(tmp_path / "ujiindoorloc" / "validationData.csv") == 2


def test_opportunity_reads_column_names_once(tmp_path, monkeypatch):
    touch(tmp_path / "opportunity" / "meta" / "column_names.txt", "Column: 1 MILLISEC\n")
    touch(tmp_path / "opportunity" / "dataset" / "S1-ADL1.dat")
    touch(tmp_path / "opportunity" / "S2-Drill.dat")
    col_calls = []
    fake_module(monkeypatch, "inertia.io.opportunity",
                read_opportunity_column_names=lambda p: col_calls.append(p) or ["MILLISEC"],
                read_opportunity_dat=lambda p, column_names=None: (p.name, column_names))
    loaders._opp_columns.cache_clear()
    out = list(loaders.iter_opportunity(tmp_path))
    assert out == [("S2-Drill.dat", ["MILLISEC"]), ("S1-ADL1.dat", ["MILLISEC"])]
    assert len(col_calls) == 1
    assert loaders.items("opportunity", tmp_path, subject=1)[0].facts["run"] == "ADL1"
    (tmp_path / "opportunity" / "meta" / "column_names.txt").unlink()
    with pytest.raises(DatasetError, match="column_names.txt is missing"):
        list(loaders.iter_opportunity(tmp_path))


REAL_ITEMS = {"bandai-namco-motion": 524, "broad": 17, "dsads": 1680, "hapt": 41, "repoimu": 95,
              "ujiindoorloc": 2, "qmt-fullbody": 11, "opportunity": 0}


@pytest.mark.realdata
@pytest.mark.parametrize("name", list(REAL_ITEMS))
def test_real_data_home_items(name):
    root = dataset_dir(name)
    its = loaders.items(name, root.parent)
    assert len(its) == REAL_ITEMS[name]
    assert all(p.is_file() for it in its for p in it.paths)
    assert len({it.key for it in its}) == len(its)
