"""Checks run over every algorithm and reader of the library (gaitmap-style mixin tests), and over its source.

Each test iterates a registry (orientation methods, online filters, reader modules, public functions), so a new
entry is checked without writing a new test.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import os
import pkgutil
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import inertia
from inertia import Channel
from inertia.core import rotations
from inertia.demo import synthetic_thigh_stream
from inertia.io.open import FORMATS
from inertia.orientation.registry import REGISTRY

SRC = Path(inertia.__file__).parent
PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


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


def _estimators():
    """Every method of the registry at its defaults and 6D, and each non-default choice of its Params."""
    out = []
    for name, m in REGISTRY.items():
        out += [(name, {}), (name, {"use_mag": False})]
        for p in m.params_type.SPEC.values():
            if p.kind == "bool":
                out.append((name, {"params": {p.name: not p.default}}))
            elif p.kind == "choice":
                out += [(name, {"params": {p.name: c}}) for c in p.choices if c != p.default and c != "ahrs"]
    return out


ESTIMATORS = _estimators()
ONLINE = [name for name, m in REGISTRY.items() if m.make_online is not None]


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


@pytest.mark.parametrize("method", ONLINE)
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


def _contracts() -> list[dict]:
    """The ``[tool.importlinter]`` contracts of pyproject.toml: the floors' source of truth (docs/architecture.md)."""
    return tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]["contracts"]


def _lint_imports(cwd: Path, pythonpath: Path) -> tuple[int, str]:
    """``lint-imports`` on the ``inertia`` found first on ``pythonpath``, with ``cwd/pyproject.toml`` or the repo's."""
    config = cwd / "pyproject.toml" if (cwd / "pyproject.toml").is_file() else PYPROJECT
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename=sys.argv[1], no_cache=True, no_logo=True))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(pythonpath), os.environ.get("PYTHONPATH", "")]),
           "COLUMNS": "1000", "NO_COLOR": "1"}  # one line per contract and import, so the asserts can read them
    out = subprocess.run([sys.executable, "-c", code, str(config)], cwd=cwd, env=env, capture_output=True, text=True,
                         timeout=300)
    return out.returncode, out.stdout + out.stderr


def _verdicts(report: str) -> dict[str, str]:
    """Contract name -> "KEPT" or "BROKEN", read from the report's summary lines."""
    out = {}
    for c in _contracts():
        line = next(ln for ln in report.splitlines()
                    if ln.startswith(c["name"] + " ") and ("KEPT" in ln or "BROKEN" in ln))
        out[c["name"]] = "KEPT" if "KEPT" in line else "BROKEN"
    return out


def test_the_import_contracts_hold():
    """The floors, no circle, orientation loads no file: ``lint-imports`` (also in CI) passes on the package."""
    rc, report = _lint_imports(SRC.parents[1], SRC.parent)
    assert rc == 0, report
    assert set(_verdicts(report).values()) == {"KEPT"}, report


