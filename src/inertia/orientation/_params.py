"""One declarative parameter check for every orientation method (vqf, Madgwick, accelerometer inclination).

Each method declares its parameters as :class:`Param` entries (kind, range, unit, default); :func:`check_params`
validates a mapping against them before anything reaches a compiled library: unknown names are refused with the list
of known ones, and every value is checked for type, finiteness and range. vqf's C++ code ``assert``\\ s some of these
(``tauAcc > 0``, ``restFilterTau > 0``): an out-of-range value there aborts the interpreter, so it must never get
that far.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from inertia.core.errors import ValidationError

__all__ = ["Param", "check_params", "check_rate"]


@dataclass(frozen=True)
class Param:
    """One parameter: ``kind`` "real" (a finite number in ``[low, high]``, ``low_open``/``high_open`` make an end
    exclusive), "bool" or "choice" (one of ``choices``); ``unit`` and ``doc`` go into the messages."""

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

    def check(self, value: Any, *, owner: str) -> Any:
        """``value`` as the plain Python type the library expects; :class:`ValidationError` if it is not accepted."""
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
        raise ValidationError(f"{owner}: parameter {self.name}={value!r} is not accepted; expected {self.accepted()}")


def check_params(spec: Mapping[str, Param], given: Mapping[str, Any] | None, *, owner: str) -> dict[str, Any]:
    """Validate ``given`` against ``spec``: returns the checked values (only the names given, defaults not filled).

    Raises :class:`ValidationError` naming the parameter, its value and what is accepted, or, for an unknown name,
    the list of known ones.
    """
    out: dict[str, Any] = {}
    for name, value in (given or {}).items():
        if name not in spec:
            known = ", ".join(sorted(spec)) or "none (this method takes no parameters)"
            raise ValidationError(f"{owner}: unknown parameter {name!r}; known: {known}")
        out[name] = spec[name].check(value, owner=owner)
    return out


_RATE = Param("rate", "real", None, low=0.0, low_open=True, unit="Hz")


def check_rate(rate: Any, *, owner: str) -> float:
    """``rate`` as a float if it is a finite number of Hz > 0, else :class:`ValidationError`."""
    return float(_RATE.check(rate, owner=owner))
