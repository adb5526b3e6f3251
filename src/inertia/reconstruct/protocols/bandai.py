"""The Bandai-Namco Research Motion database (issue 19): all its clips (87,531 poses at 30 fps, one 22-joint
skeleton) as a shape database, read through :mod:`inertia.datasets`."""

from __future__ import annotations

from collections.abc import Callable
from os import PathLike

from inertia.datasets import items, load_item
from inertia.reconstruct.database import ShapeDatabase, build_database

__all__ = ["bandai_database"]


def bandai_database(home: str | PathLike[str] | None = None,
                    progress: Callable[[int, str], None] | None = None) -> ShapeDatabase:
    """Every motion of the data home's ``bandai-namco-motion`` in one database (both parts, item order)."""
    its = items("bandai-namco-motion", home)
    return build_database((load_item(it) for it in its), progress=progress)
