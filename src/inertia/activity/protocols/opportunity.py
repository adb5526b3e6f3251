"""OPPORTUNITY protocols (thesis ch. 3.3; issue 16): the locomotion track, the thesis's nodes and configurations.

The ``.dat`` files (users bring them: only the metadata is in the data home) are read through
:mod:`inertia.datasets` (``opportunity/meta/column_names.txt`` names the 250 columns). Each run's stream has
irregular time stamps (whole milliseconds, 30 Hz nominal), so it is **resampled first** onto a regular 30 Hz grid
from its first sample (:meth:`~inertia.core.stream.SensorStream.resample`, linear; a sample next to a lost one
stays NaN; labels take the previous sample's code). Classes are the ``Locomotion`` track: 1 stand, 2 walk,
4 sit, 5 lie; 0 (no label) is null. Nodes are fig. 3.1's, mapped in :mod:`inertia.activity.opportunity_nodes`
(``n1`` the thigh, ...); configurations 1-31 of fig. 3.7 with the thesis's features per node.

Protocols
    ``"runs"`` (default): per subject, train on its ``Drill`` and ``ADL1``-``ADL3`` runs and test on ``ADL4``
    and ``ADL5``, the split of the OPPORTUNITY challenge (Chavarriaga et al. 2013, the thesis's ref. [8]); the
    thesis reports F1w per subject averaged over its 4 subjects and does not state its split beyond that. The
    classifier's ``S = 3`` separations are whole training runs; the best configuration is chosen inside the
    training runs (leave one run out) and the test runs are scored once with it.
    ``"loso"``: leave one subject out, each subject's runs joined (a NaN sample between runs restarts the
    filters), the configuration chosen by an inner leave-one-subject-out.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from os import PathLike

import numpy as np

from inertia.activity.experiment import ExperimentResult, run_experiment
from inertia.activity.opportunity_nodes import NODES, THESIS_NODES, node_kinds, threshold_configurations
from inertia.activity.protocols.data import LabelledRecording, dataset_dir
from inertia.core.errors import DatasetError, ValidationError
from inertia.datasets import list_items, load_item

__all__ = ["LOCOMOTION_CLASSES", "RATE_HZ", "TEST_RUNS", "TRAIN_RUNS", "load_opportunity", "run_opportunity"]

RATE_HZ = 30.0
"""The regular rate every run is resampled to first (Hz): the files' nominal rate."""
LOCOMOTION_CLASSES = {1: "stand", 2: "walk", 4: "sit", 5: "lie"}
"""``Locomotion`` codes of ``label_legend.txt``; 0 (no label) is null."""
TRAIN_RUNS = ("Drill", "ADL1", "ADL2", "ADL3")
TEST_RUNS = ("ADL4", "ADL5")


def _recording(stream, name: str, nodes: Sequence[int]) -> LabelledRecording:
    if "label.locomotion" not in stream.channel_names:
        raise DatasetError(f"{stream.metadata.get('source', name)}: no Locomotion label column")
    st = stream.resample(RATE_HZ)
    acc = {}
    for n in nodes:
        ch = NODES[n].channel
        if ch not in st.channel_names:
            raise DatasetError(f"{stream.metadata.get('source', name)}: node {n} ({NODES[n].body_part}) needs "
                               f"channel {ch}, which the file's columns do not have")
        acc[NODES[n].name] = np.asarray(st.channel(ch).to_si().data, dtype=np.float64)
    codes = np.asarray(st["label.locomotion"]).astype(np.int64)
    labels = np.array([LOCOMOTION_CLASSES.get(int(c), "") for c in codes], dtype="<U8")
    return LabelledRecording(name, RATE_HZ, acc, labels)


def load_opportunity(data_dir: str | PathLike[str] | None = None, subjects: Sequence[str | int] | None = None,
                     runs: Sequence[str] | None = None, nodes: Sequence[int] = THESIS_NODES
                     ) -> dict[tuple[int, str], LabelledRecording]:
    """Every ``S<k>-<run>.dat`` in the folder as a 30 Hz labelled recording, keyed ``(subject, run)``.

    Parameters
    ----------
    data_dir
        The ``opportunity`` folder (``meta/column_names.txt`` and the ``.dat`` files anywhere below it); default
        the data home's.
    subjects, runs
        Keep only these subjects (numbers, ``"S1"`` or ``1``) and runs (``"ADL1"``, ``"Drill"``).
    nodes
        Fig. 3.1 node numbers to read (acceleration, m/s^2, sensor frame), named ``n<number>``.

    The recording's ``subject`` is ``"<k>-<run>"`` (one group per run).
    """
    root = dataset_dir("opportunity", data_dir)
    try:
        want = None if subjects is None else {int(str(s).upper().lstrip("S")) for s in subjects}
    except ValueError as e:
        raise ValidationError(f"subjects must be numbers (S1 = 1): {e}") from None
    for n in nodes:
        node_kinds(n)
    items = [it for it in list_items("opportunity", root) if "subject" in it.facts]
    if not items:
        raise DatasetError(f"no S<k>-ADL<j>.dat / S<k>-Drill.dat files under {root}; the data home holds only the "
                           "metadata: copy the original .dat files there (e.g. into dataset/)")
    out: dict[tuple[int, str], LabelledRecording] = {}
    for it in sorted(items, key=lambda it: (it.facts["subject"], it.facts["run"])):
        s, r = int(it.facts["subject"]), str(it.facts["run"])
        if (want is not None and s not in want) or (runs is not None and r not in runs):
            continue
        out[(s, r)] = _recording(load_item(it), f"{s}-{r}", nodes)
    if want is not None and want - {s for s, _ in out}:
        raise DatasetError(f"OPPORTUNITY subject(s) {sorted(want - {s for s, _ in out})} not in {root}")
    if not out:
        raise DatasetError(f"no OPPORTUNITY runs under {root} match subjects={subjects} runs={runs}")
    return out