def _synthetic_package(root: Path, files: dict[str, str]) -> None:
    """A package ``inertia`` under ``root`` with every floor the contracts require (empty modules), the modules of
    ``files`` with their source, and the repo's contracts without their ``ignore_imports`` (they name real modules)."""
    floors = next(c for c in _contracts() if c["type"] == "layers")
    required = {tail.strip() for layer in floors["layers"] for tail in re.split(r"[|:]", layer)
                if not tail.strip().startswith("(")}
    pkg = root / "inertia"
    for name in required:
        path = pkg / f"{name}.py" if name == "__main__" else pkg / name / "__init__.py"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    (pkg / "__init__.py").touch()
    for rel, src in files.items():
        (pkg.parent / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg.parent / rel).write_text(src)
    modules = {m for src in files.values() for m in re.findall(r"inertia(?:\.\w+)+", src)}
    modules |= {f.removesuffix(".py").replace("/", ".") for f in files}
    # the contracts name the four applications: they exist in every synthetic package, empty unless a case fills them
    modules |= {f"inertia.{app}.protocols" for app in ("activity", "legagility", "posture", "reconstruct")}
    for module in modules:  # every package on the way (a package unless a module file of that name exists)
        parts = module.split(".")
        for k in range(2, len(parts) + 1):
            d = pkg.parent.joinpath(*parts[:k])
            if d.with_suffix(".py").exists():
                break
            d.mkdir(exist_ok=True)
            (d / "__init__.py").touch()
    lines = ['[tool.importlinter]', 'root_package = "inertia"']
    for c in _contracts():
        lines.append("[[tool.importlinter.contracts]]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in c.items()]
    (root / "pyproject.toml").write_text("\n".join(lines) + "\n")


# (broken contract, files of the synthetic package, the imports the report must name), each class with several
# instances: at module level, inside a function, under TYPE_CHECKING, across floors and inside one package
VIOLATIONS = {
    # an application importing another breaks both the floors and the applications' independence
    "an import runs up a floor": (("floors", "the four applications"), {
        "inertia/core/stream.py": "from inertia.io.broad import read_broad_trial\n",
        "inertia/io/bvh.py": "def read():\n    from inertia.body.motion import Motion\n",
        "inertia/sensors/imu.py":
            "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    import inertia.datasets.home\n",
        "inertia/interop/gaitmap.py": "from inertia.io.open import open_recording\n",
        "inertia/orientation/api.py": "def main():\n    import inertia.cli.main\n",
        "inertia/activity/features.py": "from inertia.posture.angles import trunk\n",
    }, ["inertia.core.stream -> inertia.io.broad", "inertia.io.bvh -> inertia.body.motion",
        "inertia.sensors.imu -> inertia.datasets.home", "inertia.interop.gaitmap -> inertia.io.open",
        "inertia.orientation.api -> inertia.cli.main", "inertia.activity.features -> inertia.posture.angles"]),
    "a circle between modules": (("no circle",), {
        "inertia/core/stream.py": "def save():\n    from inertia.core.npz import save\n",
        "inertia/core/npz.py": "from inertia.core.stream import SensorStream\n",
        "inertia/body/motion.py": "from inertia.body.bvh_motion import read\n",
        "inertia/body/bvh_motion.py":
            "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n    from inertia.body.motion import Motion\n",
    }, ["No cycles are allowed in inertia.core.", "No cycles are allowed in inertia.body."]),
    "an application module other than its protocols loads datasets": (("inside an application",), {
        "inertia/activity/model.py": "from inertia.datasets.loaders import items\n",
        "inertia/reconstruct/runtime.py": "def load():\n    import inertia.datasets.bandai\n",
        "inertia/posture/protocols/uji.py": "from inertia.datasets.loaders import items\n",  # allowed: not named
    }, ["inertia.activity.model -> inertia.datasets.loaders",
        "inertia.reconstruct.runtime -> inertia.datasets.bandai"]),
    "orientation loads a file": (("an algorithm package",), {
        "inertia/orientation/api.py": "from inertia.io.open import open_recording\n",
        "inertia/orientation/methods/vqf.py": "def batch():\n    import inertia.io.broad\n",
        "inertia/orientation/benchmark.py": "def run():\n    from inertia.datasets.loaders import items\n",
    }, ["inertia.orientation.api -> inertia.io.open", "inertia.orientation.methods.vqf -> inertia.io.broad",
        "inertia.orientation.benchmark -> inertia.datasets.loaders"]),
}


@pytest.mark.parametrize("case", sorted(VIOLATIONS))
def test_the_import_contracts_catch_each_class(case, tmp_path):
    broken, files, named = VIOLATIONS[case]
    _synthetic_package(tmp_path, files)
    rc, report = _lint_imports(tmp_path, tmp_path)
    assert rc == 1, report
    verdicts = _verdicts(report)
    # each class breaks its own contract(s) only
    assert {n for n, v in verdicts.items() if v == "BROKEN"} == {n for n in verdicts if n.startswith(broken)}, report
    for text in named:
        assert text in report, f"{text!r} not in the report:\n{report}"


def test_the_import_contracts_allow_the_floors(tmp_path):
    """What the floors allow passes: down a floor, an application on evaluation, orientation on body (which reads BVH
    through io), the CLI on everything, a function-level import inside one module's own package."""
    _synthetic_package(tmp_path, {
        "inertia/body/bvh_motion.py": "from inertia.io.bvh import read_bvh\n",
        "inertia/orientation/segment.py":
            "from inertia.body.bvh_motion import read\nfrom inertia.sensors.imu import acc\n",
        "inertia/evaluation/protocols.py":
            "from inertia.datasets.loaders import items\nfrom inertia.orientation.api import estimate\n",
        "inertia/activity/protocols/dsads.py":
            "from inertia.evaluation.protocols import Protocol\nfrom inertia.datasets.loaders import items\n",
        "inertia/cli/main.py":
            "def run():\n    from inertia.activity.protocols.dsads import run\n    import inertia.batch\n",
        "inertia/interop/gaitmap.py": "from inertia.core.stream import SensorStream\n",
    })
    rc, report = _lint_imports(tmp_path, tmp_path)
    assert rc == 0, report
