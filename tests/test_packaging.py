"""pyproject.toml: the supported Pythons and the extras' boundaries (issue 14, item 5)."""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import pytest

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"
SUPPORTED = ("3.11", "3.12", "3.13")
# what `all` and `dev` must never pull in: heavy or narrow (their own extras), or docs tooling for one cross-check
NOT_IN_ALL = ("torch", "acti-motus", "acti_motus", "allantools", "tensorflow", "jax")
NOT_IN_DEV = ("allantools", "sphinx", "numpydoc")


def _project() -> dict:
    return tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))["project"]


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0].lower() for r in requirements}


def _expand(extra: str, extras: dict[str, list[str]], seen: frozenset[str] = frozenset()) -> set[str]:
    """The distributions an extra installs, following ``inertia[a,b]`` self-references."""
    out: set[str] = set()
    for req in extras[extra]:
        m = re.fullmatch(r"inertia\[([\w,\s-]+)\]", req.strip())
        if m:
            for sub in (s.strip() for s in m[1].split(",")):
                assert sub in extras, f"extra {extra!r} names inertia[{sub}], which pyproject.toml does not define"
                if sub not in seen:
                    out |= _expand(sub, extras, seen | {extra})
        else:
            out |= _names([req])
    return out


def test_requires_python_is_311_to_313_and_the_running_one_is_in_it():
    spec = _project()["requires-python"]
    assert spec == ">=3.11,<3.14"
    running = f"{sys.version_info[0]}.{sys.version_info[1]}"
    assert running in SUPPORTED, f"tests run on Python {running}, outside {spec}"


def test_classifiers_name_every_supported_python_and_no_other():
    named = {c.rsplit(":: ", 1)[1] for c in _project()["classifiers"]
             if re.fullmatch(r"Programming Language :: Python :: 3\.\d+", c)}
    assert named == set(SUPPORTED)


@pytest.mark.parametrize("heavy", NOT_IN_ALL)
def test_all_extra_holds_no_heavy_or_narrow_dependency(heavy):
    extras = _project()["optional-dependencies"]
    assert heavy not in _expand("all", extras), f"{heavy} belongs in an extra of its own, not in `all`"


@pytest.mark.parametrize("tool", NOT_IN_DEV)
def test_dev_extra_is_slim(tool):
    extras = _project()["optional-dependencies"]
    assert tool not in _expand("dev", extras)


def test_allantools_cross_check_has_its_own_extra():
    extras = _project()["optional-dependencies"]
    assert _expand("crosscheck", extras) == {"allantools"}


def test_expand_follows_self_references_and_catches_unknown_extras():
    extras = {"a": ["numpy>=1"], "b": ["inertia[a]", "scipy<2"], "all": ["inertia[a,b]"], "bad": ["inertia[zz]"]}
    assert _expand("all", extras) == {"numpy", "scipy"}
    with pytest.raises(AssertionError, match="zz"):
        _expand("bad", extras)