def _join(recs: Sequence[LabelledRecording], name: str) -> LabelledRecording:
    """Runs one after the other, one NaN sample between them (the filters restart, no window spans two runs)."""
    acc = {}
    for n in recs[0].acc:
        parts = []
        for r in recs:
            parts += [r.acc[n], np.full((1, 3), np.nan)]
        acc[n] = np.concatenate(parts[:-1])
    labels = np.concatenate([np.concatenate([r.labels, np.array([""], dtype="<U8")]) for r in recs])[:-1]
    return LabelledRecording(name, recs[0].rate_hz, acc, labels)


def run_opportunity(protocol: str = "runs", data_dir: str | PathLike[str] | None = None,
                    subjects: Sequence[str | int] | None = None, *, threshold_params: dict | None = None,
                    algorithms: Sequence[str] | None = None, configurations: Sequence[int] | None = None,
                    progress: Callable[[int, int], None] | None = None) -> ExperimentResult:
    """Run ``protocol`` (``"runs"`` | ``"loso"``) on configurations 1-31 (or the numbers given), 4 classes.

    Configuration names in the result are the thesis's numbers (``"22"``); nodes are ``n<number>``.
    """
    if protocol not in ("runs", "loso"):
        raise ValidationError(f"OPPORTUNITY protocols are 'runs' and 'loso', got {protocol!r}")
    cfg_all = threshold_configurations()
    numbers = list(configurations or cfg_all)
    bad = [k for k in numbers if k not in cfg_all]
    if bad:
        raise ValidationError(f"configurations must be among 1-31 (the accelerometer ones), got {bad}")
    configs = {str(k): cfg_all[k].node_names for k in numbers}
    used = sorted({n for k in numbers for n in cfg_all[k].nodes})
    kinds = {NODES[n].name: node_kinds(n) for n in used}
    recs = load_opportunity(data_dir, subjects, nodes=used)
    by_subject: dict[int, dict[str, LabelledRecording]] = {}
    for (s, r), rec in recs.items():
        by_subject.setdefault(s, {})[r] = rec
    kw = {} if algorithms is None else {"algorithms": tuple(algorithms)}
    common = {"nodes": [NODES[n].name for n in used], "configs": configs, "kinds": kinds}
    if protocol == "runs":
        folds = []
        for s, runs in sorted(by_subject.items()):
            train = [runs[r] for r in TRAIN_RUNS if r in runs]
            test = [runs[r] for r in TEST_RUNS if r in runs]
            if not train or not test:
                raise DatasetError(f"subject S{s}: the runs protocol needs training runs ({', '.join(TRAIN_RUNS)}) "
                                   f"and test runs ({', '.join(TEST_RUNS)}); present: {', '.join(sorted(runs))}")
            folds.append((str(s), train, test))
        res = run_experiment([], protocol="runs", folds=folds, threshold_params=threshold_params,
                             progress=progress, **common, **kw)
        split = f"train {'+'.join(TRAIN_RUNS)}, test {'+'.join(TEST_RUNS)} per subject"
    else:
        joined = [_join([runs[r] for r in sorted(runs)], str(s)) for s, runs in sorted(by_subject.items())]
        if len(joined) < 2:
            raise ValidationError("leave-one-subject-out needs at least 2 OPPORTUNITY subjects")
        res = run_experiment(joined, protocol="loso", threshold_params=threshold_params, progress=progress,
                             **common, **kw)
        split = "leave one subject out (each subject's runs joined)"
    res.notes.insert(0, f"OPPORTUNITY subjects {', '.join(f'S{s}' for s in sorted(by_subject))}; runs resampled "
                        f"from irregular ~30 Hz to a regular {RATE_HZ:g} Hz (linear) first; Locomotion track: "
                        f"stand, walk, sit, lie, 0 null; {split}; configurations {', '.join(map(str, numbers))} "
                        "of fig. 3.7 (inertia.activity.opportunity_nodes)")
    return res
