"""Labelled continuous recordings of DSADS and HAPT, with the class mapping of issue 15.

DSADS (25 Hz, 5 units): a01 sit, a02 stand, a03 and a04 lie, a09, a10 and a11 walk. Each subject's 60 segments
of an activity are joined in segment order into one stream (each read with ``t0`` so the joined times and
labels stay right), and a subject's activity streams are joined in activity-code order (a01, a02, a03, a04, a09,
a10, a11). HAPT (50 Hz, one waist phone): walk = walking, walking upstairs, walking downstairs; sit; stand;
lie = laying; the six postural transitions and unlabelled samples are null (``""``). Users are the subjects; one
user's experiments are joined in experiment order.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import DatasetError, ValidationError
from inertia.datasets import dataset_path, list_items, load_item

__all__ = ["DSADS_CLASSES", "DSADS_NODES", "HAPT_CLASSES", "LabelledRecording", "dataset_dir", "load_dsads",
           "load_hapt", "subjects_in"]

DSADS_CLASSES = {1: "sit", 2: "stand", 3: "lie", 4: "lie", 9: "walk", 10: "walk", 11: "walk"}
DSADS_NODES = ("torso", "right_arm", "left_arm", "right_leg", "left_leg")
HAPT_CLASSES = {"WALKING": "walk", "WALKING_UPSTAIRS": "walk", "WALKING_DOWNSTAIRS": "walk", "SITTING": "sit",
                "STANDING": "stand", "LAYING": "lie"}


@dataclass
class LabelledRecording:
    """One subject's continuous acceleration per node (m/s^2, sensor frame) and per-sample labels (``""`` null)."""

    subject: str
    rate_hz: float
    acc: dict[str, NDArray[np.float64]]
    labels: NDArray[np.str_]
    extra: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.labels.shape[0])


def dataset_dir(name: str, data_dir: str | PathLike[str] | None = None) -> Path:
    """``data_dir`` (a dataset's own folder) or the data home's folder of ``name``."""
    if data_dir is None:
        return dataset_path(name)
    p = Path(data_dir)
    if not p.is_dir():
        raise DatasetError(f"{name} folder {p} does not exist (give the dataset's own folder, "
                           f"e.g. $INERTIA_DATA/{name})")
    return p


def subjects_in(name: str, data_dir: str | PathLike[str] | None = None) -> list[str]:
    """The subjects (DSADS ``p*`` numbers, HAPT users) present in the folder, as strings, sorted numerically."""
    key = "subject" if name == "dsads" else "user"
    its = list_items(name, dataset_dir(name, data_dir))
    return [str(s) for s in sorted({int(it.facts[key]) for it in its if key in it.facts})]


def _want(subjects: Iterable[str | int] | None) -> set[int] | None:
    if subjects is None:
        return None
    try:
        return {int(str(s).lstrip("p")) for s in subjects}
    except ValueError as e:
        raise ValidationError(f"subjects must be numbers (DSADS p1 = 1, HAPT user numbers): {e}") from None


def load_dsads(data_dir: str | PathLike[str] | None = None, subjects: Sequence[str | int] | None = None,
               *, extra: bool = False) -> list[LabelledRecording]:
    """One recording per DSADS subject (the 7 activities of the class mapping), in subject order.

    ``extra`` also keeps gyroscope (rad/s) and magnetometer (a.u.) as ``extra["<node>.gyr"/".mag"]``.
    """
    from inertia.io.dsads import RATE, read_dsads_segment

    root = dataset_dir("dsads", data_dir)
    want = _want(subjects)
    by_subject: dict[int, list] = {}
    for it in list_items("dsads", root):
        a, p = it.facts.get("activity"), it.facts.get("subject")
        if a in DSADS_CLASSES and (want is None or p in want):
            by_subject.setdefault(int(p), []).append(it)
    if want is not None and want - set(by_subject):
        raise DatasetError(f"DSADS subject(s) {sorted(want - set(by_subject))} not in {root}; "
                           f"present: {sorted(by_subject)}")
    out = []
    for p in sorted(by_subject):
        its = sorted(by_subject[p], key=lambda it: (it.facts["activity"], it.facts["segment"]))
        chans: dict[str, list[np.ndarray]] = {}
        labels: list[np.ndarray] = []
        t0 = 0.0
        for it in its:
            st = read_dsads_segment(it.path, t0=t0)
            t0 += st.n / RATE
            for name in st.channel_names:
                chans.setdefault(name, []).append(st[name])
            labels.append(np.full(st.n, DSADS_CLASSES[it.facts["activity"]]))
        acc = {n: np.concatenate(chans[f"{n}.acc"]) for n in DSADS_NODES}
        ext = {k: np.concatenate(v) for k, v in chans.items() if extra and not k.endswith(".acc")}
        out.append(LabelledRecording(str(p), RATE, acc, np.concatenate(labels).astype("<U8"), ext))
    return out


def load_hapt(data_dir: str | PathLike[str] | None = None, subjects: Sequence[str | int] | None = None
              ) -> list[LabelledRecording]:
    """One recording per HAPT user (node ``phone``), experiments joined in order; transitions null."""
    root = dataset_dir("hapt", data_dir)
    want = _want(subjects)
    by_user: dict[int, list] = {}
    for it in list_items("hapt", root):
        u = it.facts.get("user")
        if u is not None and (want is None or u in want):
            by_user.setdefault(int(u), []).append(it)
    if want is not None and want - set(by_user):
        raise DatasetError(f"HAPT user(s) {sorted(want - set(by_user))} not in {root}; present: {sorted(by_user)}")
    out = []
    for u in sorted(by_user):
        accs, labs = [], []
        for it in sorted(by_user[u], key=lambda it: it.facts["experiment"]):
            st = load_item(it)
            lab = st.labels_at(track="activity")
            accs.append(st["phone.acc"])
            labs.append(np.array([HAPT_CLASSES.get(str(v), "") for v in lab], dtype="<U8"))
        out.append(LabelledRecording(str(u), 50.0, {"phone": np.concatenate(accs)}, np.concatenate(labs)))
    return out
