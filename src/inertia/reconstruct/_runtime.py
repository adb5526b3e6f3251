"""The runtime of thesis ch. 5.5.3: distances and neighbours (eqs. 5.22-5.30, through a
:class:`~inertia.reconstruct._search.NeighbourSearch`), interpolation of the ``k`` shapes (eq. 5.31) with
sign-consistent quaternion averaging and renormalisation, rotation by the measured pelvis orientation (eq. 5.32)
and replacement of the sensor segments by their measured orientations (ch. 5.5.3: "the orientations of the body
segments where sensors are placed are known").

Sign consistency (not in the printed eq. 5.31): ``q`` and ``-q`` are one orientation, so before the weighted sum each
neighbour's quaternion is flipped into the hemisphere of the nearest neighbour's (``q · q_1 >= 0``); the sum is then
divided by its norm (the re-normalisation the text asks for).

Segments above the reference in the tree (Bandai's ``joint_Root`` helper, the parent of the pelvis ``Hips``) are not
body segments: their reconstructed world orientation is set to the identity (the mocap's world frame) and the
metrics leave them out (:func:`inertia.reconstruct.metrics.body_segments`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import ThreadpoolController

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.reconstruct._search import ExhaustiveSearch, NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import FEATURES, Features, check_features, check_sensors

__all__ = ["Reconstruction", "Reconstructor", "gamma_for", "interpolate_shapes"]


_CONTROLLER: ThreadpoolController | None = None


def _one_blas_thread() -> Any:
    """A context limiting BLAS to one thread. The controller is made once: ``threadpool_limits`` rescans the
    process's loaded libraries on every call (2.6 ms here, measured with cProfile: half of a one-frame query)."""
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


def gamma_for(features: Sequence[str] | str | None) -> dict[str, float]:
    """``γ`` of eq. 5.29 with 1 for the listed features and 0 for the others (ch. 5.6.1's combinations)."""
    on = check_features(features)
    return {f: (1.0 if f in on else 0.0) for f in FEATURES}


