"""The reconstruction as a :class:`~inertia.body.Motion` a user can open (BVH through :meth:`Motion.to_bvh`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inertia.body import Motion, Skeleton, pose_positions
from inertia.reconstruct._runtime import Reconstruction

__all__ = ["motion_from_reconstruction"]


def motion_from_reconstruction(skeleton: Skeleton, rec: Reconstruction, rate: float, *,
                               origin: NDArray[np.float64] | None = None, source: str | None = None) -> Motion:
    """The reconstructed orientations on ``skeleton`` at ``rate`` Hz; positions by g^FK with the pelvis at
    ``origin`` (``(n, 3)`` m, world Z up; default at the origin: the sensors do not measure where the body is)."""
    ref = skeleton.index("pelvis")
    pos = pose_positions(skeleton, rec.orientations, ref)
    if origin is not None:
        pos = pos + np.asarray(origin, dtype=np.float64)[:, None, :]
    return Motion(skeleton, rate, rec.orientations, pos, source=source, labels={"reconstructed": True})
