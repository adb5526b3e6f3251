"""Madgwick's gradient-descent orientation filter (Madgwick et al. 2011, the thesis's ref. [73]).

Two backends, both returning sensor-to-**ENU** quaternions ``[w, x, y, z]``:

- ``backend="ahrs"``: :class:`ahrs.filters.Madgwick` (``updateMARG``/``updateIMU``), the maintained package. Its earth
  frame is NWU (x north, y west, z up; see :mod:`inertia.orientation.methods._frames`), converted to ENU by the one
  constant ``Rz(+90°)``. ahrs implements the **fixed** magnetometer reference (``b = [|h_xy|, 0, h_z]``, eq. 46 of
  the report). About 10-20 k samples/s (Python per sample).
- ``backend="numpy"`` (ours): the same equations, vectorised over a batch (several trials and/or several ``beta``
  values in one pass, for parameter grids), with a ``variant`` switch:

  * ``variant="fixed"``: identical to ahrs (the test suite checks agreement to 1e-9);
  * ``variant="original_c"``: Madgwick's original C code as BROAD ran it (``MadgwickAHRS.cpp``, the dataset
    repository's issue 1): the variables named ``_2bx``/``_2bz`` hold ``|h_xy|`` and ``h_z``, i.e. the magnetic
    reference enters the objective at **half** its magnitude (``b = 0.5 [|h_xy|, 0, h_z]``) while the measured field
    is normalised to one. This is the variant behind BROAD's published Madgwick figures.

  Why our own: ahrs has no ``original_c`` variant, so it cannot reproduce BROAD's published numbers, and it is too
  slow for a parameter grid over the benchmark (see ``benchmarks/orientation.py`` for the throughput of both).

Both start from the first sample's accelerometer/magnetometer orientation (like BROAD's example code) unless ``q0``
(sensor-to-ENU) is given. ``beta`` is the gradient step gain in rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import rotations
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.orientation._params import MethodParams, Param, check_params, check_rate, params_dataclass
from inertia.orientation.methods._frames import NWU_TO_ENU, acc_quat, accmag_quat, nwu_to_enu

__all__ = ["BACKENDS", "MADGWICK_PARAMS", "MadgwickParams", "MadgwickState", "madgwick_ahrs", "madgwick_batch",
           "MadgwickFilter", "VARIANTS", "check_madgwick_params"]

VARIANTS = ("original_c", "fixed")
BACKENDS = ("numpy", "ahrs")
MADGWICK_PARAMS: dict[str, Param] = {p.name: p for p in (
    Param("beta", "real", 0.1, low=0.0, unit="rad/s", doc="gradient step gain"),
    Param("variant", "choice", "original_c", choices=VARIANTS, doc="magnetic reference as in the original C code"),
    Param("backend", "choice", "numpy", choices=BACKENDS, doc="our vectorised code or the ahrs package"),
)}
"""Madgwick's parameters with the values each accepts (``backend="ahrs"`` implements ``variant="fixed"`` only)."""


def check_madgwick_params(params: Mapping[str, Any] | None, *, owner: str = "madgwick") -> dict[str, Any]:
    """``params`` checked against :data:`MADGWICK_PARAMS`, and the one rule between them (ahrs: fixed only)."""
    p = check_params(MADGWICK_PARAMS, params, owner=owner)
    _ahrs_is_fixed(p.get("backend", "numpy"), p.get("variant", "original_c"), owner)
    return p


def _ahrs_is_fixed(backend: str, variant: str, owner: str) -> None:
    if backend == "ahrs" and variant != "fixed":
        raise ValidationError(f"{owner}: backend 'ahrs' implements only variant='fixed', got variant={variant!r}")


def _check_together(self: MethodParams) -> None:
    _ahrs_is_fixed(self.backend, self.variant, self.OWNER)  # type: ignore[attr-defined]


MadgwickParams = params_dataclass(
    "MadgwickParams", MADGWICK_PARAMS, owner="madgwick", module=__name__, check_together=_check_together,
    doc="Madgwick's parameters (validated on construction; ``backend='ahrs'`` implements ``variant='fixed'`` only).")


