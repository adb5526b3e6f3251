"""The recursive estimation along an arm chain (thesis ch. 2.3.3, eqs. 2.8-2.10).

For each segment from the origin ``O`` (the shoulder) outwards, with proximal joint ``A`` (``O`` first, then the
previous segment's estimated distal joint): the heading is taken from the radio estimate of the segment's device,
``ψ = atan2(ŷ_D - y_A, x̂_D - x_A)`` (eq. 2.8), the pitch ``θ`` from its accelerometer (eq. 2.7), and

    D̄ = A + s · (cos θ cos ψ, cos θ sin ψ, sin θ)      (eq. 2.9, the device)
    B = A + L · (cos θ cos ψ, cos θ sin ψ, sin θ)      (eq. 2.10, the distal joint, the next segment's A)

with ``s`` the device's distance from ``A`` and ``L`` the segment length. The printed equations use ``d'`` in 2.9
and ``d`` in 2.10 while the paragraph before them calls ``d`` the A-D distance and ``d'`` the segment length; the
figure 2.2 caption says the opposite (``d`` the segment length, ``d'`` the device distance). Implemented is what
the text means - the device at its own distance, the joint at the segment length - with explicit names
(``sensor_distances``, ``segment_lengths``) instead of ``d``/``d'``. Any number of segments (hand included).

World frame: the thesis's, Z up, origin at the shoulder; angles in rad, lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["ChainEstimate", "direction", "recursive_chain"]


def direction(heading: ArrayLike, pitch: ArrayLike) -> NDArray[np.float64]:
    """Unit vectors ``(..., 3)`` of heading ``ψ`` (from +x towards +y) and pitch ``θ`` (above the horizontal), rad."""
    h, p = np.broadcast_arrays(np.asarray(heading, dtype=np.float64), np.asarray(pitch, dtype=np.float64))
    return np.stack([np.cos(p) * np.cos(h), np.cos(p) * np.sin(h), np.sin(p)], axis=-1)


@dataclass(frozen=True)
class ChainEstimate(ResultMixin):
    """Output of :func:`recursive_chain`.

    ``sensors``: ``(n, n_segments, 3)`` adjusted device positions D̄ (m); ``joints``: ``(n, n_segments + 1, 3)``
    origin then each segment's distal joint (m); ``heading``, ``pitch``: ``(n, n_segments)`` rad.
    """

    sensors: NDArray[np.float64]
    joints: NDArray[np.float64]
    heading: NDArray[np.float64]
    pitch: NDArray[np.float64]


def recursive_chain(radio_positions: ArrayLike, pitch: ArrayLike, segment_lengths: ArrayLike,
                    sensor_distances: ArrayLike, origin: ArrayLike = (0.0, 0.0, 0.0),
                    heading: ArrayLike | None = None) -> ChainEstimate:
    """Fuse radio positions (heading) with accelerometer pitch segment by segment (eqs. 2.8-2.10).

    Parameters
    ----------
    radio_positions : ``(n, n_segments, 3)`` each device's radio (fingerprinting) estimate D̂ (m, world).
    pitch : ``(n, n_segments)`` each segment's pitch (rad), e.g. :func:`inertia.posture.features.pitch_from_acc`.
    segment_lengths : ``(n_segments,)`` proximal-to-distal joint length L (m).
    sensor_distances : ``(n_segments,)`` device distance s from the proximal joint (m).
    origin : ``(3,)`` the fixed origin O (m).
    heading : optional ``(n, n_segments)`` headings (rad) used instead of eq. 2.8 (e.g. a fixed heading for an
        accelerometer-only baseline); then ``radio_positions`` may be None.
    """
    th = np.asarray(pitch, dtype=np.float64)
    if th.ndim != 2:
        raise ValidationError(f"pitch must be (n, n_segments) rad, got shape {th.shape}")
    n, k = th.shape
    lengths = np.asarray(segment_lengths, dtype=np.float64).reshape(-1)
    dist = np.asarray(sensor_distances, dtype=np.float64).reshape(-1)
    if lengths.shape != (k,) or dist.shape != (k,):
        raise ValidationError(f"segment_lengths and sensor_distances need {k} values (m), got "
                              f"{lengths.shape} and {dist.shape}")
    if heading is None:
        radio = np.asarray(radio_positions, dtype=np.float64)
        if radio.shape != (n, k, 3):
            raise ValidationError(f"radio_positions must be ({n}, {k}, 3) m, got {radio.shape}")
    else:
        psi_given = np.broadcast_to(np.asarray(heading, dtype=np.float64), (n, k))
    joints = np.empty((n, k + 1, 3))
    joints[:, 0] = np.asarray(origin, dtype=np.float64)
    sensors = np.empty((n, k, 3))
    psi = np.empty((n, k))
    for j in range(k):
        a = joints[:, j]
        if heading is None:
            psi[:, j] = np.arctan2(radio[:, j, 1] - a[:, 1], radio[:, j, 0] - a[:, 0])  # eq. 2.8
        else:
            psi[:, j] = psi_given[:, j]
        u = direction(psi[:, j], th[:, j])
        sensors[:, j] = a + dist[j] * u      # eq. 2.9 (device at its own distance, see the module docstring)
        joints[:, j + 1] = a + lengths[j] * u  # eq. 2.10
    return ChainEstimate(sensors=sensors, joints=joints, heading=psi, pitch=th)
