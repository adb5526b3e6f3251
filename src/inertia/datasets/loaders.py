"""Loaders: iterate over a dataset's items and read each with the project's reader for its format.

Every ``iter_*`` function yields what the reader of :mod:`inertia.io` returns (a
:class:`~inertia.core.stream.SensorStream`; a ``FingerprintTable`` for UJIIndoorLoc; an
:class:`inertia.body.motion.Motion` for Bandai-Namco), one per item, in the sorted order of
:func:`items`. Readers are imported inside the functions, so listing works without them and a missing reader
only fails the dataset that needs it. Units, frames and channel layout are the readers' (SI, see
docs/conventions.md); these loaders add nothing but the item's place in the dataset.

Filters: ``iter_dataset(name, **facts)`` keeps the items whose ``facts`` match, e.g.
``iter_dataset("dsads", activity=[9, 10], subject=1)``.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterator
from functools import lru_cache
from os import PathLike
from pathlib import Path
from typing import Any

from inertia.core.errors import DatasetError
from inertia.datasets.home import dataset_path
from inertia.datasets.layout import Item, list_items

__all__ = [
    "items",
    "iter_bandai",
    "iter_broad",
    "iter_dataset",
    "iter_dsads",
    "iter_hapt",
    "iter_opportunity",
    "iter_qmt_fullbody",
    "iter_repoimu",
    "iter_ujiindoorloc",
    "load_item",
]

Home = str | PathLike[str] | None


def items(name: str, home: Home = None, **facts: Any) -> list[Item]:
    """The items of dataset ``name`` in the data home (sorted), optionally filtered by their facts.

    A fact filter is a value or a collection of accepted values (``subject=1``, ``activity=[9, 10]``).
    Raises :class:`DatasetError` when the dataset is absent (saying how to get it).
    """
    root = dataset_path(name, home)
    out = list_items(name, root)
    for key, want in facts.items():
        if want is None:
            continue
        accepted = set(want) if isinstance(want, Collection) and not isinstance(want, str) else {want}
        out = [it for it in out if it.facts.get(key) in accepted]
    return out


# ---------------------------------------------------------------------------------------------------- per dataset
def _load_bandai(item: Item) -> Any:
    from inertia.datasets.bandai import read_bandai_motion

    motion = read_bandai_motion(item.path)
    for k in ("part", "content", "style", "take"):  # the item's place, never overriding what the files say
        if k in item.facts:
            motion.labels.setdefault(k, item.facts[k])
    motion.labels.setdefault("dataset", "bandai-namco-motion")
    return motion


def _load_broad(item: Item) -> Any:
    from inertia.io.broad import read_broad_trial

    return read_broad_trial(item.path)


def _load_dsads(item: Item) -> Any:
    from inertia.io.dsads import read_dsads_segment

    return read_dsads_segment(item.path)


@lru_cache(maxsize=4)
def _hapt_labels(path: str, mtime_ns: int) -> tuple[Any, ...]:
    from inertia.io.hapt import read_hapt_labels

    return tuple(read_hapt_labels(Path(path)))


_EXP_ATTRS = ("experiment", "exp", "experiment_id", "exp_id")


def _labels_of(labels: tuple[Any, ...], experiment: int) -> list[Any]:
    """The label rows of one experiment (HaptLabel's experiment attribute, whatever the reader calls it)."""
    if not labels:
        return []
    attr = next((a for a in _EXP_ATTRS if hasattr(labels[0], a)), None)
    if attr is None:  # unknown row type: give the reader all rows, it knows its own type
        return list(labels)
    return [lab for lab in labels if int(getattr(lab, attr)) == experiment]


def _load_hapt(item: Item) -> Any:
    from inertia.io.hapt import read_hapt_recording

    labels = None
    if item.facts.get("labels"):
        lp = Path(item.facts["labels"])
        labels = _labels_of(_hapt_labels(str(lp), lp.stat().st_mtime_ns), int(item.facts["experiment"]))
    gyro = item.paths[1] if len(item.paths) > 1 else None
    return read_hapt_recording(item.path, gyro, labels=labels)


def _load_repoimu(item: Item) -> Any:
    from inertia.io.repoimu import read_repoimu

    return read_repoimu(item.path)


def _load_uji(item: Item) -> Any:
    from inertia.io.ujiindoorloc import read_ujiindoorloc

    return read_ujiindoorloc(item.path)


def _load_qmt(item: Item) -> Any:
    if item.facts["kind"] == "full_body":
        from inertia.io.qmt import read_qmt_fullbody

        return read_qmt_fullbody(item.path)
    from inertia.io.movella_dot import read_movella_dot_csv

    return read_movella_dot_csv(item.path)


@lru_cache(maxsize=2)
def _opp_columns(path: str, mtime_ns: int) -> Any:
    from inertia.io.opportunity import read_opportunity_column_names

    return read_opportunity_column_names(Path(path))


def _load_opportunity(item: Item) -> Any:
    from inertia.io.opportunity import read_opportunity_dat

    cols = item.facts.get("column_names")
    if not cols:
        raise DatasetError(f"{item.path}: opportunity/meta/column_names.txt is missing; it names the 250 columns. "
                           "Fix: lay out the shared copy (unpack.sh) or `inertia datasets fetch opportunity`.")
    cp = Path(cols)
    return read_opportunity_dat(item.path, column_names=_opp_columns(str(cp), cp.stat().st_mtime_ns))


LOADERS: dict[str, Callable[[Item], Any]] = {
    "bandai-namco-motion": _load_bandai,
    "broad": _load_broad,
    "dsads": _load_dsads,
    "hapt": _load_hapt,
    "repoimu": _load_repoimu,
    "ujiindoorloc": _load_uji,
    "qmt-fullbody": _load_qmt,
    "opportunity": _load_opportunity,
}


def load_item(item: Item) -> Any:
    """Read one item with its dataset's reader."""
    return LOADERS[item.dataset](item)


def iter_dataset(name: str, home: Home = None, **facts: Any) -> Iterator[Any]:
    """Yield every item of dataset ``name`` (filtered by ``facts``) read with its reader."""
    for it in items(name, home, **facts):
        yield load_item(it)


def iter_bandai(home: Home = None, part: int | Collection[int] | None = None, **facts: Any) -> Iterator[Any]:
    """Bandai-Namco motions as :class:`inertia.body.motion.Motion` (:func:`inertia.datasets.bandai.read_bandai_motion`;
    30 fps, m, Z up).

    ``motion.labels``: ``dataset``, ``content``, ``task``, ``style``, ``take`` (the file name), ``content_id``,
    ``style_id`` and their names (the label JSON and ``cfg/*_label.txt``), and ``part`` (the folder).
    """
    return iter_dataset("bandai-namco-motion", home, part=part, **facts)


def iter_broad(home: Home = None, **facts: Any) -> Iterator[Any]:
    """BROAD trials (``read_broad_trial``: 285.7 Hz, imu.gyr/acc/mag, opt.quat ENU, opt.pos, trial.movement)."""
    return iter_dataset("broad", home, **facts)


def iter_dsads(home: Home = None, activity: Any = None, subject: Any = None, **facts: Any) -> Iterator[Any]:
    """DSADS 5 s segments (``read_dsads_segment``: 25 Hz, 5 units x acc m/s^2, gyr rad/s, mag a.u.)."""
    return iter_dataset("dsads", home, activity=activity, subject=subject, **facts)


def iter_hapt(home: Home = None, user: Any = None, experiment: Any = None, **facts: Any) -> Iterator[Any]:
    """HAPT experiments (``read_hapt_recording``: 50 Hz phone.acc m/s^2, phone.gyr rad/s, activity intervals
    from the experiment's rows of ``RawData/labels.txt``)."""
    return iter_dataset("hapt", home, user=user, experiment=experiment, **facts)


def iter_repoimu(home: Home = None, rig: str | None = None, **facts: Any) -> Iterator[Any]:
    """RepoIMU files (``read_repoimu``); ``rig`` is ``"tstick"`` (100 Hz) or ``"pendulum"`` (irregular)."""
    return iter_dataset("repoimu", home, rig=rig, **facts)


def iter_ujiindoorloc(home: Home = None, split: str | None = None) -> Iterator[Any]:
    """UJIIndoorLoc tables (``read_ujiindoorloc`` -> FingerprintTable), ``split`` training / validation."""
    return iter_dataset("ujiindoorloc", home, split=split)


def iter_qmt_fullbody(home: Home = None, kind: str | None = None, **facts: Any) -> Iterator[Any]:
    """qmt full-body example (``read_qmt_fullbody``, 100 Hz, 16 segments) and the Movella DOT CSVs
    (``read_movella_dot_csv``, 60 Hz); ``kind`` is ``"full_body"`` or ``"dot"``."""
    return iter_dataset("qmt-fullbody", home, kind=kind, **facts)


def iter_opportunity(home: Home = None, **facts: Any) -> Iterator[Any]:
    """OPPORTUNITY ``.dat`` recordings a user placed in ``opportunity/`` (``read_opportunity_dat`` with
    ``meta/column_names.txt``; 30 Hz). The shared copy is metadata only, so this yields nothing there."""
    return iter_dataset("opportunity", home, **facts)
