"""One declarative parameter check for every orientation method (vqf, Madgwick, accelerometer inclination).

Each method declares its parameters as :class:`Param` entries (kind, range, unit, default, and the wrapped library's
own name as ``alias``); :func:`check_params` validates a mapping against them before anything reaches a compiled
library: unknown names are refused with the list of known ones, and every value is checked for type, finiteness and
range. vqf's C++ code ``assert``\\ s some of these (``tauAcc > 0``, ``restFilterTau > 0``): an out-of-range value
there aborts the interpreter, so it must never get that far. :func:`params_dataclass` turns a method's table into its
frozen Params dataclass (our snake_case names, validated in ``__post_init__``), so the table stays the one source of
names, defaults, ranges and units.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, make_dataclass
from typing import Any, ClassVar, Literal, Self

import numpy as np

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["MethodParams", "Param", "check_params", "check_rate", "params_dataclass"]


@dataclass(frozen=True)
class Param:
    """One parameter: ``kind`` "real" (a finite number in ``[low, high]``, ``low_open``/``high_open`` make an end
    exclusive), "bool" or "choice" (one of ``choices``); ``unit`` and ``doc`` go into the messages; ``alias`` is the
    wrapped library's name for it (vqf's camelCase ``tauAcc`` for our ``tau_acc``), accepted as well."""

    name: str
    kind: Literal["real", "bool", "choice"]
    default: Any
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    unit: str = ""
    doc: str = ""
    alias: str = ""

    def accepted(self) -> str:
        """What this parameter accepts, in words (e.g. ``"a finite number > 0 (s)"``)."""
        if self.kind == "bool":
            return "True or False"
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        parts = []
        if self.low > -math.inf:
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if self.high < math.inf:
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        unit = f" ({self.unit})" if self.unit else ""
        return "a finite number" + (" " + " and ".join(parts) if parts else "") + unit

    def check(self, value: Any, *, owner: str, given_as: str | None = None) -> Any:
        """``value`` as the plain Python type the library expects; :class:`ValidationError` if it is not accepted
        (the message names the parameter as it was given, ``given_as``, by default our name)."""
        if self.kind == "bool":
            if isinstance(value, bool | np.bool_):
                return bool(value)
        elif self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
        elif isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
            x = float(value)
            if (math.isfinite(x) and (x > self.low if self.low_open else x >= self.low)
                    and (x < self.high if self.high_open else x <= self.high)):
                return x
        raise ValidationError(f"{owner}: parameter {given_as or self.name}={value!r} is not accepted; "
                              f"expected {self.accepted()}")


def check_params(spec: Mapping[str, Param], given: Mapping[str, Any] | None, *, owner: str) -> dict[str, Any]:
    """Validate ``given`` against ``spec``: returns the checked values under our names (only the names given,
    defaults not filled). A name may be ours or the wrapped library's (``Param.alias``), not both.

    Raises :class:`ValidationError` naming the parameter, its value and what is accepted, or, for an unknown name,
    the list of known ones.
    """
    out: dict[str, Any] = {}
    for key, value in (given or {}).items():
        p = spec.get(key) or _aliases(spec).get(key)
        if p is None:
            known = ", ".join(sorted(spec)) or "none (this method takes no parameters)"
            also = next((f" (or the wrapped library's names, e.g. {q.alias!r})" for q in spec.values() if q.alias), "")
            raise ValidationError(f"{owner}: unknown parameter {key!r}; known: {known}{also}")
        if p.name in out:
            raise ValidationError(f"{owner}: parameter {p.name} given twice (as {p.name!r} and as {p.alias!r})")
        out[p.name] = p.check(value, owner=owner, given_as=key)
    return out


def _aliases(spec: Mapping[str, Param]) -> dict[str, Param]:
    return {p.alias: p for p in spec.values() if p.alias}


class MethodParams(ResultMixin):
    """Base of every method's Params dataclass (made by :func:`params_dataclass` from the method's table).

    Instances are frozen and valid: ``__post_init__`` checks every field against ``SPEC`` (and the method's rule
    between fields, ``_check_together``). Build one with keywords (our names), or from a mapping that may use the
    wrapped library's names with :meth:`from_mapping`.
    """

    SPEC: ClassVar[Mapping[str, Param]] = {}
    OWNER: ClassVar[str] = ""

    def __post_init__(self) -> None:
        checked = check_params(self.SPEC, {f.name: getattr(self, f.name) for f in fields(self)}, owner=self.OWNER)
        for name, value in checked.items():
            object.__setattr__(self, name, value)
        self._check_together()

    def _check_together(self) -> None:
        """A rule between parameters (e.g. Madgwick's ``backend="ahrs"`` implements only ``variant="fixed"``)."""

    @classmethod
    def from_mapping(cls, given: Mapping[str, Any] | None) -> Self:
        """Params from a mapping of our names or the wrapped library's (``{"tauAcc": 1.5}``); unknown names refused."""
        if given is not None and not isinstance(given, Mapping):
            raise ValidationError(f"{cls.OWNER}: params must be a mapping of parameter names to values or a "
                                  f"{cls.__name__}, got {type(given).__name__}")
        return cls(**check_params(cls.SPEC, given, owner=cls.OWNER))

    @classmethod
    def coerce(cls, params: Self | Mapping[str, Any] | None) -> Self:
        """``params`` as this class: an instance is returned as it is, a mapping or ``None`` (defaults) is checked."""
        if isinstance(params, cls):
            return params
        if isinstance(params, MethodParams):
            raise ValidationError(f"{cls.OWNER}: got the parameters of another method ({type(params).__name__}); "
                                  f"expected {cls.__name__} or a mapping")
        return cls.from_mapping(params)

    def to_dict(self) -> dict[str, Any]:
        """Every parameter under our name (plain Python values, JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def changed(self) -> dict[str, Any]:
        """The parameters that differ from their default, under the wrapped library's names where they have one."""
        return {(p.alias or p.name): getattr(self, p.name) for p in self.SPEC.values()
                if getattr(self, p.name) != p.default}


def params_dataclass(cls_name: str, spec: Mapping[str, Param], *, owner: str, doc: str, module: str,
                     check_together: Any = None) -> type[MethodParams]:
    """A frozen dataclass ``cls_name`` with one field per entry of ``spec`` (our name, its default), checked on
    construction; its docstring lists every parameter with its unit, range and the wrapped library's name."""
    types = {"real": float, "bool": bool, "choice": str}
    lines = [doc, "", "Parameters", "----------"]
    for p in spec.values():
        lines.append(f"{p.name} : {types[p.kind].__name__}, default {p.default!r}")
        alias = f" (the package's ``{p.alias}``)" if p.alias else ""
        lines.append(f"    {p.doc[:1].upper()}{p.doc[1:]}{alias}; {p.accepted()}.")
    ns: dict[str, Any] = {"SPEC": dict(spec), "OWNER": owner, "__doc__": "\n".join(lines), "__module__": module}
    if check_together is not None:
        ns["_check_together"] = check_together
    return make_dataclass(cls_name, [(p.name, types[p.kind], field(default=p.default)) for p in spec.values()],
                          bases=(MethodParams,), frozen=True, namespace=ns)


_RATE = Param("rate", "real", None, low=0.0, low_open=True, unit="Hz")


def check_rate(rate: Any, *, owner: str) -> float:
    """``rate`` as a float if it is a finite number of Hz > 0, else :class:`ValidationError`."""
    return float(_RATE.check(rate, owner=owner))