_MAG_SCALE = {"original_c": 0.5, "fixed": 1.0}
_ENU_TO_NWU = rotations.inverse(NWU_TO_ENU)
_SCALAR_BELOW = 24  # batch size under which madgwick_many runs job by job (numpy per-step overhead, measured)


@dataclass
class MadgwickState(ResultMixin):
    """Filter state: the sensor-to-NWU quaternion the filter works with (``q_nwu``, ``[w, x, y, z]``)."""

    q_nwu: list[float] | None = None


def _init_nwu(acc: NDArray[np.float64], mag: NDArray[np.float64] | None) -> NDArray[np.float64]:
    if mag is None:
        return acc_quat(acc)
    return accmag_quat(acc, mag, frame="NWU")


def _step(q: NDArray[np.float64], g: NDArray[np.float64], a: NDArray[np.float64], m: NDArray[np.float64] | None,
          beta: NDArray[np.float64], dt: float, mag_scale: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """One filter step for a batch: ``q`` (B, 4) sensor-to-NWU, ``g``/``a``/``m`` (B, 3). Returns the new (B, 4)."""
    q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    gx, gy, gz = g[:, 0], g[:, 1], g[:, 2]
    # rate of change from the gyroscope: 0.5 q ⊗ [0, ω]
    qd0 = 0.5 * (-q1 * gx - q2 * gy - q3 * gz)
    qd1 = 0.5 * (q0 * gx + q2 * gz - q3 * gy)
    qd2 = 0.5 * (q0 * gy - q1 * gz + q3 * gx)
    qd3 = 0.5 * (q0 * gz + q1 * gy - q2 * gx)
    an = np.sqrt(np.sum(a * a, axis=1))
    ok = an > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ax, ay, az = (a / an[:, None]).T
        # gravity objective f_g = R(q)^T [0,0,1] - a and its gradient J_g^T f_g
        f1 = 2.0 * (q1 * q3 - q0 * q2) - ax
        f2 = 2.0 * (q0 * q1 + q2 * q3) - ay
        f3 = 2.0 * (0.5 - q1 * q1 - q2 * q2) - az
        s0 = -2.0 * q2 * f1 + 2.0 * q1 * f2
        s1 = 2.0 * q3 * f1 + 2.0 * q0 * f2 - 4.0 * q1 * f3
        s2 = -2.0 * q0 * f1 + 2.0 * q3 * f2 - 4.0 * q2 * f3
        s3 = 2.0 * q1 * f1 + 2.0 * q2 * f2
        if m is not None:
            mn = np.sqrt(np.sum(m * m, axis=1))
            okm = mn > 0
            mx, my, mz = (m / mn[:, None]).T
            # earth-frame field h = q ⊗ m ⊗ q*; reference b = k [|h_xy|, 0, h_z] (k = 1 fixed, 0.5 original C)
            hx = mx * (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) + 2.0 * my * (q1 * q2 - q0 * q3) \
                + 2.0 * mz * (q1 * q3 + q0 * q2)
            hy = 2.0 * mx * (q1 * q2 + q0 * q3) + my * (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) \
                + 2.0 * mz * (q2 * q3 - q0 * q1)
            hz = 2.0 * mx * (q1 * q3 - q0 * q2) + 2.0 * my * (q2 * q3 + q0 * q1) \
                + mz * (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3)
            bx = mag_scale * np.sqrt(hx * hx + hy * hy)
            bz = mag_scale * hz
            f4 = 2.0 * bx * (0.5 - q2 * q2 - q3 * q3) + 2.0 * bz * (q1 * q3 - q0 * q2) - mx
            f5 = 2.0 * bx * (q1 * q2 - q0 * q3) + 2.0 * bz * (q0 * q1 + q2 * q3) - my
            f6 = 2.0 * bx * (q0 * q2 + q1 * q3) + 2.0 * bz * (0.5 - q1 * q1 - q2 * q2) - mz
            t0 = -2.0 * bz * q2 * f4 + (-2.0 * bx * q3 + 2.0 * bz * q1) * f5 + 2.0 * bx * q2 * f6
            t1 = 2.0 * bz * q3 * f4 + (2.0 * bx * q2 + 2.0 * bz * q0) * f5 + (2.0 * bx * q3 - 4.0 * bz * q1) * f6
            t2 = (-4.0 * bx * q2 - 2.0 * bz * q0) * f4 + (2.0 * bx * q1 + 2.0 * bz * q3) * f5 \
                + (2.0 * bx * q0 - 4.0 * bz * q2) * f6
            t3 = (-4.0 * bx * q3 + 2.0 * bz * q1) * f4 + (-2.0 * bx * q0 + 2.0 * bz * q2) * f5 + 2.0 * bx * q1 * f6
            use = okm & ok
            s0 = np.where(use, s0 + t0, s0)
            s1 = np.where(use, s1 + t1, s1)
            s2 = np.where(use, s2 + t2, s2)
            s3 = np.where(use, s3 + t3, s3)
        sn = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3)
        k = np.where(ok & (sn > 0), beta / np.where(sn > 0, sn, 1.0), 0.0)
    qd0 = qd0 - k * s0
    qd1 = qd1 - k * s1
    qd2 = qd2 - k * s2
    qd3 = qd3 - k * s3
    out = np.stack([q0 + qd0 * dt, q1 + qd1 * dt, q2 + qd2 * dt, q3 + qd3 * dt], axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        n = np.sqrt(np.sum(out * out, axis=1))
    ok = (n > 0) & (n < np.inf)
    if ok.all():
        return out / n[:, None]
    return _normalize_rows(out)


def _normalize_rows(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows of ``q`` normalised without overflow (scaled by their largest entry first); NaN for a zero or
    non-finite row."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        big = np.max(np.abs(q), axis=1, keepdims=True)
        s = q / np.where((big > 0) & (big < np.inf), big, np.nan)
        return s / np.sqrt(np.sum(s * s, axis=1, keepdims=True))


def _step_scalar(q: tuple[float, float, float, float], g: tuple[float, float, float],
                 a: tuple[float, float, float], m: tuple[float, float, float] | None, beta: float, dt: float,
                 mag_scale: float) -> tuple[float, float, float, float]:
    """:func:`_step` for one stream in plain Python floats (several times faster than numpy for a batch of one)."""
    q0, q1, q2, q3 = q
    gx, gy, gz = g
    qd0 = 0.5 * (-q1 * gx - q2 * gy - q3 * gz)
    qd1 = 0.5 * (q0 * gx + q2 * gz - q3 * gy)
    qd2 = 0.5 * (q0 * gy - q1 * gz + q3 * gx)
    qd3 = 0.5 * (q0 * gz + q1 * gy - q2 * gx)
    ax, ay, az = a
    an = math.sqrt(ax * ax + ay * ay + az * az)
    if an > 0.0:
        ax, ay, az = ax / an, ay / an, az / an
        f1 = 2.0 * (q1 * q3 - q0 * q2) - ax
        f2 = 2.0 * (q0 * q1 + q2 * q3) - ay
        f3 = 2.0 * (0.5 - q1 * q1 - q2 * q2) - az
        s0 = -2.0 * q2 * f1 + 2.0 * q1 * f2
        s1 = 2.0 * q3 * f1 + 2.0 * q0 * f2 - 4.0 * q1 * f3
        s2 = -2.0 * q0 * f1 + 2.0 * q3 * f2 - 4.0 * q2 * f3
        s3 = 2.0 * q1 * f1 + 2.0 * q2 * f2
        if m is not None:
            mx, my, mz = m
            mn = math.sqrt(mx * mx + my * my + mz * mz)
            if mn > 0.0:
                mx, my, mz = mx / mn, my / mn, mz / mn
                hx = mx * (q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3) + 2.0 * my * (q1 * q2 - q0 * q3) \
                    + 2.0 * mz * (q1 * q3 + q0 * q2)
                hy = 2.0 * mx * (q1 * q2 + q0 * q3) + my * (q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3) \
                    + 2.0 * mz * (q2 * q3 - q0 * q1)
                hz = 2.0 * mx * (q1 * q3 - q0 * q2) + 2.0 * my * (q2 * q3 + q0 * q1) \
                    + mz * (q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3)
                bx = mag_scale * math.sqrt(hx * hx + hy * hy)
                bz = mag_scale * hz
                f4 = 2.0 * bx * (0.5 - q2 * q2 - q3 * q3) + 2.0 * bz * (q1 * q3 - q0 * q2) - mx
                f5 = 2.0 * bx * (q1 * q2 - q0 * q3) + 2.0 * bz * (q0 * q1 + q2 * q3) - my
                f6 = 2.0 * bx * (q0 * q2 + q1 * q3) + 2.0 * bz * (0.5 - q1 * q1 - q2 * q2) - mz
                s0 += -2.0 * bz * q2 * f4 + (-2.0 * bx * q3 + 2.0 * bz * q1) * f5 + 2.0 * bx * q2 * f6
                s1 += 2.0 * bz * q3 * f4 + (2.0 * bx * q2 + 2.0 * bz * q0) * f5 + (2.0 * bx * q3 - 4.0 * bz * q1) * f6
                s2 += (-4.0 * bx * q2 - 2.0 * bz * q0) * f4 + (2.0 * bx * q1 + 2.0 * bz * q3) * f5 \
                    + (2.0 * bx * q0 - 4.0 * bz * q2) * f6
                s3 += (-4.0 * bx * q3 + 2.0 * bz * q1) * f4 + (-2.0 * bx * q0 + 2.0 * bz * q2) * f5 \
                    + 2.0 * bx * q1 * f6
        sn = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3)
        if sn > 0.0:
            k = beta / sn
            qd0 -= k * s0
            qd1 -= k * s1
            qd2 -= k * s2
            qd3 -= k * s3
    q0 += qd0 * dt
    q1 += qd1 * dt
    q2 += qd2 * dt
    q3 += qd3 * dt
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if not 0.0 < n < math.inf:  # overflow or zero (absurd gyro, beta or dt): normalise the slow, safe way
        q0, q1, q2, q3 = _normalize_rows(np.array([[q0, q1, q2, q3]]))[0].tolist()
        return q0, q1, q2, q3
    return q0 / n, q1 / n, q2 / n, q3 / n


def madgwick_batch(
    gyr: ArrayLike,
    acc: ArrayLike,
    mag: ArrayLike | None,
    rate: float,
    beta: float | ArrayLike = 0.1,
    *,
    variant: str | list[str] = "original_c",
    q0: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Run Madgwick's filter over whole recordings, vectorised over a batch.

    ``gyr`` (rad/s), ``acc`` (m/s^2, any scale), ``mag`` (any unit, or ``None`` for the 6D IMU filter): ``(n, 3)`` or
    ``(B, n, 3)``; ``beta``: a scalar or ``(B,)``. With one recording and ``B`` betas, the recording is shared.
    ``q0``: initial sensor-to-ENU quaternion(s) ``(4,)`` or ``(B, 4)``; default from each recording's first sample.
    Returns sensor-to-ENU quaternions ``(n, 4)`` or ``(B, n, 4)``. NaN input samples propagate NaN (never filled).
    """
    variants = [variant] if isinstance(variant, str) else list(variant)
    for v in variants:
        check_madgwick_params({"variant": v})
    rate = check_rate(rate, owner="madgwick")
    g = np.asarray(gyr, dtype=np.float64)
    a = np.asarray(acc, dtype=np.float64)
    m = None if mag is None else np.asarray(mag, dtype=np.float64)
    single = g.ndim == 2
    b = np.atleast_1d(np.asarray(beta, dtype=np.float64))
    for x in b[~(np.isfinite(b) & (b >= 0))][:1]:
        check_madgwick_params({"beta": float(x)})
    if single:
        g, a = g[None], a[None]
        m = None if m is None else m[None]
    if g.shape != a.shape or (m is not None and m.shape != g.shape) or g.ndim != 3 or g.shape[2] != 3:
        raise ValidationError(f"gyr, acc (and mag) must share shape (n, 3) or (B, n, 3); got {g.shape}, {a.shape}")
    nb = max(g.shape[0], b.size, len(variants))
    if g.shape[0] not in (1, nb) or b.size not in (1, nb) or len(variants) not in (1, nb):
        raise ValidationError(f"batch of {g.shape[0]} recordings does not match {b.size} beta values and "
                              f"{len(variants)} variants")
    scale = np.broadcast_to(np.array([_MAG_SCALE[v] for v in variants]), (nb,)).copy()
    g = np.broadcast_to(g, (nb, *g.shape[1:]))
    a = np.broadcast_to(a, (nb, *a.shape[1:]))
    m = None if m is None else np.broadcast_to(m, (nb, *m.shape[1:]))
    b = np.broadcast_to(b, (nb,)).copy()
    n = g.shape[1]
    if n == 0:
        raise ValidationError("madgwick: the input has no samples")
    if q0 is None:
        q = np.stack([_init_nwu(a[i, 0], None if m is None else m[i, 0]) for i in range(nb)])
    else:
        q = rotations.multiply(_ENU_TO_NWU, np.broadcast_to(np.asarray(q0, dtype=np.float64), (nb, 4)))
    out = np.empty((nb, n, 4))
    out[:, 0] = q
    dt = 1.0 / float(rate)
    if nb == 1:  # plain-float loop: several times faster than numpy for one stream
        qs = tuple(float(x) for x in q[0])
        gl, al = g[0].tolist(), a[0].tolist()
        ml = None if m is None else m[0].tolist()
        bb, sc = float(b[0]), float(scale[0])
        for k in range(1, n):
            qs = _step_scalar(qs, gl[k], al[k], None if ml is None else ml[k], bb, dt, sc)
            out[0, k] = qs
        res = nwu_to_enu(out)
        return res[0] if single else res
    # time-major contiguous copies make the per-step slices cheap
    gt = np.ascontiguousarray(np.moveaxis(g, 1, 0))
    at = np.ascontiguousarray(np.moveaxis(a, 1, 0))
    mt = None if m is None else np.ascontiguousarray(np.moveaxis(m, 1, 0))
    for k in range(1, n):
        q = _step(q, gt[k], at[k], None if mt is None else mt[k], b, dt, scale)
        out[:, k] = q
    res = nwu_to_enu(out)
    return res[0] if single and nb == 1 else res


def madgwick_ahrs(
    gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None, rate: float, beta: float = 0.1,
    *, q0: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Madgwick through :class:`ahrs.filters.Madgwick` (fixed variant), converted NWU -> ENU.

    Same inputs as :func:`madgwick_batch` for one recording; returns sensor-to-ENU ``(n, 4)``. The initial state is
    the first sample's acc/mag orientation in NWU (ahrs's own default initialises in NED, a frame its update does not
    use, so it is not taken).
    """
    try:
        from ahrs.filters import Madgwick
    except ImportError as exc:  # pragma: no cover
        raise ValidationError("backend 'ahrs' needs the ahrs package (pip install 'inertia[orientation]')") from exc
    p = check_madgwick_params({"beta": beta, "backend": "ahrs", "variant": "fixed"})
    rate = check_rate(rate, owner="madgwick")
    g = np.ascontiguousarray(gyr, dtype=np.float64)
    a = np.ascontiguousarray(acc, dtype=np.float64)
    m = None if mag is None else np.ascontiguousarray(mag, dtype=np.float64)
    if g.ndim != 2 or g.shape[0] == 0:
        raise ValidationError(f"madgwick: the input must have shape (n, 3) with n > 0, got {g.shape}")
    beta = p["beta"]
    if q0 is None:
        qn = _init_nwu(a[0], None if m is None else m[0])
    else:
        qn = rotations.multiply(_ENU_TO_NWU, np.asarray(q0, dtype=np.float64))
    f = Madgwick(frequency=float(rate), gain=float(beta))
    n = g.shape[0]
    out = np.empty((n, 4))
    out[0] = qn
    q = qn
    for k in range(1, n):
        q = f.updateIMU(q, g[k], a[k]) if m is None else f.updateMARG(q, g[k], a[k], m[k])
        out[k] = q
    return nwu_to_enu(out)


class MadgwickFilter:
    """Online Madgwick filter (:class:`~inertia.orientation.online.OrientationFilter` protocol), numpy backend.

    Parameters
    ----------
    rate : float
        Sampling rate, Hz.
    params : MadgwickParams or mapping, optional
        ``beta`` (rad/s) and ``variant``; keywords are taken as parameters too (``MadgwickFilter(100.0, beta=0.2)``).
        ``backend`` must stay "numpy" (the online filter is our port).
    use_mag : bool
        MARG (9D) when a magnetometer sample is given to ``update``; else IMU (6D).

    ``update(gyr, acc, mag=None)`` takes one sample (rad/s, m/s^2, any-unit mag) and returns the sensor-to-ENU
    quaternion. ``state`` (:class:`MadgwickState`) restores the filter exactly. Madgwick estimates no bias and
    detects neither rest nor magnetic disturbances.
    """

    def __init__(self, rate: float, params: MethodParams | Mapping[str, Any] | None = None, *,
                 use_mag: bool = True, **kw: Any) -> None:
        if kw:
            if params is not None:
                raise ValidationError("madgwick: give the parameters either as params= or as keywords, not both")
            params = kw
        p = MadgwickParams.coerce(params)
        if p.backend != "numpy":  # type: ignore[attr-defined]
            raise ValidationError(f"madgwick: the online filter is our port (backend 'numpy'), got "
                                  f"backend={p.backend!r}")  # type: ignore[attr-defined]
        self.rate = check_rate(rate, owner="madgwick")
        if not isinstance(use_mag, bool | np.bool_):
            raise ValidationError(f"madgwick: use_mag must be True or False, got {use_mag!r}")
        self.use_mag = bool(use_mag)
        self._params = p
        self._q: NDArray[np.float64] | None = None

    @property
    def params(self) -> MethodParams:
        """The filter's :class:`MadgwickParams` (frozen)."""
        return self._params

    @property
    def state(self) -> MadgwickState:
        return MadgwickState(None if self._q is None else self._q.tolist())

    @state.setter
    def state(self, st: MadgwickState) -> None:
        self._q = None if st.q_nwu is None else np.asarray(st.q_nwu, dtype=np.float64).copy()

    def reset(self) -> None:
        self._q = None

    @property
    def quat(self) -> NDArray[np.float64]:
        """Current sensor-to-ENU quaternion (identity before the first update)."""
        return rotations.identity() if self._q is None else nwu_to_enu(self._q)

    def update(self, gyr: ArrayLike, acc: ArrayLike, mag: ArrayLike | None = None) -> NDArray[np.float64]:
        g = np.asarray(gyr, dtype=np.float64).reshape(1, 3)
        a = np.asarray(acc, dtype=np.float64).reshape(1, 3)
        m = None if mag is None or not self.use_mag else np.asarray(mag, dtype=np.float64).reshape(1, 3)
        if self._q is None:
            self._q = _init_nwu(a[0], None if m is None else m[0])
            return self.quat
        p: Any = self._params
        q = _step_scalar(tuple(self._q.tolist()), tuple(g[0].tolist()), tuple(a[0].tolist()),
                         None if m is None else tuple(m[0].tolist()), p.beta, 1.0 / self.rate, _MAG_SCALE[p.variant])
        self._q = np.array(q)
        return self.quat


def madgwick_many(
    recordings: list[tuple[ArrayLike, ArrayLike, ArrayLike | None]],
    rate: float,
    betas: ArrayLike,
    variants: list[str],
    *,
    recording_index: ArrayLike | None = None,
    dtype: type = np.float64,
    reduce: Callable[[int, NDArray[np.float64]], Any] | None = None,
) -> list[Any]:
    """Run many (recording, beta, variant) jobs in one vectorised pass (parameter grids over a benchmark).

    ``recordings[r] = (gyr, acc, mag)`` (``(n_r, 3)`` each, lengths may differ; all 9D or all 6D). Job ``i`` runs
    ``recordings[recording_index[i]]`` (default: job ``i`` runs recording ``i``) with ``betas[i]`` and
    ``variants[i]``. Jobs are sorted by length and leave the batch when their recording ends (nothing is padded);
    each recording is stored once however many jobs use it. Returns sensor-to-ENU quaternions ``(n, 4)`` per job
    (stored as ``dtype`` during the run; float32 halves the memory of big grids at ~1e-5 deg), initialised from
    the first acc/mag sample; with ``reduce``, returns ``reduce(i, quats_i)`` per job instead (e.g. its errors), so
    the quaternions of a large grid never all exist as float64 at once.
    """
    b = np.asarray(betas, dtype=np.float64).reshape(-1)
    ridx = np.arange(len(recordings)) if recording_index is None else np.asarray(recording_index, dtype=np.int64)
    if not (ridx.size == b.size == len(variants)):
        raise ValidationError("madgwick_many needs one beta, one variant and one recording index per job")
    if ridx.size and (ridx.min() < 0 or ridx.max() >= len(recordings)):
        raise ValidationError("recording_index out of range")
    for v in variants:
        check_madgwick_params({"variant": v})
    for x in b[~(np.isfinite(b) & (b >= 0))][:1]:
        check_madgwick_params({"beta": float(x)})
    rate = check_rate(rate, owner="madgwick")
    nine = {r[2] is not None for r in recordings}
    if len(nine) > 1:
        raise ValidationError("madgwick_many: all recordings must have a magnetometer, or none")
    if ridx.size < _SCALAR_BELOW:  # small batches: the plain-float loop per job is faster than numpy
        out_small: list[Any] = []
        for i in range(ridx.size):
            gi, ai, mi = recordings[int(ridx[i])]
            qi = madgwick_batch(gi, ai, mi, rate, float(b[i]), variant=variants[i])
            out_small.append(qi if reduce is None else reduce(i, qi))
        return out_small
    rlens = np.array([np.asarray(r[0]).shape[0] for r in recordings])
    nrmax = int(rlens.max()) if rlens.size else 0
    nr = len(recordings)
    g = np.zeros((nrmax, nr, 3))
    a = np.zeros((nrmax, nr, 3))
    m = np.zeros((nrmax, nr, 3)) if True in nine else None
    for r, (gi, ai, mi) in enumerate(recordings):
        g[: rlens[r], r] = gi
        a[: rlens[r], r] = ai
        if m is not None:
            m[: rlens[r], r] = mi
    lens = rlens[ridx]
    order = np.argsort(-lens, kind="stable")
    nb = ridx.size
    nmax = int(lens.max()) if nb else 0
    ro = ridx[order]
    bo = b[order]
    so = np.array([_MAG_SCALE[variants[i]] for i in order])
    q = np.stack([_init_nwu(a[0, r], None if m is None else m[0, r]) for r in ro]) if nb else np.zeros((0, 4))
    out = np.empty((nmax, nb, 4), dtype=dtype)
    out[0] = q
    active = np.searchsorted(-lens[order], -np.arange(nmax), side="left")  # jobs with length > k
    dt = 1.0 / float(rate)
    for k in range(1, nmax):
        na = int(active[k])
        q = q[:na]
        rk = ro[:na]
        q = _step(q, g[k, rk], a[k, rk], None if m is None else m[k, rk], bo[:na], dt, so[:na])
        out[k, :na] = q
    res: list[Any] = [None] * nb
    for j, i in enumerate(order):
        qi = nwu_to_enu(out[: lens[i], j].astype(np.float64))
        res[i] = qi if reduce is None else reduce(int(i), qi)
    return res
