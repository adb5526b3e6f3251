"""Every public result class round-trips exactly through JSON (found by walking the package, not listed by hand)."""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import pkgutil
import typing
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import inertia
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin, dumps, to_jsonable
from inertia.orientation import registry as orientation_registry

# public dataclasses that are not results, with the reason (anything else must inherit ResultMixin)
NOT_RESULTS = {
    "inertia.reconstruct.approx.ApproxPrepared": "a search's prepared state (a FAISS index and float32 arrays), "
                                                 "rebuilt by prepare(), not a result",
    "inertia.evaluation.folds.FoldRule": "a protocol's configuration (a splitter and its options), not a result",
    "inertia.evaluation.protocol.Protocol": "a protocol: which items, folds, metric and grid (holds callables)",
    "inertia.core.channels.Channel": "part of a SensorStream; persisted by the stream formats (npz, Parquet)",
    "inertia.core.parts.StreamParts": "a stream taken apart between the stream files/converters and SensorStream",
    "inertia.body.motion.Motion": "an array container with its own exact npz format (Motion.save/load)",
    "inertia.io.bvh.BvhData": "a parsed file; its persistence is the BVH format (inertia.body writes it)",
    "inertia.core.npz.ChannelSpec": "an npz header record (owned by the persistence module)",
    "inertia.core.npz.StreamHeader": "an npz header record (owned by the persistence module)",
    "inertia.core.npzsafe.Member": "an archive member's layout, checked before reading",
    "inertia.datasets.registry.LayoutRule": "static dataset registry configuration, declared in code",
    "inertia.datasets.registry.Source": "static dataset registry configuration, declared in code",
    "inertia.datasets.registry.Variant": "static dataset registry configuration, declared in code",
    "inertia.datasets.registry.DatasetSpec": "static dataset registry configuration, declared in code",
    "inertia.orientation._params.Param": "a parameter's declaration (holds no result)",
    "inertia.orientation.registry.OrientationMethod": "a registry entry holding functions",
    "inertia.batch._inputs.InputSet": "a batch run's work list, rebuilt from the inputs each run",
    "inertia.batch._task.Task": "one unit of a batch run's work (its record is FileOutcome)",
    "inertia.batch.pipelines.OrientationPipeline": "a configured pipeline; the run records its fingerprint",
    "inertia.activity.features.FeatureTable": "per-sample features rebuilt from the recordings (large arrays)",
    "inertia.activity.features.NodeFeatures": "a node's feature configuration; persisted inside ActivityModel's JSON",
    "inertia.activity.protocols.data.LabelledRecording": "a dataset's recording as loaded, rebuilt from the files",
    "inertia.activity.streaming.ClassifiedRecording": "a classification's parts (track, non-wear, notes); persisted "
                                                      "as its labels CSV and summary JSON",
    "inertia.activity.streaming.CohortOutput": "one recording's batch output: writes its labels CSV and summary JSON",
    "inertia.activity.streaming.ClassifyPipeline": "a configured pipeline; the batch run records its fingerprint",
    "inertia.reconstruct.database.ShapeDatabase": "an array container (~100 MB) with its own versioned npz format "
                                                  "(ShapeDatabase.save/load)",
}
# owned by the evaluation slice, which adopts ResultMixin when the benchmark moves to inertia.evaluation
NOT_YET: set[str] = set()


