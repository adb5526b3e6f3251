"""Checks run over every algorithm and reader of the library (gaitmap-style mixin tests), and over its source.

Each test iterates a registry (orientation methods, online filters, reader modules, public functions), so a new
entry is checked without writing a new test.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import inertia
from inertia import Channel
from inertia.core import rotations
from inertia.demo import synthetic_thigh_stream
from inertia.io.open import FORMATS

SRC = Path(inertia.__file__).parent


def _library_modules():
    for mi in pkgutil.walk_packages(inertia.__path__, "inertia."):
        if ".cli" in mi.name or mi.name.endswith("__main__"):
            continue
        yield importlib.import_module(mi.name)


def _thigh_with_mag():
    s = synthetic_thigh_stream(duration=6.0)
    field_world = np.array([0.0, 20.0, -40.0])  # uT, ENU: north and down
    mag = rotations.rotate_inverse(s["thigh_left.quat_true"], field_world)
    return s.with_channels({"thigh_left.mag": Channel(mag, "uT", kind="mag")})


ESTIMATORS = [
    ("vqf", {}), ("vqf", {"offline": True}), ("vqf", {"use_mag": False}),
    ("madgwick", {}), ("madgwick", {"use_mag": False}), ("madgwick", {"variant": "fixed"}),
    ("accel_inclination", {}),
]


@pytest.mark.parametrize(("method", "kwargs"), ESTIMATORS, ids=[f"{m}-{k}" for m, k in ESTIMATORS])
def test_every_orientation_method_keeps_the_conventions(method, kwargs):
    from inertia.orientation import estimate_orientation

    s = _thigh_with_mag()
    out = estimate_orientation(s, method, sensor="thigh_left", **kwargs)
    ch = out.channel("thigh_left.quat")
    assert ch.kind == "quat" and ch.components == ("w", "x", "y", "z")
    assert ch.frame in ("ENU", "world")
    np.testing.assert_array_equal(out.time, s.time)
    np.testing.assert_allclose(np.linalg.norm(ch.data, axis=1), 1.0, atol=1e-9)
    # the estimate's inclination follows the truth (all methods see gravity)
    err = rotations.inclination(rotations.multiply(ch.data, rotations.inverse(s["thigh_left.quat_true"])))
    assert np.degrees(np.median(err[s.n // 2:])) < 5.0


@pytest.mark.parametrize("method", ["vqf", "madgwick"])
def test_every_online_filter_restores_its_state_exactly(method):
    from inertia.orientation import make_filter

    s = _thigh_with_mag()
    gyr, acc, mag = s["thigh_left.gyr"], s["thigh_left.acc"], s["thigh_left.mag"]
    f = make_filter(method, rate=s.rate)
    for k in range(200):
        f.update(gyr[k], acc[k], mag[k])
    saved = f.state
    first = [f.update(gyr[k], acc[k], mag[k]) for k in range(200, 300)]
    g = make_filter(method, rate=s.rate)
    g.state = saved
    second = [g.update(gyr[k], acc[k], mag[k]) for k in range(200, 300)]
    np.testing.assert_array_equal(np.array(first), np.array(second))


@pytest.mark.parametrize("module", sorted({m for _, m, _ in FORMATS} | {"bvh", "tabular"}))
def test_every_reader_sniffs_without_raising(module, tmp_path):
    mod = importlib.import_module(f"inertia.io.{module}")
    junk = tmp_path / "junk.bin"
    junk.write_bytes(bytes(range(256)) * 4)
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    for path in (junk, empty, tmp_path / "missing.mat", tmp_path):
        assert mod.can_read(path) in (True, False)
    assert mod.can_read(junk) is False


def test_public_functions_are_typed():
    missing = []
    for mod in _library_modules():
        names = getattr(mod, "__all__", [n for n in dir(mod) if not n.startswith("_")])
        for name in names:
            obj = getattr(mod, name, None)
            funcs = []
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
                funcs.append((name, obj))
            elif inspect.isclass(obj) and obj.__module__ == mod.__name__:
                funcs += [(f"{name}.{n}", f) for n, f in vars(obj).items()
                          if inspect.isfunction(f) and not n.startswith("_")]
            for qn, f in funcs:
                sig = inspect.signature(f)
                untyped = [p.name for p in sig.parameters.values()
                           if p.name not in ("self", "cls") and p.annotation is inspect.Parameter.empty]
                if untyped or sig.return_annotation is inspect.Signature.empty:
                    missing.append(f"{mod.__name__}.{qn}({', '.join(untyped)})")
    assert not missing, "untyped public functions: " + "; ".join(missing)


def test_the_library_never_prints_or_exits():
    offenders = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC)
        if rel.parts[0] == "cli" or rel.name == "__main__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("print", "exit"):
                offenders.append(f"{rel}:{node.lineno} {node.func.id}()")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "sys"
                    and node.func.attr == "exit"):
                offenders.append(f"{rel}:{node.lineno} sys.exit()")
    assert not offenders, offenders


def test_layering_floors():
    """Each package imports only its own floor and those below (docs/architecture.md)."""
    allowed = {
        "core": {"core"},
        "io": {"core", "io"},
        "body": {"core", "io", "body"},
        "sensors": {"core", "sensors"},
        "datasets": {"core", "io", "body", "datasets"},
        "orientation": {"core", "io", "orientation"},
        "interop": {"core", "interop"},
        "batch": {"core", "io", "body", "datasets", "orientation", "batch"},
    }
    bad = []
    for pkg, ok in allowed.items():
        for path in (SRC / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                mods = []
                if isinstance(node, ast.ImportFrom) and node.module:
                    mods = [node.module]
                elif isinstance(node, ast.Import):
                    mods = [a.name for a in node.names]
                for m in mods:
                    parts = m.split(".")
                    if parts[0] == "inertia" and len(parts) > 1 and parts[1] not in ok:
                        bad.append(f"{path.relative_to(SRC)}:{node.lineno} imports {m}")
    assert not bad, bad
