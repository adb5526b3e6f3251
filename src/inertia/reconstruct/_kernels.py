"""Distance kernels of thesis ch. 5.5.3, step 1: d^RO (eqs. 5.22-5.23), d^RR (eq. 5.24) and d^RH (eqs. 5.25-5.27)
between a batch of query features and every database row.

A kernel is any object with ``prepare(db, sensors)`` and ``distances(prepared, features, which)`` (the
:class:`DistanceKernel` protocol); :class:`ThesisKernel` is the thesis's, vectorised in float64 over the batch and
the rows. Part 2 of the reconstruction (a faster kernel) replaces it without touching the search or the runtime.

Where the printed equations disagree with the text, the text is implemented: eq. 5.23 is printed without the
absolute value, but ``q`` and ``-q`` are one orientation and the *smallest* angle between two orientations is
``2 arccos |w|`` (``w`` the scalar part of ``q1⁻¹ ⊗ q2``, i.e. ``|q1 · q2|`` for unit quaternions). Eq. 5.26 is
evaluated as one matrix product, ``h̄_n^j = e_zᵀ R(q~) (c_n^j - c_n^~)`` with the sensor positions of every shape
in the pelvis frame (:class:`inertia.reconstruct.database.ShapeDatabase`), which equals the forward kinematics of
eq. 5.27 for a rigid sensor placement (checked against it in the tests).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features

__all__ = ["DistanceKernel", "PreparedKernel", "ThesisKernel"]


@dataclass(frozen=True, eq=False)
class PreparedKernel:
    """The database blocks a kernel reads for one sensor set, laid out for matrix products.

    ``ro``: ``(B - 1, N, 4)`` relative orientations; ``rr``: ``(N, C(B, 2))`` ranges (m) and ``rr_sq`` their
    squared norms ``(N,)``; ``rh_quad``: ``(N, 6)`` the entries ``xx, yy, zz, 2xy, 2xz, 2yz`` of
    ``Σ_j c_j c_jᵀ`` and ``rh_lin``: ``(N, 3 (B - 1))`` the relative sensor positions ``c_j = c_n^j - c_n^~`` (m,
    pelvis frame), so that ``Σ_j (e_zᵀR c_j - h_j)² = zᵀ(Σ_j c_j c_jᵀ)z - 2 Σ_j h_j zᵀc_j + |h|²`` is two matrix
    products per batch."""

    sensors: tuple[str, ...]
    ro: NDArray[np.float64]
    rr: NDArray[np.float64]
    rr_sq: NDArray[np.float64]
    rh_quad: NDArray[np.float64]
    rh_lin: NDArray[np.float64]

    @property
    def n_rows(self) -> int:
        return int(self.rr.shape[0])


def _measured(v: NDArray[np.float64] | None, name: str) -> NDArray[np.float64]:
    if v is None:
        raise ValidationError(f"the features have no {name}: drop that feature (gamma 0) or measure it")
    return v


class DistanceKernel(Protocol):
    """What the neighbour search needs of a kernel."""

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> Any: ...

    def distances(self, prepared: Any, features: Features, which: Sequence[str]) -> dict[str, NDArray[np.float64]]:
        """``{feature: (n_queries, N)}`` for each feature in ``which``."""
        ...


class ThesisKernel:
    """Eqs. 5.22-5.25, exhaustive over the database, float64, in blocks of ``chunk`` rows (so the temporaries
    stay in cache). Ranges and heights use the expansion ``|a - b|² = |a|² + |b|² - 2a·b`` (matrix products;
    clipped at 0), which differs from the direct sum by rounding only."""

    def __init__(self, chunk: int = 4096) -> None:
        self.chunk = chunk

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> PreparedKernel:
        ro = np.ascontiguousarray(db.feature_ro(sensors).transpose(1, 0, 2))
        rr = np.ascontiguousarray(db.feature_rr(sensors))
        c = db.relative_sensor_positions(sensors)  # (N, B-1, 3)
        quad = np.stack([np.einsum("nj,nj->n", c[..., a], c[..., b]) * (1.0 if a == b else 2.0)
                         for a, b in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))], axis=1)
        return PreparedKernel(tuple(sensors), ro, rr, np.einsum("nk,nk->n", rr, rr), quad,
                              np.ascontiguousarray(c.reshape(c.shape[0], -1)))

    def distances(self, prepared: PreparedKernel, features: Features,
                  which: Sequence[str]) -> dict[str, NDArray[np.float64]]:
        n_q, n = features.n_frames, prepared.n_rows
        out = {f: np.empty((n_q, n)) for f in which}
        ro_q = features.relative_orientations() if "ro" in which else None
        rr_q = _measured(features.ranges, "ranges") if "rr" in which else None
        if "rh" in which:
            h = _measured(features.heights, "heights")
            z = rot.to_matrix(features.reference)[:, 2, :]  # (n_q, 3): e_zᵀ R(q~)
            z_quad = np.stack([z[:, 0] ** 2, z[:, 1] ** 2, z[:, 2] ** 2, z[:, 0] * z[:, 1], z[:, 0] * z[:, 2],
                               z[:, 1] * z[:, 2]], axis=1)
            z_lin = (h[:, :, None] * z[:, None, :]).reshape(n_q, -1)
            h_sq = np.einsum("qj,qj->q", h, h)[:, None]
        for a in range(0, n, self.chunk):
            b = min(a + self.chunk, n)
            if ro_q is not None:
                out["ro"][:, a:b] = self._ro(prepared, ro_q, a, b)
            if rr_q is not None:
                sq = rr_q @ prepared.rr[a:b].T
                sq *= -2.0
                sq += prepared.rr_sq[None, a:b]
                sq += np.einsum("qk,qk->q", rr_q, rr_q)[:, None]
                np.maximum(sq, 0.0, out=sq)
                out["rr"][:, a:b] = np.sqrt(sq, out=sq)
            if "rh" in which:
                sq = z_lin @ prepared.rh_lin[a:b].T
                sq *= -2.0
                sq += z_quad @ prepared.rh_quad[a:b].T
                sq += h_sq
                np.maximum(sq, 0.0, out=sq)
                out["rh"][:, a:b] = np.sqrt(sq, out=sq)
        return out

    @staticmethod
    def _ro(prepared: PreparedKernel, ro_q: NDArray[np.float64], a: int, b: int) -> NDArray[np.float64]:
        """Eqs. 5.22-5.23 for rows ``a:b``: mean over the sensors of ``2 arccos |q · q̄_n|`` (rad)."""
        n_b = ro_q.shape[1]
        acc = np.zeros((ro_q.shape[0], b - a))
        for j in range(n_b):
            dot = ro_q[:, j] @ prepared.ro[j, a:b].T
            np.abs(dot, out=dot)
            np.minimum(dot, 1.0, out=dot)
            acc += np.arccos(dot, out=dot)
        acc *= 2.0 / n_b
        return acc