def _qual(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _public_classes() -> dict[str, type]:
    """Public classes of inertia's public modules (re-exports included), by defining module and name."""
    found: dict[str, type] = {}
    for info in pkgutil.walk_packages(inertia.__path__, "inertia."):
        # the CLI holds no results (and importing its modules out of order hits the cli/main circle)
        if any(part.startswith("_") for part in info.name.split(".")) or info.name.startswith("inertia.cli"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if name.startswith("_") or not isinstance(obj, type) or not obj.__module__.startswith("inertia"):
                continue
            found[_qual(obj)] = obj
    return found


def _params_classes() -> dict[str, type]:
    """Every orientation method's Params dataclass (made at run time, so found through the registry)."""
    return {f"{m.name}.Params": m.params_type for m in orientation_registry.REGISTRY.values()}


def _result_classes() -> dict[str, type]:
    out = {q: c for q, c in _public_classes().items() if dataclasses.is_dataclass(c)
           and (issubclass(c, ResultMixin) or hasattr(c, "to_json")) and q not in NOT_YET}
    out.update(_params_classes())
    return out


# ---------------------------------------------------------------------------------------------------------------
# instances: built from the type hints (NaN, inf, empty shapes where a field takes them); a class whose
# constructor checks more than the hints say has a factory here
F = np.array([[0.5, np.nan, -1.25], [np.inf, 2.0, 3.0]])
Q = np.array([[1.0, 0.0, 0.0, 0.0], [np.nan, np.nan, np.nan, np.nan], [0.0, 0.6, 0.8, 0.0]])


def _factories() -> dict[str, Any]:
    from inertia.batch.results import FileOutcome
    from inertia.body.kinematics import PoseShape
    from inertia.body.skeleton import Skeleton
    from inertia.core.windows import Windows
    from inertia.datasets.manifest import ManifestCheck
    from inertia.datasets.verify import DatasetReport, UserFileCheck
    from inertia.io.c3d import MarkerSet
    from inertia.io.opportunity import OpportunityColumn
    from inertia.io.tabular import ChannelSpec
    from inertia.io.ujiindoorloc import FingerprintTable
    from inertia.sensors.magnetometer import Dipole, EarthField
    from inertia.sensors.noise import ChannelNoise

    i = np.array([3, 1], dtype=np.int64)
    outcome = FileOutcome("a.csv", "out/a.npz", "failed", 0.5, None, {"type": "FileFormatError", "message": "x"},
                          ["w"], "w1")
    report = DatasetReport("broad", "/d/broad", True, False, None, ManifestCheck("mismatch", 2, 2, 10, True, [],
                           ["x"], ["y"]), {"trials": 39}, None, ["v1"], {"n": {"a": [1, None]}},
                           [UserFileCheck("u.csv", "ok", 12, 12)], ["p"], ["n"], 1.5)
    return {
        "inertia.batch.results.FileOutcome": lambda: outcome,
        "inertia.batch.results.BatchProgress": lambda c: c(4, 2, 1, 0, 1, outcome),
        "inertia.batch.results.BatchResult": lambda c: c([outcome], "processes", 2, None, {"name": "f", "params":
                                                         {"k": 1.5}}, "out", "in", "out/m.json", ["z.txt"], 3.25),
        "inertia.body.kinematics.PoseShape": lambda: PoseShape(1, np.array([0.1, np.nan, 0.3]), F, i),
        "inertia.body.skeleton.Skeleton": lambda: Skeleton(("hips", "thigh"), (-1, 0),
                                                           np.array([[0.0, 0.0, 0.0], [0.1, 0.0, -0.4]])),
        "inertia.core.windows.Windows": lambda: Windows({"acc": np.zeros((2, 4, 3))}, np.array([0.0, 0.5]),
                                                        np.array([1.0, 1.5]), np.array([0, 25], dtype=np.int64),
                                                        np.array(["walk", ""]), np.array([1.0, np.nan]),
                                                        np.array([True, False]), 50.0, 50, 25),
        "inertia.datasets.verify.DatasetReport": lambda: report,
        "inertia.datasets.verify.VerifyReport": lambda c: c("/d", True, [report], ["broad"]),
        "inertia.datasets.layout.Item": lambda c: c("broad", "t01", (Path("/d/a.csv"), Path("b.csv")),
                                                    {"subject": 3, "rate": 286.0}),
        "inertia.io.c3d.MarkerSet": lambda: MarkerSet(np.array([0.0, 0.01]), 100.0, ("m1", "m2"),
                                                      np.array([[[0.0, 1.0, 2.0], [np.nan] * 3]] * 2),
                                                      {"unit": "m"}),
        "inertia.io.opportunity.OpportunityColumns": lambda c: c(
            (OpportunityColumn(1, "acc x", "sensor", 3, "milli g", "x", "acc", "x", "acc", "sensor", "m/s^2",
                               0.0098),), "cols.txt", ("q",)),
        "inertia.io.tabular.ColumnMapping": lambda c: c({"imu.acc": ChannelSpec(("ax", "ay", "az"), "g", "acc")},
                                                        time_column="t", time_unit="ms",
                                                        delimiter=";", skip_rows=2, metadata={"device": "x"}),
        "inertia.io.ujiindoorloc.FingerprintTable": lambda: FingerprintTable(
            np.array([[-70.0, np.nan]]), np.array([1.5]), np.array([2.5]), *[np.array([k], dtype=np.int64)
                                                                             for k in range(7)], ("WAP1", "WAP2")),
        "inertia.orientation.alignment.AlignedReference": lambda c: c(Q, [1.0, 0.0, 0.0, 0.0], 0.5,
                                                                      [1.0, 0.0, 0.0, 0.0], 0.0, None, 100, 0.01),
        "inertia.orientation.methods._result.BatchResult": lambda c: c(Q, F[:, :3].copy(), None,
                                                                       np.array([True, False]), None, None),
        "inertia.orientation.methods.vqf.VQFState": lambda c: c({"lastAccLp": np.array([0.0, np.nan, 9.81]),
                                                                 "restDetected": False, "k": 3}),
        "inertia.orientation.metrics.OrientationErrors": lambda c: c(1.5, np.nan, 0.25, 90, 100, 3, [(80, 85)]),
        "inertia.orientation.optical.ComparisonReport": lambda c: c(np.arange(2.0), F[0], F[1], F[0], 1.0, np.nan,
                                                                    0.5, {"yaw": 0.9, "roll": np.nan}, 2),
        "inertia.orientation.optical.BestFit": lambda c: c(Q[:2], F, np.array([0.001, np.nan]),
                                                           np.array([4, 0], dtype=np.int64)),
        "inertia.sensors.magnetometer.MagneticEnvironment": lambda c: c(EarthField(60.0, 2.0),
                                                                        (Dipole((0.0, 1.0, 0.0), (0.1, 0.0, 0.0)),),
                                                                        (0.1, 0.0, 0.0), None),
        "inertia.sensors.noise.ImuNoise": lambda c: c("x", ChannelNoise(0.01, (0.1, 0.0, -0.1)), ChannelNoise(),
                                                      ChannelNoise(bandwidth=20.0), ChannelNoise(), 1e-4, "test"),
        "inertia.reconstruct.features.Features": lambda c: c(("pelvis", "ankle_left"), np.stack([Q[[0, 2]]] * 2, 1),
                                                             np.array([[0.5], [np.nan]]), None),
        "inertia.sensors.synthesize.VirtualSignals": lambda c: c(np.arange(2.0), np.arange(2.0), Q[:2], F, None,
                                                                 F, None, np.array([1.0, np.nan])),
    }


def _value(hint: Any, name: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, __import__("types").UnionType):
        return _value(next(a for a in args if a is not type(None)), name)
    if hint is float:
        return 0.375
    if hint is int:
        return 3
    if hint is str:
        return "x"
    if hint is bool:
        return True
    if hint is np.ndarray or origin is np.ndarray:
        return F.copy()
    if origin is tuple:
        return tuple(_value(a, name) for a in args) if Ellipsis not in args else (_value(args[0], name),)
    if origin is list:
        return [_value(args[0], name)] if args else []
    if origin in (dict, typing.get_origin(typing.Mapping[str, Any])) or hint is dict:
        if len(args) == 2 and args[1] not in (Any, float, object):
            return {"k": _value(args[1], name)}
        return {"k": 1.5, "nan": np.nan}
    if dataclasses.is_dataclass(hint):
        return _example(f"{hint.__module__}.{hint.__qualname__}", hint)
    raise LookupError(f"no generated value for {name}: {hint}")


def _example(qual: str, cls: type) -> Any:
    f = _factories().get(qual)
    if f is not None:
        return f(cls) if f.__code__.co_argcount else f()
    hints = typing.get_type_hints(cls)
    kwargs = {fl.name: _value(hints[fl.name], fl.name) for fl in dataclasses.fields(cls)
              if fl.init and fl.default is dataclasses.MISSING and fl.default_factory is dataclasses.MISSING}
    return cls(**kwargs)


def _same(a: Any, b: Any, where: str = "") -> None:
    """Exact equality: same types, arrays of the same dtype, shape and values (NaN equal to NaN)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a.dtype}{a.shape} != {b.dtype}{b.shape}"
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    elif dataclasses.is_dataclass(a):
        for fl in dataclasses.fields(a):
            _same(getattr(a, fl.name), getattr(b, fl.name), f"{where}.{fl.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{k}]")
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def test_every_public_dataclass_is_a_result_or_says_why_not():
    loose = [q for q, c in _public_classes().items() if dataclasses.is_dataclass(c)
             and not issubclass(c, ResultMixin) and q not in NOT_RESULTS and q not in NOT_YET]
    assert loose == [], f"public dataclasses without ResultMixin (inherit it, or add to NOT_RESULTS why not): {loose}"
    adopted = [q for q in NOT_YET if issubclass(_public_classes()[q], ResultMixin)]
    assert adopted == [], f"{adopted} adopted ResultMixin: remove them from NOT_YET"


def test_the_walk_finds_the_known_results():
    found = _result_classes()
    assert len(found) >= 45
    for q in ("inertia.orientation.calibration.AxisFit", "inertia.orientation.optical.TimeAlignment",
              "inertia.orientation.optical.ComparisonReport", "inertia.orientation.alignment.AlignedReference",
              "vqf.Params", "madgwick.Params"):
        assert q in found


@pytest.mark.parametrize("qual", sorted(_result_classes()))
def test_result_round_trips_exactly_through_json(qual, tmp_path):
    cls = _result_classes()[qual]
    obj = _example(qual, cls)
    for m in ("to_dict", "from_dict", "to_json", "from_json"):
        assert callable(getattr(cls, m, None)), f"{qual} has no {m}"
    text = obj.to_json()
    back = cls.from_json(text)
    _same(obj, back, qual)
    _same(obj, cls.from_dict(json.loads(json.dumps(obj.to_dict()))), qual)
    assert back.to_json() == text
    path = tmp_path / "r.json"
    obj.to_json(path)
    _same(obj, cls.from_json(path), qual)


def test_nan_inf_and_dtypes_survive_and_strict_export_nulls_them():
    from inertia.orientation.optical import BestFit

    bf = BestFit(Q[:2], F, np.array([np.nan, np.inf]), np.array([4, 0], dtype=np.int32))
    back = BestFit.from_json(bf.to_json())
    assert back.markers_used.dtype == np.int32 and np.isinf(back.residual[1]) and np.isnan(back.residual[0])
    assert json.loads(dumps({"a": [np.nan, 1.0], "b": np.float32(np.inf)}, strict=True)) == {"a": [None, 1.0],
                                                                                           "b": None}
    assert to_jsonable({"p": Path("/x"), "n": np.int16(3), "t": (1, 2)}) == {"p": "/x", "n": 3, "t": [1, 2]}


@pytest.mark.parametrize("bad", [{"obj": object()}, {"c": np.complex128(1j)}, {"a": np.array([None])}])
def test_values_json_cannot_hold_are_refused_by_name(bad):
    key = next(iter(bad))
    with pytest.raises(ValidationError, match=rf"value\[{key!r}\].*no JSON form"):
        to_jsonable(bad)


@pytest.mark.parametrize(("text", "match"), [("{", "not valid JSON"), ("[1]", "expected a JSON object"),
                                             ('{"lag_s": 1}', "missing field 'lag_samples'"),
                                             ('{"lag_s": 1, "zzz": 2}', "unknown field")])
def test_bad_result_json_names_the_problem(text, match):
    from inertia.orientation.optical import TimeAlignment

    with pytest.raises(ValidationError, match=match):
        TimeAlignment.from_json(text)
