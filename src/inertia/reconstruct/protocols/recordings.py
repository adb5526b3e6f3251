"""The motions behind a shape database's recordings, read back from their files (realistic features need each
recording's whole motion: the sensors are simulated on it, :func:`inertia.reconstruct.realistic.feature_table`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from inertia.body import Motion
from inertia.core.errors import DatasetError
from inertia.reconstruct.protocols.files import read_motion

__all__ = ["motion_loader"]


def motion_loader(db: Any) -> Callable[[int], Motion]:
    """``loader(i)``: recording ``i`` of ``db`` (a :class:`~inertia.reconstruct.database.ShapeDatabase`) read from
    the file it was built from; :class:`DatasetError` naming the file when it is gone."""
    def load(i: int) -> Motion:
        info = db.recordings[i]
        f = info.get("file")
        if not f or not Path(f).is_file():
            raise DatasetError(f"recording {info.get('name')!r}: its motion file {f!r} is not there; realistic "
                               "features simulate the sensors on the motion, so the database's files must be present")
        return read_motion(f)

    return load
