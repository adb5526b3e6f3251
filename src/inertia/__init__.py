"""inertia: inertial human-motion analysis.

Conventions (time first axis, SI units, scalar-first Hamilton quaternions, sensor-to-world) are stated
once in ``docs/conventions.md``; every docstring agrees with it.

The stream container (``Channel``, ``Interval``, ``SensorStream``) is imported on first use (PEP 562), so that
``import inertia`` and the command line's start do not pay for numpy and scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from inertia.core.errors import FileFormatError, InertiaError, InertiaWarning, UnitError, ValidationError

if TYPE_CHECKING:
    from inertia.core.stream import Channel, Interval, SensorStream

__version__ = "0.1.0"

_LAZY = {"Channel": "inertia.core.stream", "Interval": "inertia.core.stream", "SensorStream": "inertia.core.stream"}

__all__ = [
    "Channel",
    "FileFormatError",
    "InertiaError",
    "InertiaWarning",
    "Interval",
    "SensorStream",
    "UnitError",
    "ValidationError",
    "__version__",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'inertia' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
