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

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.posture._chain import direction
from inertia.posture.features import G

__all__ = ["ArmFusionFilter", "FusionParams", "FusionState", "SegmentStep", "run_fusion", "segment_step"]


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
        x, P = self._state.x.copy(), self._state.P.copy()
        rejected = self._state.n_rejected
        streak = self._state.streak.copy()
        joints = np.empty((len(self.lengths) + 1, 3))
        joints[0] = self.origin
        sensors = np.empty((len(self.lengths), 3))
        for j in range(len(self.lengths)):
            st = segment_step(x[j], P[j], streak[j], dt, acc[j], gyr[j], radio[j], joints[j], self.dist[j],
                              self.params, self._state.initialised)
            x[j], P[j], streak[j] = st.x, st.P, st.streak
            rejected += st.n_rejected
            u = direction(x[j, 0], x[j, 1])
            sensors[j] = joints[j] + self.dist[j] * u
            joints[j + 1] = joints[j] + self.lengths[j] * u
        self._state = FusionState(x, P, True, rejected, streak)
        return sensors, joints


@dataclass(frozen=True)
class SegmentStep:
    """One segment's filter step: posterior ``x`` ``(2,)`` / ``P`` ``(2, 2)``, ``streak`` ``(2,)``, updates
    rejected in this step, and the prediction's Jacobian ``F`` and prior ``x_pred`` / ``P_pred`` (for smoothing)."""

    x: NDArray[np.float64]
    P: NDArray[np.float64]
    streak: NDArray[np.int64]
    n_rejected: int
    F: NDArray[np.float64]
    x_pred: NDArray[np.float64]
    P_pred: NDArray[np.float64]


def segment_step(x: NDArray[np.float64], P: NDArray[np.float64], streak: NDArray[np.int64], dt: float,
                 acc: NDArray[np.float64], gyr: NDArray[np.float64], radio: NDArray[np.float64],
                 proximal: NDArray[np.float64], dist: float, p: FusionParams, initialised: bool) -> SegmentStep:
    """The module docstring's predict / pitch update / heading update / gating for one segment and packet
    (``acc``, ``gyr`` ``(3,)`` m/s², rad/s; ``radio`` ``(3,)`` m or NaN; ``proximal`` joint ``(3,)`` m)."""
    # scalar arithmetic (math, not numpy): this runs once per segment and packet
    x0, x1 = float(x[0]), float(x[1])
    p00, p01, p11 = float(P[0, 0]), float(P[0, 1]), float(P[1, 1])
    s0, s1 = int(streak[0]), int(streak[1])
    rejected = 0
    ax, ay, az = float(acc[0]), float(acc[1]), float(acc[2])
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    pitch_meas = math.asin(min(max(ax / norm, -1.0), 1.0)) if norm > 0 else math.nan
    dx, dy = float(radio[0] - proximal[0]), float(radio[1] - proximal[1])
    psi_meas = math.atan2(dy, dx) if math.isfinite(dx) and math.isfinite(dy) and math.isfinite(
        float(radio[2])) else math.nan
    f01 = 0.0
    if not initialised:
        x0, x1 = (psi_meas if math.isfinite(psi_meas) else 0.0), pitch_meas
    else:
        roll = math.atan2(ay, az)
        c, s = math.cos(roll), math.sin(roll)
        wy = c * float(gyr[1]) - s * float(gyr[2])
        wz = s * float(gyr[1]) + c * float(gyr[2])
        ct = max(math.cos(x1), 0.1)
        f01 = dt * wz * math.sin(x1) / ct ** 2
        x0, x1 = x0 + dt * wz / ct, min(max(x1 - dt * wy, -math.pi / 2), math.pi / 2)
        q = (p.gyro_noise_rad_s ** 2) * dt
        # F P F^T + diag(q / ct², q) with F = [[1, f01], [0, 1]]
        p00, p01, p11 = p00 + 2 * f01 * p01 + f01 * f01 * p11 + q / ct ** 2, p01 + f01 * p11, p11 + q
    F = np.array([[1.0, f01], [0.0, 1.0]])
    x_pred, P_pred = np.array([x0, x1]), np.array([[p00, p01], [p01, p11]])
    r_pitch = p.sigma_pitch_rad ** 2 * (1 + ((norm - G) / p.xi_m_s2) ** 2)
    horiz = max(dist * math.cos(x1), 0.02)
    r_psi = (p.sigma_radio_m / horiz) ** 2
    for i, z, r in ((0, psi_meas, r_psi), (1, pitch_meas, r_pitch)):
        if not math.isfinite(z):
            continue
        xi = x0 if i == 0 else x1
        nu = float(_wrap(z - xi)) if i == 0 else z - xi
        pii = p00 if i == 0 else p11
        S = pii + r
        if initialised and nu * nu > p.gate ** 2 * S:
            if i == 0:
                s0 += 1
                streak_i = s0
            else:
                s1 += 1
                streak_i = s1
            if streak_i <= p.max_rejections:
                rejected += 1
                continue
            # persistent disagreement: the state was wrong, not the measurement
            if i == 0:
                x0, p00, p01, s0 = z, r, 0.0, 0
            else:
                x1, p11, p01, s1 = z, r, 0.0, 0
            continue
        if i == 0:
            s0 = 0
            k0, k1 = p00 / S, p01 / S
            x0, x1 = x0 + k0 * nu, x1 + k1 * nu
            p00, p01, p11 = p00 - k0 * p00, p01 - k0 * p01, p11 - k1 * p01
        else:
            s1 = 0
            k0, k1 = p01 / S, p11 / S
            x0, x1 = x0 + k0 * nu, x1 + k1 * nu
            p00, p01, p11 = p00 - k0 * p01, p01 - k0 * p11, p11 - k1 * p11
    x = np.array([float(_wrap(x0)), min(max(x1, -math.pi / 2), math.pi / 2)])
    P = np.array([[p00, p01], [p01, p11]])
    streak = np.array([s0, s1], dtype=np.int64)
    return SegmentStep(x, P, streak, rejected, F, x_pred, P_pred)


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
