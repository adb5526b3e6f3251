"""Offline smoothing of the fusion filter (beyond the thesis): a Rauch-Tung-Striebel pass over
:func:`inertia.posture._fusion.segment_step`'s forward EKF, segment by segment along the chain.

Segment 1 is filtered forward and smoothed backward (``C = P_f F'ᵀ P_p'⁻¹``, ``x_s = x_f + C (x_s' - x_p')``,
``P_s = P_f + C (P_s' - P_p') Cᵀ``, primes for the next packet, the heading difference wrapped); its smoothed
distal joints are then the proximal joints of segment 2's forward pass, and so on. Every radio heading of a
movement thereby informs every packet of it through the gyroscope's relative heading changes, which is what a
causal filter cannot do; the price is latency: the estimate of a packet needs the whole recording (offline).
With ``lag=L`` the smoothing is fixed-lag: packet i's estimate uses packets up to i + L only (the backward pass
starts from the filtered state at i + L), so segment j's estimate is available ``j * L`` packets late (each
segment waits for its proximal joint's).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.posture._chain import direction
from inertia.posture._fusion import FusionParams, segment_step

__all__ = ["smooth_fusion"]


def _wrap(a: NDArray[np.float64] | float) -> NDArray[np.float64]:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def _backward(xf: NDArray[np.float64], xp: NDArray[np.float64], C: NDArray[np.float64], last: int, first: int
              ) -> NDArray[np.float64]:
    """``(last - first + 1, 2)`` RTS means of packets ``first..last``, the backward pass starting from the filtered
    state at ``last``."""
    xs = xf[first:last + 1].copy()
    for i in range(last - 1, first - 1, -1):
        j = i - first
        d0 = float(_wrap(xs[j + 1, 0] - xp[i + 1, 0]))
        d1 = xs[j + 1, 1] - xp[i + 1, 1]
        c = C[i]
        xs[j, 0] = float(_wrap(xf[i, 0] + c[0, 0] * d0 + c[0, 1] * d1))
        xs[j, 1] = min(max(xf[i, 1] + c[1, 0] * d0 + c[1, 1] * d1, -np.pi / 2), np.pi / 2)
    return xs


def smooth_fusion(time: ArrayLike, acc: ArrayLike, gyr: ArrayLike, radio: ArrayLike, segment_lengths: ArrayLike,
                  sensor_distances: ArrayLike, params: FusionParams | None = None,
                  origin: ArrayLike = (0.0, 0.0, 0.0), lag: int | None = None
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Offline: ``time`` ``(n,)`` s; ``acc``/``gyr``/``radio`` ``(n, n_segments, 3)`` (m/s², rad/s, m; NaN radio
    rows: no radio). Returns smoothed device positions ``(n, n_segments, 3)`` and joints ``(n, n_segments + 1, 3)``
    (m), as :func:`~inertia.posture._fusion.run_fusion`. ``lag``: packets of look-ahead (None: the whole
    recording)."""
    if lag is not None and not (isinstance(lag, int | np.integer) and lag >= 0):
        raise ValidationError(f"lag must be a number of packets >= 0 or None, got {lag!r}")
    t = np.asarray(time, dtype=np.float64)
    a, g, r = (np.asarray(v, dtype=np.float64) for v in (acc, gyr, radio))
    lengths = np.asarray(segment_lengths, dtype=np.float64).reshape(-1)
    dist = np.asarray(sensor_distances, dtype=np.float64).reshape(-1)
    if lengths.shape != dist.shape or lengths.size == 0 or a.shape[1:] != (lengths.size, 3):
        raise ValidationError("segment_lengths / sensor_distances need one value (m) per segment, and acc, gyr, "
                              f"radio shape (n, {lengths.size}, 3); got acc {a.shape}")
    p = params or FusionParams()
    n, k = a.shape[:2]
    joints = np.empty((n, k + 1, 3))
    joints[:, 0] = np.asarray(origin, dtype=np.float64)
    sens = np.empty((n, k, 3))
    for j in range(k):
        x, P = np.zeros(2), np.eye(2) * p.initial_sigma_rad ** 2
        streak = np.zeros(2, dtype=np.int64)
        xf, Pf, xp, Pp, F = np.empty((n, 2)), np.empty((n, 2, 2)), np.empty((n, 2)), np.empty((n, 2, 2)), \
            np.empty((n, 2, 2))
        for i in range(n):
            st = segment_step(x, P, streak, float(t[i] - t[max(i - 1, 0)]), a[i, j], g[i, j], r[i, j],
                              joints[i, j], float(dist[j]), p, i > 0)
            x, P, streak = st.x, st.P, st.streak
            xf[i], Pf[i], xp[i], Pp[i], F[i] = st.x, st.P, st.x_pred, st.P_pred, st.F
        C = np.empty((n, 2, 2))
        for i in range(n - 1):
            C[i] = Pf[i] @ F[i + 1].T @ np.linalg.inv(Pp[i + 1])
        if lag is None:
            xs = _backward(xf, xp, C, n - 1, 0)
        else:
            xs = np.array([_backward(xf, xp, C, min(i + lag, n - 1), i)[0] for i in range(n)])
        u = direction(xs[:, 0], xs[:, 1])
        sens[:, j] = joints[:, j] + dist[j] * u
        joints[:, j + 1] = joints[:, j] + lengths[j] * u
    return sens, joints
