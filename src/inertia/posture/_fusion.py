"""Beyond the thesis (ch. 2.6's future work): a gyroscope-aided, outlier-rejecting EKF over each arm segment's
heading ψ and pitch θ, fusing the same radio and inertial inputs as the recursive method.

Per segment, state ``x = [ψ, θ]`` (rad):

- **Predict** with the gyroscope. With the segment axis along the sensor's x and the sensor's roll φ about it
  taken from the accelerometer (``φ = atan2(a_y, a_z)``), the roll-free angular velocity ``ω' = Rx(φ) ω`` gives
  ``θ̇ = -ω'_y`` and ``ψ̇ = ω'_z / cos θ`` (the kinematics of ``u = (cos θ cos ψ, cos θ sin ψ, sin θ)``);
  ``P ← F P Fᵀ + Q dt``.
- **Pitch update**: eq. 2.7's accelerometer pitch, with variance ``sigma_pitch²`` inflated by
  ``1 + (|‖a‖ - g| / xi)²`` (the thesis's magnitude gate made soft).
- **Heading update**: eq. 2.8's heading of the radio estimate around the segment's estimated proximal joint,
  variance ``(sigma_radio / (s cos θ))²`` (a position error σ at horizontal distance ``s cos θ``).
- **Outlier rejection**: an update whose normalised innovation exceeds ``gate`` standard deviations is skipped;
  after ``max_rejections`` consecutive rejections of one measurement the filter accepts it (re-initialising that
  angle), so that a wrong start cannot lock the filter out of its own measurements.

The distal joint of segment j is the proximal joint of segment j+1, as in eqs. 2.9-2.10.
:class:`FusionParams` / :class:`FusionState` follow the project's recursive filters (``state`` restores exactly).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.posture._chain import direction
from inertia.posture.features import G

__all__ = ["ArmFusionFilter", "FusionParams", "FusionState", "run_fusion"]


@dataclass(frozen=True)
class FusionParams(ResultMixin):
    """Noise model of :class:`ArmFusionFilter` (rad, rad/s, m, m/s²)."""

    gyro_noise_rad_s: float = 0.05
    sigma_pitch_rad: float = 0.05
    sigma_radio_m: float = 0.06
    xi_m_s2: float = 1.0
    gate: float = 3.0
    initial_sigma_rad: float = 1.0
    max_rejections: int = 10

    def __post_init__(self) -> None:
        if not (isinstance(self.max_rejections, int) and self.max_rejections >= 1):
            raise ValidationError(f"max_rejections must be an integer >= 1, got {self.max_rejections!r}")
        for name in ("gyro_noise_rad_s", "sigma_pitch_rad", "sigma_radio_m", "xi_m_s2", "gate", "initial_sigma_rad"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValidationError(f"{name} must be > 0, got {v!r}")


@dataclass(frozen=True)
class FusionState(ResultMixin):
    """``x``: ``(n_segments, 2)`` [heading, pitch] rad; ``P``: ``(n_segments, 2, 2)``; ``initialised``;
    ``n_rejected``: updates skipped as outliers so far; ``streak``: ``(n_segments, 2)`` consecutive rejections."""

    x: NDArray[np.float64]
    P: NDArray[np.float64]
    initialised: bool
    n_rejected: int
    streak: NDArray[np.int64]


def _wrap(a: NDArray[np.float64] | float) -> NDArray[np.float64]:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class ArmFusionFilter:
    """Online filter for a chain of segments (module docstring). Feed it packet by packet with :meth:`update`."""

    def __init__(self, segment_lengths: ArrayLike, sensor_distances: ArrayLike, params: FusionParams | None = None,
                 origin: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        self.lengths = np.asarray(segment_lengths, dtype=np.float64).reshape(-1)
        self.dist = np.asarray(sensor_distances, dtype=np.float64).reshape(-1)
        if self.lengths.shape != self.dist.shape or self.lengths.size == 0:
            raise ValidationError("segment_lengths and sensor_distances need one value (m) per segment")
        self.params = params or FusionParams()
        self.origin = np.asarray(origin, dtype=np.float64)
        n = self.lengths.size
        s0 = self.params.initial_sigma_rad ** 2
        self._state = FusionState(np.zeros((n, 2)), np.tile(np.eye(2) * s0, (n, 1, 1)), False, 0,
                                  np.zeros((n, 2), dtype=np.int64))

    @property
    def state(self) -> FusionState:
        return FusionState(self._state.x.copy(), self._state.P.copy(), self._state.initialised,
                           self._state.n_rejected, self._state.streak.copy())

    @state.setter
    def state(self, st: FusionState) -> None:
        self._state = FusionState(np.array(st.x, dtype=np.float64), np.array(st.P, dtype=np.float64),
                                  bool(st.initialised), int(st.n_rejected), np.array(st.streak, dtype=np.int64))

    def update(self, dt: float, acc: NDArray[np.float64], gyr: NDArray[np.float64], radio: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One packet: ``acc``/``gyr`` ``(n_segments, 3)`` (m/s², rad/s, sensor frames), ``radio``
        ``(n_segments, 3)`` radio positions (m; NaN rows: no radio). Returns device positions and joints
        (``(n_segments, 3)``, ``(n_segments + 1, 3)``, m)."""
        p = self.params
        x, P = self._state.x.copy(), self._state.P.copy()
        rejected = self._state.n_rejected
        streak = self._state.streak.copy()
        norm = np.linalg.norm(acc, axis=1)
        pitch_meas = np.arcsin(np.clip(acc[:, 0] / norm, -1, 1))
        roll = np.arctan2(acc[:, 1], acc[:, 2])
        joints = np.empty((len(self.lengths) + 1, 3))
        joints[0] = self.origin
        sensors = np.empty((len(self.lengths), 3))
        for j in range(len(self.lengths)):
            a = joints[j]
            d = radio[j] - a
            psi_meas = np.arctan2(d[1], d[0]) if np.all(np.isfinite(d)) else np.nan
            if not self._state.initialised:
                x[j] = [psi_meas if np.isfinite(psi_meas) else 0.0, pitch_meas[j]]
            else:
                c, s = np.cos(roll[j]), np.sin(roll[j])
                wy = c * gyr[j, 1] - s * gyr[j, 2]
                wz = s * gyr[j, 1] + c * gyr[j, 2]
                ct = max(np.cos(x[j, 1]), 0.1)
                F = np.array([[1.0, dt * wz * np.sin(x[j, 1]) / ct ** 2], [0.0, 1.0]])
                x[j] = [x[j, 0] + dt * wz / ct, np.clip(x[j, 1] - dt * wy, -np.pi / 2, np.pi / 2)]
                q = (p.gyro_noise_rad_s ** 2) * dt
                P[j] = F @ P[j] @ F.T + np.diag([q / ct ** 2, q])
            r_pitch = p.sigma_pitch_rad ** 2 * (1 + ((norm[j] - G) / p.xi_m_s2) ** 2)
            horiz = max(self.dist[j] * np.cos(x[j, 1]), 0.02)
            r_psi = (p.sigma_radio_m / horiz) ** 2
            for i, (z, r) in enumerate(((psi_meas, r_psi), (pitch_meas[j], r_pitch))):
                if not np.isfinite(z):
                    continue
                nu = float(_wrap(z - x[j, i])) if i == 0 else z - x[j, i]
                S = P[j, i, i] + r
                if self._state.initialised and nu * nu > p.gate ** 2 * S:
                    streak[j, i] += 1
                    if streak[j, i] <= p.max_rejections:
                        rejected += 1
                        continue
                    x[j, i] = z  # persistent disagreement: the state was wrong, not the measurement
                    P[j, i, :] = P[j, :, i] = 0.0
                    P[j, i, i] = r
                    streak[j, i] = 0
                    continue
                streak[j, i] = 0
                K = P[j][:, i] / S
                x[j] = x[j] + K * nu
                P[j] = P[j] - np.outer(K, P[j][i])
            x[j, 0] = _wrap(x[j, 0])
            x[j, 1] = np.clip(x[j, 1], -np.pi / 2, np.pi / 2)
            u = direction(x[j, 0], x[j, 1])
            sensors[j] = a + self.dist[j] * u
            joints[j + 1] = a + self.lengths[j] * u
        self._state = FusionState(x, P, True, rejected, streak)
        return sensors, joints


def run_fusion(time: ArrayLike, acc: ArrayLike, gyr: ArrayLike, radio: ArrayLike, segment_lengths: ArrayLike,
               sensor_distances: ArrayLike, params: FusionParams | None = None
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], FusionState]:
    """Batch: ``time`` ``(n,)`` s; ``acc``/``gyr``/``radio`` ``(n, n_segments, 3)``. Returns device positions
    ``(n, n_segments, 3)``, joints ``(n, n_segments + 1, 3)`` and the final state."""
    t = np.asarray(time, dtype=np.float64)
    a, g, r = (np.asarray(v, dtype=np.float64) for v in (acc, gyr, radio))
    f = ArmFusionFilter(segment_lengths, sensor_distances, params)
    n, k = a.shape[:2]
    sens, joints = np.empty((n, k, 3)), np.empty((n, k + 1, 3))
    prev = t[0] if n else 0.0
    for i in range(n):
        sens[i], joints[i] = f.update(float(t[i] - prev), a[i], g[i], r[i])
        prev = t[i]
    return sens, joints, f.state