def interpolate_shapes(shapes: NDArray[np.float64], weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eq. 5.31 with sign-consistent averaging: ``shapes`` ``(n_q, k, S - 1, 4)`` (nearest first), ``weights``
    ``(n_q, k)`` -> unit quaternions ``(n_q, S - 1, 4)``."""
    sign = np.sign(np.einsum("qksc,qsc->qks", shapes, shapes[:, 0]))
    sign[sign == 0] = 1.0
    acc = np.einsum("qk,qks,qksc->qsc", weights, sign, shapes)
    return acc / np.linalg.norm(acc, axis=-1, keepdims=True)


@dataclass(frozen=True, eq=False)
class Reconstruction(ResultMixin):
    """Reconstructed poses.

    Attributes
    ----------
    orientations : ``(n, S, 4)`` segment-to-world orientations of the reconstructed pose ``p̂^O``.
    neighbours : ``(n, k)`` database rows used, nearest first.
    weights : ``(n, k)`` their interpolation weights ``w'`` (eq. 5.30).
    """

    orientations: NDArray[np.float64]
    neighbours: NDArray[np.int64]
    weights: NDArray[np.float64]


class Reconstructor:
    """Full-body poses from ``B`` sensors by nearest-neighbour search in a :class:`ShapeDatabase`.

    Parameters
    ----------
    database : the training shapes and features.
    sensors : the sensor subset (pelvis reference + at least one more; default the five of fig. 5.2).
    k : number of neighbours interpolated (ch. 5.6.1 uses 1, 3, 5, 9, 17, 33, 65).
    gamma : ``{"ro": γ^RO, "rr": γ^RR, "rh": γ^RH}`` of eq. 5.29, each in ``[0, 1]``; or a list of features
        switched on (``"ro,rr,rh"``). Default all three at 1.
    search : the neighbour search (default :class:`~inertia.reconstruct._search.ExhaustiveSearch` over the thesis's
        kernel); any object of the :class:`~inertia.reconstruct._search.NeighbourSearch` protocol.
    batch_size : query frames per batch (memory ~ ``batch_size × N × 8`` bytes per distance).
    replace_sensor_segments : put the measured orientations on the sensors' segments (the thesis does).
    """

    def __init__(self, database: ShapeDatabase, *, sensors: Sequence[str] | str | None = None, k: int = 33,
                 gamma: Mapping[str, float] | Sequence[str] | str | None = None,
                 search: NeighbourSearch | None = None, batch_size: int = 64,
                 replace_sensor_segments: bool = True) -> None:
        if database.n_rows == 0:
            raise ValidationError("the database is empty")
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
            raise ValidationError(f"k must be a positive integer, got {k!r}")
        if not isinstance(batch_size, int) or batch_size < 1:
            raise ValidationError(f"batch_size must be a positive integer, got {batch_size!r}")
        self.database = database
        self.sensors = check_sensors(sensors)
        self.k = int(k)
        g = gamma_for(gamma) if gamma is None or isinstance(gamma, str | list | tuple) else dict(gamma)
        bad = {f: v for f, v in g.items() if f not in FEATURES or not 0.0 <= float(v) <= 1.0}
        if bad or not any(float(v) > 0 for v in g.values()):
            raise ValidationError(f"gamma must map ro/rr/rh to values in [0, 1], at least one > 0; got {g}")
        self.gamma = {f: float(g.get(f, 0.0)) for f in FEATURES}
        self.search = search if search is not None else ExhaustiveSearch()
        self.batch_size = batch_size
        self.replace_sensor_segments = replace_sensor_segments
        self._prepared = self.search.prepare(database, self.sensors)
        skel = database.skeleton
        ref = database.reference
        self._above = [i for i in range(skel.n_segments) if _is_ancestor(skel.parents, i, ref)]
        self._sensor_segments = [database.sensor_segment(s) for s in self.sensors]

    def reconstruct(self, features: Features, *, progress: Callable[[int, int], None] | None = None
                    ) -> Reconstruction:
        """Poses for every frame of ``features`` (its sensors must include :attr:`sensors`)."""
        f = features if features.sensors == self.sensors else features.subset(self.sensors)
        for name in ("rr", "rh"):
            if self.gamma[name] > 0 and not f.has(name):
                raise ValidationError(f"gamma^{name.upper()} > 0 but the features have no "
                                      f"{'ranges' if name == 'rr' else 'heights'}: measure them or drop {name!r}")
        used = [f.orientations] + [v for name, v in (("rr", f.ranges), ("rh", f.heights)) if self.gamma[name] > 0]
        bad = ~np.all([np.isfinite(v.reshape(f.n_frames, -1)).all(axis=1) for v in used], axis=0)
        if bad.any():
            raise ValidationError(f"{int(bad.sum())} frame(s) have missing (NaN) features, the first at frame "
                                  f"{int(np.flatnonzero(bad)[0])}: cut them or fill them first")
        n = f.n_frames
        s = self.database.skeleton.n_segments
        k = min(self.k, self.database.n_rows)
        q_out = np.empty((n, s, 4))
        nbs, wts = [], []
        # the kernel's matrix products have an inner dimension of 4-12: BLAS threads only add overhead there
        # (measured 8x slower with 2 threads on a loaded 2-core machine)
        with _one_blas_thread():
            for start in range(0, n, self.batch_size):
                stop = min(start + self.batch_size, n)
                fb = f.slice(start, stop)
                idx, w = self.search.query(self._prepared, fb, k, self.gamma)
                nbs.append(idx)
                wts.append(w)
                q_out[start:stop] = self.compose(fb, idx, w)
                if progress is not None:
                    progress(stop, n)
        return Reconstruction(q_out, np.concatenate(nbs).astype(np.int64), np.concatenate(wts))

    def compose(self, features: Features, rows: NDArray[np.int64], weights: NDArray[np.float64]
                ) -> NDArray[np.float64]:
        """Eqs. 5.31-5.32 and the sensor-segment replacement for given neighbours: ``(n_q, S, 4)``."""
        db = self.database
        shape = interpolate_shapes(db.shapes[rows], weights)
        q_ref = features.reference
        out = np.empty((q_ref.shape[0], db.skeleton.n_segments, 4))
        out[:, db.reference] = q_ref
        out[:, db.others] = rot.apply_reference(q_ref[:, None, :], shape)
        if self._above:
            out[:, self._above] = rot.identity((q_ref.shape[0], len(self._above)))
        if self.replace_sensor_segments:
            out[:, self._sensor_segments] = features.orientations
        return out

    def describe(self) -> dict[str, Any]:
        """The settings, for result files."""
        return {"sensors": list(self.sensors), "k": self.k, "gamma": dict(self.gamma),
                "search": type(self.search).__name__, "rows": self.database.n_rows}


def _is_ancestor(parents: NDArray[np.int64], a: int, b: int) -> bool:
    """Whether segment ``a`` is a strict ancestor of ``b``."""
    p = int(parents[b])
    while p >= 0:
        if p == a:
            return True
        p = int(parents[p])
    return False
